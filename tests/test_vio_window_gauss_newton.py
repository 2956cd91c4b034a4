"""The IMU and reprojection blocks in a Gauss-Newton loop (numpy, independent of the solver layer): from perturbed
estimates of the simulated window, steps x <- x [+] delta in each NavState's chart drive the noise-free cost to
zero, quadratically, in both conventions: the residuals, their Jacobians and the charts fit together."""

import numpy as np
import pytest

from vio_window import SETUPS, Window


@pytest.mark.parametrize("name", ["traditional_exact", "right_invariant_exact", "right_invariant_identity"])
def test_gauss_newton_converges_to_zero_cost(name):
    win = Window(*SETUPS[name])
    rng = np.random.default_rng(9)
    dims = win.offsets()
    # NavState 0 stays at the truth and out of the step: it fixes the gauge (the 4 unobservable directions),
    # as a prior would. Everything else starts off by thousands of sigma.
    delta = np.zeros(dims[-1])
    for i, kind in enumerate(win.kinds[1:], start=1):
        scale = {"nav": np.r_[[0.02] * 3, [0.05] * 6], "bias": [1e-3] * 6, "landmark": [5e-3] * 3}[kind]
        delta[dims[i]:dims[i + 1]] = rng.normal(0.0, 1.0, len(scale)) * scale
    win.apply_step(delta)
    free = np.arange(dims[1], dims[-1])
    costs = []
    for _ in range(5):
        r = win.residual(win.blocks)
        costs.append(r @ r)
        J = win.jacobian(win.blocks)[:, free]
        step = np.zeros(dims[-1])
        step[free] = -np.linalg.solve(J.T @ J, J.T @ r)
        win.apply_step(step)
    final = win.residual(win.blocks)
    costs.append(final @ final)
    assert costs[0] > 1e6
    # Measured: 1.6e6, 4e2, 1e-3, 1e-12, 1e-24: quadratic convergence to round-off.
    assert costs[3] < 1e-6 * costs[2]
    assert costs[-1] < 1e-18
