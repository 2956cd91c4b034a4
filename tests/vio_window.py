"""A short simulated VIO window for tests: four NavState + Bias states 0.2 s apart on the analytic motion of
imu_motion.py, preintegrated IMU residuals between them (P2 Table 1 noise), and stereo observations of ten
landmarks anchored (inverse depth, P2 eq. 42) in the left camera of state 1, with the real EuRoC rig."""

import numpy as np

from euroc_head import stereo_rig
from imu_motion import ConstantRateMotion
from slamlens.lie import so3_exp, so3_hat
from slamlens.manifold import NavStateChart
from slamlens.cost import Problem, nav_state_storage, split_nav_state
from slamlens.models import GRAVITY, ImuResidual, ReprojectionResidual, preintegrate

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
    "body_exact": ("body", "traditional_global", "exact"),  # Forster's error, invariant (models/imu_residual.hpp)
}


class Window:
    """Variables (nav_k, bias_k for each state, then landmarks), residual blocks and their variable indices."""

    def __init__(self, convention, chart, jacobians, start=(0.0, 0.0, 0.0)):
        """``start``: the first state's position in the world frame (where the window is, seen from the origin)."""
        self.chart = chart
        motion = ConstantRateMotion(R0=so3_exp([0.1, -0.05, 0.3]), p0=start, v0=(0.8, 0.3, 0.1),
                                    omega=(0.4, -0.3, 0.6), accel_world=(0.5, -0.4, 0.3))  # fmt: skip
        bg, ba = np.array([0.003, -0.002, 0.001]), np.array([0.02, -0.01, 0.03])
        self.values, self.kinds = [], []
        for k in range(NUM_STATES):
            self.values += [motion.nav_state(k * SPACING), np.concatenate([bg, ba])]
            self.kinds += ["nav", "bias"]
        self.blocks = []  # (block, [variable indices])
        for k in range(NUM_STATES - 1):
            dt, gyro, accel = motion.samples(k * SPACING, (k + 1) * SPACING, 0.005, bg, ba)
            pim = preintegrate(dt, gyro, accel, bg, ba, NOISE["gyro_noise_density"], NOISE["accel_noise_density"],
                               NOISE["gyro_random_walk"], NOISE["accel_random_walk"])
            block = ImuResidual(pim, convention, jacobians, self.values[2 * k])
            self.blocks.append((block, [2 * k, 2 * k + 1, 2 * k + 2, 2 * k + 3]))
        self.add_landmarks(np.random.default_rng(1))

    def add_landmarks(self, rng):
        rig = stereo_rig()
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

    def problem(self):
        """The window as a C++ Problem: its variables (navigation states in the window's chart) and blocks."""
        kinds = {"nav": "nav_state", "bias": "bias", "landmark": "inverse_depth"}
        p = Problem()
        for i, (kind, value) in enumerate(zip(self.kinds, self.values)):
            p.add_variable(i, kinds[kind], value, self.chart if kind == "nav" else "traditional_global")
        for block, idx in self.blocks:
            block.add_to(p, idx)
        return p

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

    def residual(self, blocks):
        out = []
        for block, idx in blocks:
            charts = [self.chart if self.kinds[i] == "nav" else "traditional_global" for i in idx]
            r, _ = block.evaluate([self.values[i] for i in idx], charts)
            out.append(r)
        return np.concatenate(out)

    def apply_step(self, delta):
        """x <- x [+] delta with each NavState's chart (biases and landmarks additive)."""
        off = self.offsets()
        chart = NavStateChart(self.chart)
        for i, kind in enumerate(self.kinds):
            d = delta[off[i]:off[i + 1]]
            if kind == "nav":
                self.values[i] = nav_state_storage(*chart.plus(*split_nav_state(self.values[i]), d))
            else:
                self.values[i] = self.values[i] + d
