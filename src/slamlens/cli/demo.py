"""``slamlens demo``: the README's main job.

Until the estimator presets land, the demo is an honest self-check of the C++ core: it exercises the Lie
groups and charts on random samples and reports the worst round-trip and Jacobian errors it finds.
"""

import numpy as np


def register(subparsers):
    p = subparsers.add_parser("demo", help="run the built-in demo (currently: a self-check of the C++ core)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--samples", type=int, default=200)
    p.set_defaults(func=run)


def _numerical_left_jacobian(exp, log, xi, eps=1e-6):
    """J with exp(xi + d) ~ exp(J d) exp(xi), by central differences of log(exp(xi + d) exp(xi)^-1)."""
    n = xi.size
    J = np.zeros((n, n))
    base_inv = np.linalg.inv(exp(xi))
    for k in range(n):
        d = np.zeros(n)
        d[k] = eps
        J[:, k] = (log(exp(xi + d) @ base_inv) - log(exp(xi - d) @ base_inv)) / (2 * eps)
    return J


def run(args):
    from slamlens import lie, manifold

    rng = np.random.default_rng(args.seed)
    groups = {
        "SO(3)": (3, lie.so3_exp, lie.so3_log, lie.so3_left_jacobian),
        "SE(3)": (6, lie.se3_exp, lie.se3_log, lie.se3_left_jacobian),
        "SE_2(3)": (9, lie.se23_exp, lie.se23_log, lie.se23_left_jacobian),
    }
    print("slamlens demo: the estimator presets are not built yet; this is a self-check of the C++ core.")
    print(f"{'group':<8} {'max |log(exp(x)) - x|':>24} {'max |J_l - numerical|':>24}")
    for name, (dim, exp, log, jac) in groups.items():
        roundtrip = jacobian = 0.0
        for _ in range(args.samples):
            xi = rng.normal(size=dim)
            xi[:3] *= min(1.0, 3.0 / np.linalg.norm(xi[:3]))  # keep the angle below pi
            roundtrip = max(roundtrip, np.abs(log(exp(xi)) - xi).max())
            jacobian = max(jacobian, np.abs(jac(xi) - _numerical_left_jacobian(exp, log, xi)).max())
        print(f"{name:<8} {roundtrip:>24.2e} {jacobian:>24.2e}")
    chart_errors = []
    for kind in manifold.CHART_KINDS:
        chart = manifold.NavStateChart(kind)
        R, v, p = lie.so3_exp(rng.normal(size=3)), rng.normal(size=3), rng.normal(size=3)
        d = rng.normal(size=9) * 0.5
        chart_errors.append(np.abs(chart.minus(*chart.plus(R, v, p, d), R, v, p) - d).max())
        print(f"NavState chart {kind:<20} max |(x [+] d) [-] x - d| = {chart_errors[-1]:.2e}")
    ok = max(chart_errors) < 1e-9
    print("self-check", "passed" if ok else "FAILED")
    return 0 if ok else 1
