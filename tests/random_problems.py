"""Random problems for the P1 Thm 4.1 / 4.2 tests.

linear_problem: vector variables (point2, point3) and linear residuals r = A x + a over 1-3 of them, with the
stacked J and C known here independently of the library. nonlinear_problem: 3-D poses in every chart with
point3 landmarks (relative_position) and priors, plus a planar unicycle/point-observation part."""

import numpy as np

from slamlens import lie
from slamlens.cost import Problem, pose_storage

DIMS = {"point2": 2, "point3": 3}


def linear_problem(seed, n_vars=8, n_residuals=14):
    rng = np.random.default_rng(seed)
    p = Problem()
    kinds = {}
    for vid in range(n_vars):
        kinds[vid] = "point3" if vid % 2 else "point2"
        p.add_variable(vid, kinds[vid], rng.normal(size=DIMS[kinds[vid]]))
    blocks = []  # (ids, A, a) with r = sum_k A_k x_k + a
    for vid in range(n_vars):  # weak priors: J has full column rank
        d = DIMS[kinds[vid]]
        blocks.append(([vid], 0.3 * np.eye(d), 0.3 * rng.normal(size=d)))
    for _ in range(n_residuals):
        ids = sorted(rng.choice(n_vars, size=rng.integers(1, 4), replace=False).tolist())
        cols = sum(DIMS[kinds[v]] for v in ids)
        m = int(rng.integers(2, 5))
        blocks.append((ids, rng.normal(size=(m, cols)), rng.normal(size=m)))
    for ids, A, a in blocks:
        x_star = [np.zeros(DIMS[kinds[v]]) for v in ids]
        p.add_linear_prior(ids, A, a, x_star)  # R (x - 0) + r0 = A x + a
    return p, kinds, blocks


def stacked(p, kinds, blocks):
    """(J, C) at the problem's current values, columns ordered by variable id."""
    offsets, n = {}, 0
    for vid in sorted(kinds):
        offsets[vid] = n
        n += DIMS[kinds[vid]]
    J = np.zeros((sum(A.shape[0] for _, A, _ in blocks), n))
    C = np.zeros(J.shape[0])
    row = 0
    for ids, A, a in blocks:
        col = 0
        for v in ids:
            d = DIMS[kinds[v]]
            J[row:row + A.shape[0], offsets[v]:offsets[v] + d] = A[:, col:col + d]
            col += d
        C[row:row + A.shape[0]] = A @ np.concatenate([p.value(v) for v in ids]) + a
        row += A.shape[0]
    return J, C, offsets


CHARTS = ["traditional_global", "traditional_local", "right_invariant"]


def add_random_poses_with_priors(p, rng, n_poses):
    """Poses 0..n_poses-1 at random (charts cycling), each with a prior taken at a nearby pose."""
    for i in range(n_poses):
        R = np.asarray(lie.so3_exp(0.3 * rng.normal(size=3)))
        value = pose_storage(R, rng.normal(size=3))
        p.add_variable(i, "pose", value, chart=CHARTS[i % 3])
        p.add_prior(i, pose_storage(np.asarray(lie.so3_exp(0.1 * rng.normal(size=3))) @ R,
                                    value[9:] + 0.1 * rng.normal(size=3)), 3 * np.eye(6))  # fmt: skip


def nonlinear_problem(seed, n_poses=4, n_points=6):
    """Poses 0..n_poses-1 (charts cycling), landmarks 100.., planar robot 200/201 and planar point 300, a
    right-invariant nav state 400 and a bias 401 tied to pose 0 by a linear prior taken at a nearby point."""
    rng = np.random.default_rng(seed)
    p = Problem()
    add_random_poses_with_priors(p, rng, n_poses)
    for j in range(n_points):
        f = rng.normal(size=3) * 3
        p.add_variable(100 + j, "point3", f)
        for i in rng.choice(n_poses, size=3, replace=False):
            p.add_residual("relative_position", [int(i), 100 + j], z=rng.normal(size=3) + f,
                           sqrt_information=2 * np.eye(3))
    p.add_variable(200, "pose2", [0.1, 0.2, 0.3])
    p.add_variable(201, "pose2", [1.0, 0.4, 0.5])
    p.add_variable(300, "point2", [2.0, 2.0])
    p.add_prior(200, [0.0, 0.0, 0.2], np.diag([10.0, 10.0, 20.0]))
    p.add_residual("planar_unicycle", [200, 201], v=1.0, omega=0.4, dt=1.0, sqrt_information=np.diag([5.0, 5.0, 8.0]))
    for i, z in ((200, [1.8, 1.9]), (201, [1.2, 1.2])):
        p.add_residual("planar_point_body", [i, 300], z=z, sqrt_information=4 * np.eye(2))
    R = np.asarray(lie.so3_exp(0.2 * rng.normal(size=3)))
    nav = np.concatenate([R.ravel(order="F"), rng.normal(size=3), rng.normal(size=3)])
    p.add_variable(400, "nav_state", nav, chart="right_invariant")
    p.add_variable(401, "bias", 0.1 * rng.normal(size=6))
    p.add_prior(400, nav, 2 * np.eye(9))
    p.add_prior(401, np.zeros(6), 10 * np.eye(6))
    nav_star = nav.copy()
    nav_star[:9] = (np.asarray(lie.so3_exp(0.05 * rng.normal(size=3))) @ R).ravel(order="F")
    nav_star[9:] += 0.05 * rng.normal(size=6)
    pose0_star = p.value(0).copy()
    pose0_star[9:] += 0.05 * rng.normal(size=3)
    p.add_linear_prior([400, 401, 0], rng.normal(size=(12, 21)), rng.normal(size=12),
                       [nav_star, np.zeros(6), pose0_star])
    return p


def residual_rows(p):
    """{residual id: slice of its rows} in slamlens.solve.linearize's stacked J."""
    rows, start = {}, 0
    for r in p.residual_ids():
        dim = p.evaluate(r)[0].size
        rows[r] = slice(start, start + dim)
        start += dim
    return rows


def block_columns(ids, offsets, p, vid):
    d = {"pose": 6, "point3": 3, "pose2": 3, "point2": 2, "nav_state": 9, "bias": 6, "inverse_depth": 3}[p.kind(vid)]
    o = offsets[ids.index(vid)]
    return np.arange(o, o + d)
