"""P1 Thm 5.1-5.3: the standard EKF-SLAM of P1's appendix (Alg. 5-8: Pose2 robot, 2-D point features, unicycle
dynamics, feature augmentation by the inverse observation map), implemented here as the reference, and the
framework's EKF -- augmentation = GN step (Thm 5.1), update = GN step (Thm 5.2), propagation = marginalizing the
previous state (Thm 5.3) -- give the same mean and covariance after every sub-step of a 200-step run, to 1e-8.
After each GN step the framework keeps the quadratic model as a linear prior (P1 Alg. 1, eq. 15)."""

import numpy as np
import pytest

import planar_reference as ref
from slamlens.cost import Problem, storage_plus
from slamlens.solve import Solver

V, OMEGA, DT, STEPS, RANGE = 1.0, 0.2, 0.5, 200, 4.0
SIGMA_W = np.diag([0.03, 0.03, 0.01]) ** 2
SIGMA_V = np.diag([0.1, 0.15]) ** 2
SIGMA_0 = np.diag([0.02, 0.02, 0.01]) ** 2
TOL = 1e-8


class StandardEkf:
    """P1 Alg. 5 with Alg. 6 (augmentation), 7 (update), 8 (propagation)."""

    def __init__(self, mu0, frame):
        self.mu, self.Sigma, self.frame = np.array(mu0, float), SIGMA_0.copy(), frame

    def augment(self, zs):  # Alg. 6
        x = self.mu[:3]
        Lx = np.vstack([ref.L(x, z, self.frame)[0] for z in zs])
        Lz = np.zeros((2 * len(zs), 2 * len(zs)))
        for k, z in enumerate(zs):
            Lz[2 * k:2 * k + 2, 2 * k:2 * k + 2] = ref.L(x, z, self.frame)[1]
        Sv = np.kron(np.eye(len(zs)), SIGMA_V)
        S_x = self.Sigma[:, :3]  # [Sigma_xx; Sigma_fx]
        new_block = Lx @ self.Sigma[:3, :3] @ Lx.T + Lz @ Sv @ Lz.T
        self.Sigma = np.block([[self.Sigma, S_x @ Lx.T], [Lx @ S_x.T, new_block]])
        self.mu = np.concatenate([self.mu] + [ref.ell(x, z, self.frame) for z in zs])

    def update(self, observed):  # Alg. 7; observed: [(feature index, z)]
        n = self.mu.size
        H = np.zeros((2 * len(observed), n))
        innovation = np.zeros(2 * len(observed))
        for k, (j, z) in enumerate(observed):
            f = self.mu[3 + 2 * j:5 + 2 * j]
            Hx, Hf = ref.H(self.mu[:3], f, self.frame)
            H[2 * k:2 * k + 2, :3] = Hx
            H[2 * k:2 * k + 2, 3 + 2 * j:5 + 2 * j] = Hf
            innovation[2 * k:2 * k + 2] = z - ref.h(self.mu[:3], f, self.frame)
        S = H @ self.Sigma @ H.T + np.kron(np.eye(len(observed)), SIGMA_V)
        K = self.Sigma @ H.T @ np.linalg.inv(S)
        self.mu = self.mu + K @ innovation
        self.mu[2] = ref.wrap(self.mu[2])
        self.Sigma = self.Sigma - K @ H @ self.Sigma

    def propagate(self):  # Alg. 8
        Gt = ref.G(self.mu[:3], V, OMEGA, DT)
        self.mu[:3] = ref.g(self.mu[:3], V, OMEGA, DT)
        self.Sigma[:3, :] = Gt @ self.Sigma[:3, :]
        self.Sigma[:, :3] = self.Sigma[:, :3] @ Gt.T
        self.Sigma[:3, :3] += SIGMA_W


class FrameworkEkf:
    """The same filter as moves on the running cost: add variables/residuals, GN step, marginalization step."""

    def __init__(self, mu0, frame):
        self.p, self.solver, self.frame = Problem(), Solver(), frame
        self.x, self.features = 0, []
        self.p.add_variable(0, "pose2", mu0)
        self.p.add_prior(0, mu0, ref.sqrt_information(SIGMA_0))
        self.Sv = ref.sqrt_information(SIGMA_V)

    def observe(self, fid, z):
        self.p.add_residual(f"planar_point_{self.frame}", [self.x, fid], z=z, sqrt_information=self.Sv)

    def gn_step(self):
        r = self.solver.gn_step(self.p, want_information=True, replace_with_prior=True)
        return self.state(r.ids), np.linalg.inv(r.information)

    def augment(self, zs):  # Thm 5.1
        for z in zs:
            fid = 1000 + len(self.features)
            self.features.append(fid)
            self.p.add_variable(fid, "point2", ref.ell(self.p.value(self.x), z, self.frame))
            self.observe(fid, z)
        return self.gn_step()

    def update(self, observed):  # Thm 5.2
        for j, z in observed:
            self.observe(self.features[j], z)
        return self.gn_step()

    def propagate(self):  # Thm 5.3
        nxt = self.x + 1
        self.p.add_variable(nxt, "pose2", ref.g(self.p.value(self.x), V, OMEGA, DT))
        self.p.add_residual("planar_unicycle", [self.x, nxt], v=V, omega=OMEGA, dt=DT,
                            sqrt_information=ref.sqrt_information(SIGMA_W))
        m = self.solver.marginalize(self.p, [self.x])
        self.x = nxt
        assert m.blanket == [nxt] + self.features
        # Mean of the prior left by eq. (9)-(10): x_K* [+] (-H'^{-1} b').
        step = -np.linalg.solve(m.information, m.gradient)
        mean, at = [], 0
        for vid in m.blanket:
            kind, d = self.p.kind(vid), (3 if vid == nxt else 2)
            mean.append(storage_plus(kind, self.p.value(vid), step[at:at + d]))
            at += d
        return np.concatenate(mean), np.linalg.inv(m.information)

    def state(self, ids):
        assert ids == [self.x] + self.features
        return np.concatenate([self.p.value(v) for v in ids])


def assert_same(framework, standard, what):
    mean, cov = framework
    diff = mean - standard.mu
    diff[2] = ref.wrap(diff[2])
    np.testing.assert_allclose(diff, 0.0, atol=TOL * max(1.0, np.abs(standard.mu).max()), err_msg=what)
    np.testing.assert_allclose(cov, standard.Sigma, atol=TOL * max(1.0, np.abs(standard.Sigma).max()), err_msg=what)


@pytest.mark.parametrize("frame", ["body", "world"])
def test_framework_ekf_equals_standard_ekf_slam_at_every_step_of_a_200_step_run(frame):
    rng = np.random.default_rng(11)
    landmarks = rng.uniform([-7.0, -2.0], [7.0, 12.0], size=(14, 2))
    x_true = np.array([0.0, 0.0, 0.0])
    mu0 = x_true + rng.multivariate_normal(np.zeros(3), SIGMA_0)
    standard, framework = StandardEkf(mu0, frame), FrameworkEkf(mu0, frame)
    in_state, counts = [], {"augment": 0, "update": 0, "propagate": 0}
    for t in range(STEPS):
        visible = [j for j in range(len(landmarks)) if np.linalg.norm(landmarks[j] - x_true[:2]) < RANGE]
        z = {j: ref.h(x_true, landmarks[j], frame) + rng.multivariate_normal(np.zeros(2), SIGMA_V) for j in visible}
        new = [j for j in visible if j not in in_state]
        old = [(in_state.index(j), z[j]) for j in visible if j in in_state]
        if new:
            standard.augment([z[j] for j in new])
            assert_same(framework.augment([z[j] for j in new]), standard, f"augmentation at step {t} (Thm 5.1)")
            in_state += new
            counts["augment"] += 1
        if old:
            standard.update(old)
            assert_same(framework.update(old), standard, f"update at step {t} (Thm 5.2)")
            counts["update"] += 1
        if t < STEPS - 1:
            x_true = ref.g(x_true, V, OMEGA, DT) + rng.multivariate_normal(np.zeros(3), SIGMA_W)
            standard.propagate()
            assert_same(framework.propagate(), standard, f"propagation after step {t} (Thm 5.3)")
            counts["propagate"] += 1
    # The run exercised every move many times, with a growing map.
    assert len(in_state) >= 8 and counts["augment"] >= 8 and counts["update"] >= 150
