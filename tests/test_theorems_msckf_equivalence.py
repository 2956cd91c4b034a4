"""P1 Thm 5.5 and 5.6 on a planar MSCKF (the theorems are about the linear algebra, so Pose2 clones, Point2
features and relative-position observations stand in for SE(3) and pixels):
- Thm 5.5: the classic feature update (P1 Alg. 11: project the stacked residual on the left null space of H_f,
  QR-compress A^T H_x = Q T, Kalman-update with T) equals marginalizing the features from the running cost and
  taking a GN step on what remains;
- Thm 5.6: the classic propagation (Alg. 12) equals marginalizing the previous IMU state after adding the
  dynamics residual to the new one."""

import numpy as np
import pytest

import planar_reference as ref
from slamlens.cost import Problem, storage_plus
from slamlens.solve import Solver

SIGMA_PX = 0.05  # isotropic measurement noise, as Alg. 11 assumes (R = sigma^2 I)
N_CLONES = 5
IMU, CLONES = 0, list(range(1, N_CLONES + 1))


def random_window(rng, frame):
    """True clones along a curve, features, a prior N(mu, Sigma) on (x_IMU, clones), observations."""
    truth = [np.array([0.6 * k, 0.1 * k * k, 0.15 * k]) for k in range(N_CLONES + 1)]
    features = rng.uniform([-1.0, 2.0], [4.0, 5.0], size=(3, 2))
    n = 3 * (N_CLONES + 1)
    Sigma = ref.random_spd(rng, n, 0.01)
    mu = np.concatenate(truth) + rng.multivariate_normal(np.zeros(n), Sigma)
    observations = []  # (clone id, feature index, z)
    for j in range(len(features)):
        for c in rng.choice(CLONES, size=3, replace=False):
            z = ref.h(truth[c], features[j], frame) + SIGMA_PX * rng.normal(size=2)
            observations.append((int(c), j, z))
    f_star = features + 0.05 * rng.normal(size=features.shape)  # triangulated estimates
    return mu, Sigma, observations, f_star


def classic_msckf_update(mu, Sigma, observations, f_star, frame):
    """P1 Alg. 11 (with the projected residual Q^T A^T (z - h) in line 11, where the dimensions require it)."""
    n, m, nf = mu.size, 2 * len(observations), 2 * len(f_star)
    Hx, Hf, r = np.zeros((m, n)), np.zeros((m, nf)), np.zeros(m)
    for k, (c, j, z) in enumerate(observations):
        x = mu[3 * c:3 * c + 3]
        hx, hf = ref.H(x, f_star[j], frame)
        Hx[2 * k:2 * k + 2, 3 * c:3 * c + 3] = hx
        Hf[2 * k:2 * k + 2, 2 * j:2 * j + 2] = hf
        r[2 * k:2 * k + 2] = z - ref.h(x, f_star[j], frame)
    Q_full, _ = np.linalg.qr(Hf, mode="complete")
    A = Q_full[:, nf:]  # orthonormal basis of the left null space of H_f
    Q, T = np.linalg.qr(A.T @ Hx)
    Rn = SIGMA_PX ** 2 * np.eye(Q.shape[1])  # Q^T A^T R A Q
    info = np.linalg.inv(Sigma) + T.T @ np.linalg.solve(Rn, T)
    mean = mu + np.linalg.solve(info, T.T @ np.linalg.solve(Rn, Q.T @ A.T @ r))
    return mean, np.linalg.inv(info)


def window_problem(mu, Sigma):
    p = Problem()
    for vid in [IMU] + CLONES:
        p.add_variable(vid, "pose2", mu[3 * vid:3 * vid + 3])
    p.add_linear_prior([IMU] + CLONES, ref.sqrt_information(Sigma), np.zeros(mu.size),
                       [mu[3 * v:3 * v + 3] for v in [IMU] + CLONES])
    return p


@pytest.mark.parametrize("frame", ["body", "world"])
@pytest.mark.parametrize("seed", range(3))
def test_msckf_nullspace_update_equals_marginalizing_the_features(frame, seed):
    rng = np.random.default_rng(seed)
    mu, Sigma, observations, f_star = random_window(rng, frame)
    expected_mean, expected_cov = classic_msckf_update(mu, Sigma, observations, f_star, frame)

    p = window_problem(mu, Sigma)
    for j, f in enumerate(f_star):
        p.add_variable(100 + j, "point2", f)
    for c, j, z in observations:
        p.add_residual(f"planar_point_{frame}", [c, 100 + j], z=z, sqrt_information=np.eye(2) / SIGMA_PX)
    solver = Solver()
    solver.marginalize(p, [100 + j for j in range(len(f_star))])
    step = solver.gn_step(p, want_information=True)
    assert step.ids == [IMU] + CLONES
    mean = np.concatenate([p.value(v) for v in step.ids])
    np.testing.assert_allclose(mean, expected_mean, atol=1e-9)
    np.testing.assert_allclose(np.linalg.inv(step.information), expected_cov, atol=1e-9 * np.abs(expected_cov).max())


@pytest.mark.parametrize("seed", range(3))
def test_msckf_propagation_equals_marginalizing_the_previous_imu_state(seed):
    rng = np.random.default_rng(seed)
    mu, Sigma, _, _ = random_window(rng, "body")
    v, omega, dt = 1.2, 0.3, 0.1
    Sigma_w = np.diag([0.02, 0.03, 0.01]) ** 2
    # Alg. 12: mu' = (g(mu_IMU), mu_x); Sigma' = diag(G, I) Sigma diag(G, I)^T + diag(Sigma_w, 0).
    Gt = ref.G(mu[:3], v, omega, dt)
    Phi = np.eye(mu.size)
    Phi[:3, :3] = Gt
    expected_cov = Phi @ Sigma @ Phi.T
    expected_cov[:3, :3] += Sigma_w
    expected_mean = np.concatenate([ref.g(mu[:3], v, omega, dt), mu[3:]])

    p = window_problem(mu, Sigma)
    new_imu = 50
    p.add_variable(new_imu, "pose2", ref.g(mu[:3], v, omega, dt))
    p.add_residual("planar_unicycle", [IMU, new_imu], v=v, omega=omega, dt=dt,
                   sqrt_information=ref.sqrt_information(Sigma_w))
    m = Solver().marginalize(p, [IMU])
    assert m.blanket == CLONES + [new_imu]
    order = [new_imu] + CLONES  # Alg. 12's order: the new IMU state first
    perm = np.concatenate([np.arange(m.blanket_offsets[m.blanket.index(v)],
                                     m.blanket_offsets[m.blanket.index(v)] + 3) for v in order])
    cov = np.linalg.inv(m.information)[np.ix_(perm, perm)]
    step = -np.linalg.solve(m.information, m.gradient)[perm]
    mean = np.concatenate([storage_plus("pose2", p.value(vid), step[3 * k:3 * k + 3]) for k, vid in enumerate(order)])
    np.testing.assert_allclose(mean, expected_mean, atol=1e-9)
    np.testing.assert_allclose(cov, expected_cov, atol=1e-9 * np.abs(expected_cov).max())
