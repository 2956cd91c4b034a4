"""P1 Thm 5.5 for smart factors: on the simulated VIO window (vio_window.py: four NavState + Bias states, IMU
residuals), one Gauss-Newton step with a smart reprojection residual per landmark gives the same state increment
and the same information (J^T J on the states) as one step with the landmarks as Point3 variables, started at the
points the smart residuals triangulate -- the landmarks are eliminated (Schur complement) either way. Numpy
Gauss-Newton, independent of the solver layer."""

import numpy as np
import pytest

from slamlens.models import ReprojectionResidual, SmartReprojectionResidual, make_gate
from smart_scene import EVALUATION_GATE, pixels, point_ahead, stereo_rig
from vio_window import NUM_STATES, SETUPS, Window

NAV = [2 * k for k in range(NUM_STATES)]  # NavState indices in Window.values


def imu_window(name):
    """The window's states and IMU residuals only (its anchored landmarks dropped)."""
    win = Window(*SETUPS[name])
    win.blocks = win.blocks[:NUM_STATES - 1]
    win.values, win.kinds = win.values[:2 * NUM_STATES], win.kinds[:2 * NUM_STATES]
    return win


def tracks(win, rig, rng):
    """Eight landmarks 3-7 m ahead of state 1, each seen by 3 or 4 states, mono or stereo per view, 1 px noise:
    [(state indices, views)]."""
    out = []
    for j in range(8):
        p_W = point_ahead(win.values[NAV[1]], rig, [rng.uniform(-1.2, 1.2), rng.uniform(-0.8, 0.8),
                                                    rng.uniform(3.0, 7.0)])  # fmt: skip
        states = list(range(NUM_STATES)) if j % 2 == 0 else sorted(rng.choice(NUM_STATES, 3, replace=False))
        views = []
        for k in states:
            cams, T_BC, uv = pixels(rig, win.values[NAV[k]], p_W, stereo=(j + k) % 3 == 0)
            views.append((cams, T_BC, uv + rng.normal(0.0, 1.0, uv.shape)))
        out.append(([NAV[k] for k in states], views))
    return out


def gn_step(win, blocks):
    """One Gauss-Newton step with NavState 0 and Bias 0 held, as a prior would hold them (the gauge; and over
    0.6 s the biases are weakly observed: with Bias 0 free J^T J has condition 1e10 and the two steps agree to
    only 6e-9): (increment, J^T J) over the other variables."""
    off = win.offsets()
    free = np.arange(off[2], off[-1])
    r = win.residual(blocks)
    J = win.jacobian(blocks)[:, free]
    H = J.T @ J
    return -np.linalg.solve(H, J.T @ r), H


@pytest.mark.parametrize("name", ["traditional_exact", "right_invariant_identity"])
def test_smart_gauss_newton_step_equals_the_step_with_landmark_variables(name):
    rig = stereo_rig()
    rng = np.random.default_rng(11)
    win = imu_window(name)
    observed = tracks(win, rig, rng)  # pixels from the true states
    delta = np.zeros(win.offsets()[-1])
    delta[15:] = rng.normal(0.0, 1.0, delta.size - 15) * np.tile(np.r_[[1e-3] * 6, [0.02] * 3, [1e-3] * 6], 4)[15:]
    win.apply_step(delta)  # estimates off the truth; state 0 stays

    smart = []
    for idx, views in observed:
        block = SmartReprojectionResidual("nav_state", views, 1.0, make_gate(**EVALUATION_GATE))
        smart.append((block, idx))
    step_smart, H_smart = gn_step(win, win.blocks + smart)

    n_states = len(win.values)
    full = list(win.blocks)
    for (block, idx), (_, views) in zip(smart, observed):
        tri = block.triangulate_point([win.values[i] for i in idx])
        assert tri.ok
        win.values.append(tri.point)
        win.kinds.append("landmark")
        for i, (cams, T_BC, uv) in zip(idx, views):
            full.append((ReprojectionResidual("world_point", "nav_state", cams, T_BC, uv, 1.0),
                         [i, len(win.values) - 1]))
    step_full, H_full = gn_step(win, full)

    m = win.offsets()[n_states] - win.offsets()[2]  # state columns among the free ones
    assert np.abs(step_smart).max() > 1e-3  # a real step, not a trivial one
    # Measured: steps up to 0.04, differences 6e-15.
    np.testing.assert_allclose(step_smart, step_full[:m], rtol=0.0, atol=1e-9)
    # The information on the states: the Schur complement of the landmarks.
    A, B, C = H_full[:m, :m], H_full[:m, m:], H_full[m:, m:]
    schur = A - B @ np.linalg.solve(C, B.T)
    np.testing.assert_allclose(H_smart, schur, rtol=0.0, atol=1e-9 * np.abs(schur).max())
