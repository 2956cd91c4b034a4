"""P2's central claim on a short simulated VIO window (P2 Sec. "Consistency Property", Supplementary A, C, D).

Four NavState + Bias states 0.2 s apart on the analytic motion of imu_motion.py, preintegrated IMU residuals
between them and stereo observations of landmarks anchored (inverse depth, P2 eq. 42) in the left camera of
state 1. J is the stacked whitened Jacobian; N the 4 unobservable directions (yaw about gravity, 3 translations):
P2 eq. 36 for the traditional chart (depends on v, p), eq. 51 for the right-invariant one (constant); zero for
biases and anchored landmarks (eq. 31).

1. At the true states J N = 0 in both conventions.
2. Marginalize state 0 (Schur complement of the residuals touching it, linearized at the truth; done here in
   numpy, as P1 Thm 4.2 / P2 eq. 18, independently of the solver layer), let the remaining estimates drift along
   the unobservable directions (plus small errors) and relinearize the other residuals there: the information on
   yaw, N^T H N, becomes non-zero with the traditional error (Supp. C, eq. 48) and stays zero with the
   right-invariant error and P2 eq. 25's identity Jacobians (Supp. D, eq. 55); the translations stay
   unobservable in both. With the exact right-invariant Jacobians it stays zero only while the relinearized
   residuals are zero.
"""

import numpy as np
import pytest

from imu_motion import ConstantRateMotion
from slamlens.datasets.paths import shared_data_dir
from slamlens.lie import so3_exp, so3_hat
from slamlens.models import (GRAVITY, ImuResidual, ReprojectionResidual, nav_state_storage, preintegrate,
                             split_nav_state, stereo_rig_from_euroc)

MAV0 = shared_data_dir() / "euroc" / "V1_01_easy_head" / "mav0"
NUM_STATES = 4
SPACING = 0.2
ANCHOR = 1
NOISE = dict(gyro_noise_density=1.2e-3, accel_noise_density=8e-3, gyro_random_walk=2e-5,
             accel_random_walk=5.5e-5)  # P2 Table 1
SETUPS = {  # name: (IMU convention, NavState chart, IMU Jacobians)
    "traditional_exact": ("traditional", "traditional_global", "exact"),
    "traditional_identity": ("traditional", "traditional_global", "identity"),
    "right_invariant_identity": ("right_invariant", "right_invariant", "identity"),
    "right_invariant_exact": ("right_invariant", "right_invariant", "exact"),
}


class Window:
    """Variables (nav_k, bias_k for each state, then landmarks), residual blocks and their variable indices."""

    def __init__(self, convention, chart, jacobians):
        self.chart = chart
        motion = ConstantRateMotion(R0=so3_exp([0.1, -0.05, 0.3]), v0=(0.8, 0.3, 0.1), omega=(0.4, -0.3, 0.6),
                                    accel_world=(0.5, -0.4, 0.3))
        bg, ba = np.array([0.003, -0.002, 0.001]), np.array([0.02, -0.01, 0.03])
        self.values, self.kinds = [], []
        for k in range(NUM_STATES):
            self.values += [motion.nav_state(k * SPACING), np.concatenate([bg, ba])]
            self.kinds += ["nav", "bias"]
        self.blocks = []  # (block, [variable indices], touches state 0)
        for k in range(NUM_STATES - 1):
            dt, gyro, accel = motion.samples(k * SPACING, (k + 1) * SPACING, 0.005, bg, ba)
            pim = preintegrate(dt, gyro, accel, bg, ba, NOISE["gyro_noise_density"], NOISE["accel_noise_density"],
                               NOISE["gyro_random_walk"], NOISE["accel_random_walk"])
            block = ImuResidual(pim, convention, jacobians, self.values[2 * k])
            self.blocks.append((block, [2 * k, 2 * k + 1, 2 * k + 2, 2 * k + 3]))
        self.add_landmarks(np.random.default_rng(1))

    def add_landmarks(self, rng):
        rig = stereo_rig_from_euroc(MAV0 / "cam0" / "sensor.yaml", MAV0 / "cam1" / "sensor.yaml")
        cams, T_BC = [rig.left, rig.right], [rig.T_BC_left, rig.T_BC_right]
        for _ in range(10):
            p_A = np.array([rng.uniform(-1.5, 1.5), rng.uniform(-1.0, 1.0), rng.uniform(3.0, 7.0)])
            lm_index = len(self.values)
            self.values.append(np.array([p_A[0] / p_A[2], p_A[1] / p_A[2], 1.0 / p_A[2]]))
            self.kinds.append("landmark")
            T_WA = self.body_matrix(ANCHOR) @ rig.T_BC_left
            p_W = T_WA[:3, :3] @ p_A + T_WA[:3, 3]
            for k in range(NUM_STATES):
                uv = []
                for cam, T in zip(cams, T_BC):
                    T_WC = self.body_matrix(k) @ T
                    pix, ok = cam.project((T_WC[:3, :3].T @ (p_W - T_WC[:3, 3]))[None, :])
                    assert ok[0]
                    uv.append(pix[0])
                if k == ANCHOR:
                    block = ReprojectionResidual("inverse_depth_anchor_body", "nav_state", cams, T_BC, np.array(uv),
                                                 1.0, rig.T_BC_left)
                    self.blocks.append((block, [lm_index]))
                else:
                    block = ReprojectionResidual("inverse_depth", "nav_state", cams, T_BC, np.array(uv), 1.0,
                                                 rig.T_BC_left)
                    self.blocks.append((block, [2 * k, 2 * ANCHOR, lm_index]))

    def body_matrix(self, k):
        R, _, p = split_nav_state(self.values[2 * k])
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        return T

    def dims(self):
        return [{"nav": 9, "bias": 6, "landmark": 3}[kind] for kind in self.kinds]

    def offsets(self):
        return np.concatenate([[0], np.cumsum(self.dims())])

    def jacobian(self, blocks):
        """Stacked whitened Jacobian of the given blocks over all variables, at the current values."""
        off = self.offsets()
        rows = []
        for block, idx in blocks:
            charts = [self.chart if self.kinds[i] == "nav" else "traditional_global" for i in idx]
            _, J = block.evaluate([self.values[i] for i in idx], charts)
            row = np.zeros((block.residual_dim, off[-1]))
            for i, Ji in zip(idx, J):
                row[:, off[i]:off[i + 1]] = Ji
            rows.append(row)
        return np.vstack(rows)

    def nullspace(self):
        """N of P2 eq. 29: eq. 36 (traditional) or eq. 51 (right-invariant) per NavState, zero elsewhere."""
        off = self.offsets()
        N = np.zeros((off[-1], 4))
        g = GRAVITY / np.linalg.norm(GRAVITY)
        for i, kind in enumerate(self.kinds):
            if kind != "nav":
                continue
            _, v, p = split_nav_state(self.values[i])
            block = np.zeros((9, 4))
            block[0:3, 0] = g
            block[6:9, 1:4] = np.eye(3)
            if self.chart == "traditional_global":
                block[3:6, 0] = -so3_hat(v) @ g
                block[6:9, 0] = -so3_hat(p) @ g
            N[off[i]:off[i + 1]] = block
        return N

    def move_estimates(self, rng, keep, yaw=0.3, shift=(1.0, -0.5, 0.3), noise=1e-2):
        """P2's s1 -> s2 for every variable not in `keep`: the estimates drift along the unobservable directions
        (a finite yaw about gravity and shift, P2 eq. 28, under which every residual is unchanged) and pick up
        small errors (rotation noise / 10, velocity and position `noise`)."""
        g = GRAVITY / np.linalg.norm(GRAVITY)
        R_yaw = so3_exp(g * yaw)
        for i, kind in enumerate(self.kinds):
            if i in keep:
                continue
            if kind == "nav":
                R, v, p = split_nav_state(self.values[i])
                self.values[i] = nav_state_storage(so3_exp(rng.normal(0, noise / 10, 3)) @ R_yaw @ R,
                                                   R_yaw @ v + rng.normal(0, noise, 3),
                                                   R_yaw @ p + np.asarray(shift) + rng.normal(0, noise, 3))
            elif kind == "bias":
                self.values[i] = self.values[i] + rng.normal(0, noise / 10, 6)
            else:  # anchored in a camera: untouched by the drift (P2 eq. 31)
                self.values[i] = self.values[i] + rng.normal(0, noise / 10, 3)


def unit_columns(N):
    return N / np.linalg.norm(N, axis=0)


def directional_information(H, N):
    """diag(N^T H N): the information the linearized cost holds on each unobservable coordinate of xi (P2 eq. 28),
    yaw in rad^-2 and translations in m^-2 (N's yaw column is per radian about the unit gravity direction)."""
    return np.einsum("ij,ik,kj->j", N, H, N)


def marginalize_and_relinearize(name, noise):
    win = Window(*SETUPS[name])
    state0 = {0, 1}  # nav_0, bias_0
    touching = [(b, idx) for b, idx in win.blocks if state0 & set(idx)]
    others = [(b, idx) for b, idx in win.blocks if not state0 & set(idx)]
    # Marginalization at s1 (the truth): Schur complement of the linearized residuals touching state 0.
    J_m = win.jacobian(touching)
    H = J_m.T @ J_m
    m = np.arange(win.offsets()[2])  # columns of nav_0 and bias_0
    k = np.arange(win.offsets()[2], win.offsets()[-1])
    H_prior = H[np.ix_(k, k)] - H[np.ix_(k, m)] @ np.linalg.solve(H[np.ix_(m, m)], H[np.ix_(m, k)])
    N_s1 = win.nullspace()[k]
    before = directional_information(H_prior, N_s1)
    # s2: the remaining estimates move, the other residuals are relinearized there; the prior keeps its s1
    # Jacobian (P2 eq. 18) and meets the nullspace evaluated at the latest estimates (P2 Supp. A).
    win.move_estimates(np.random.default_rng(5), keep=state0, noise=noise)
    J_o = win.jacobian(others)[:, k]
    H_total = H_prior + J_o.T @ J_o
    return before, directional_information(H_total, win.nullspace()[k])


@pytest.mark.parametrize("name", list(SETUPS))
def test_unobservable_directions_before_marginalization(name):
    win = Window(*SETUPS[name])
    J = win.jacobian(win.blocks)
    N = unit_columns(win.nullspace())
    # Exact zeros up to round-off: |J| ~ 1e5 (whitened IMU rows), |J N| ~ 1e-9 measured.
    assert np.abs(J @ N).max() < 1e-8 * np.abs(J).max()
    # And N spans the whole nullspace: J has exactly 4 vanishing singular values.
    s = np.linalg.svd(J / np.linalg.norm(J, axis=0), compute_uv=False)
    assert s[-4:].max() < 1e-9 * s[0]
    assert s[-5] > 1e-6 * s[0]


# "Zero" information: H's largest eigenvalue is ~1e10 (whitened IMU rows), so round-off in N^T H N is ~1e10 *
# 1e-16 * |N|^2 * dims ~ 1e-5; measured <= 2e-8. Spurious information is measured at 230 rad^-2 (drift only,
# a spurious yaw std of 0.07 rad after one marginalization) to 1.3e4 rad^-2 (with residuals).
ZERO_INFO = 1e-4
# noise = 0: the estimates drift exactly along the unobservable directions (residuals stay zero);
# noise = 1e-2: they also move off them (IMU residuals of a few sigma).
NOISE_LEVELS = [0.0, 1e-2]


@pytest.mark.parametrize("noise", NOISE_LEVELS)
@pytest.mark.parametrize("name", ["traditional_exact", "traditional_identity"])
def test_traditional_error_gains_spurious_yaw_information(name, noise):
    before, after = marginalize_and_relinearize(name, noise)
    assert np.abs(before).max() < ZERO_INFO  # the prior itself respects N at s1
    assert after[0] > 10.0  # yaw is now "observed"
    assert np.abs(after[1:]).max() < ZERO_INFO  # translations stay unobservable (N_t is constant, eq. 36)


@pytest.mark.parametrize("noise", NOISE_LEVELS)
def test_right_invariant_error_keeps_yaw_unobservable(noise):
    before, after = marginalize_and_relinearize("right_invariant_identity", noise)
    assert np.abs(before).max() < ZERO_INFO
    assert np.abs(after).max() < ZERO_INFO  # yaw and translations: round-off only


def test_right_invariant_exact_jacobians():
    """With the exact A_j, A_{j|i} of eq. 53 the world-frame error is only equivariant, so J N = O(residual):
    no leak while the estimates drift along N, a leak once residuals are non-zero (P2 Fig. 4's 'slight
    inconsistency', the reason RI-FLS uses eq. 25)."""
    _, drift_only = marginalize_and_relinearize("right_invariant_exact", 0.0)
    assert np.abs(drift_only).max() < ZERO_INFO
    _, with_residuals = marginalize_and_relinearize("right_invariant_exact", 1e-2)
    assert with_residuals[0] > 10.0  # measured 1.4e4 rad^-2, and ~60-95 m^-2 on the translations
