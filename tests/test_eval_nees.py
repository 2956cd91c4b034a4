"""NEES (P2 eq. 26), its chi-square band and RMSE over runs (P2 eq. 27), on samples from a known covariance."""

import numpy as np
import pytest
from eval_samples import smooth_trajectory, states_of
from scipy.stats import chi2

from slamlens import lie
from slamlens.eval import monte_carlo_from_dirs, nees, nees_band, rmse_over_runs, state_errors
from slamlens.io.run_output import CovarianceSeries, RunInfo, write_run_output
from slamlens.eval.state_error import POSE, POSITION
from slamlens.io.states import NavStates
from slamlens.manifold import CHART_KINDS, nav_bias_chart


def random_covariance(rng, n=15):
    A = rng.normal(size=(n, n)) * 0.05
    return A @ A.T + np.diag(rng.uniform(1e-4, 4e-3, n))


def truth_from(est, deltas, chart):
    """x_true = x_est [+] delta per frame, in the given chart."""
    product = nav_bias_chart(chart)
    p, q, v, bg, ba = [], [], [], [], []
    for k in range(len(est)):
        R, vk, pk, b = product.plus(lie.quat_to_rot(est.q_wxyz[k]), est.v[k], est.p[k],
                                    np.hstack([est.b_g[k], est.b_a[k]]), deltas[k])  # fmt: skip
        p.append(pk), q.append(lie.rot_to_quat(R)), v.append(vk), bg.append(b[:3]), ba.append(b[3:])
    return NavStates(est.t_ns.copy(), *(np.array(x) for x in (p, q, v, bg, ba)))


def test_band_matches_scipy_and_bar_shalom():
    # Bar-Shalom, Li, Kirubarajan (2004) Sec. 5.4.2: 50 runs of a 2-dof error give the 95 % band [1.5, 2.6].
    low, high = nees_band(2, 50)
    assert (round(low, 1), round(high, 1)) == (1.5, 2.6)
    for dof, runs in ((3, 100), (6, 100), (3, 1)):
        low, high = nees_band(dof, runs)
        assert low == pytest.approx(chi2.ppf(0.025, dof * runs) / runs, rel=1e-12)
        assert high == pytest.approx(chi2.ppf(0.975, dof * runs) / runs, rel=1e-12)
    with pytest.raises(ValueError):
        nees_band(0, 10)


@pytest.mark.parametrize("chart", CHART_KINDS)
def test_state_error_inverts_the_chart(chart):
    rng = np.random.default_rng(1)
    est = states_of(smooth_trajectory(n=50, seed=2))
    deltas = rng.normal(scale=0.2, size=(50, 15))
    errors = state_errors(truth_from(est, deltas, chart), est, chart)
    np.testing.assert_allclose(errors, deltas, atol=1e-9)


def test_nees_of_samples_from_the_covariance_averages_to_the_dof():
    rng = np.random.default_rng(3)
    m = 4000
    P = np.array([random_covariance(rng) for _ in range(m)])
    e = np.array([rng.multivariate_normal(np.zeros(15), Pk) for Pk in P])
    for idx in (POSITION, POSE, np.arange(15)):
        values = nees(e, P, idx)
        d = idx.size
        # m * mean is chi-square with m d dof; 99.9 % two-sided bound, so this fails by chance 1 in 1000 seeds.
        low, high = chi2.ppf([0.0005, 0.9995], m * d) / m
        assert low < values.mean() < high
    wrong = nees(e, P * 0.5, POSE)  # an over-confident covariance must be detected (expected mean 12)
    assert wrong.mean() > 10


def test_band_covers_95_percent_of_averaged_nees():
    rng = np.random.default_rng(4)
    runs, epochs, dof = 20, 2000, 3
    P = np.tile(np.diag([0.1, 0.2, 0.3]), (epochs, 1, 1))
    averaged = np.mean([nees(rng.normal(size=(epochs, 3)) * np.sqrt([0.1, 0.2, 0.3]), P, np.arange(3))
                        for _ in range(runs)], axis=0)  # fmt: skip
    low, high = nees_band(dof, runs)
    inside = np.mean((averaged >= low) & (averaged <= high))
    # Binomial(2000, 0.95) has std 0.49 %: 4 std either side.
    assert abs(inside - 0.95) < 0.02


def test_singular_covariance_is_reported():
    P = np.tile(np.eye(15), (3, 1, 1))
    P[1, 6, 6] = 0.0
    with pytest.raises(ValueError, match="epoch index 1"):
        nees(np.zeros((3, 15)), P, POSITION)


def write_mc_runs(folder, chart, runs=12, frames=30, bad_final_run=False):
    """Monte Carlo run folders whose errors are drawn from their own stated covariance."""
    rng = np.random.default_rng(5)
    est = states_of(smooth_trajectory(n=frames, seed=6), seed=7)  # the estimate, shared by all runs
    P = np.array([random_covariance(rng) for _ in range(frames)])
    dirs, all_errors = [], []
    for r in range(runs):
        deltas = np.array([rng.multivariate_normal(np.zeros(15), Pk) for Pk in P])
        if bad_final_run and r == runs - 1:
            deltas[-1, 6:9] += 500.0  # final position 500 m off: not a successful run
        truth_run = truth_from(est, deltas, chart)  # each run has its own truth = est [+] delta
        all_errors.append(state_errors(truth_run, est, chart))
        run_dir = folder / f"run_{r:03d}"
        write_run_output(run_dir, RunInfo(estimator="fake", seed=r), states=est,
                         covariance=CovarianceSeries(est.t_ns, P, chart), groundtruth=truth_run)  # fmt: skip
        dirs.append(run_dir)
    return dirs, np.array(all_errors), P


@pytest.mark.parametrize("chart", ["traditional_global", "right_invariant"])
def test_monte_carlo_over_run_folders(tmp_path, chart):
    dirs, errors, P = write_mc_runs(tmp_path, chart)
    result = monte_carlo_from_dirs(dirs)
    assert result.successful == result.runs == len(dirs)
    expected = np.mean([nees(e, P, POSE) for e in errors], axis=0)
    np.testing.assert_allclose(result.nees["pose"], expected, rtol=1e-6)
    np.testing.assert_allclose(result.rmse["position"], rmse_over_runs(errors, POSITION), rtol=1e-6)
    # The run-and-epoch average is chi-square with runs * epochs * 6 dof: 99.9 % bound.
    n = len(dirs) * errors.shape[1]
    assert chi2.ppf(0.0005, n * 6) / n < result.nees["pose"].mean() < chi2.ppf(0.9995, n * 6) / n
    assert set(result.rmse) == {"position", "orientation", "gyro_bias", "accel_bias"}
    summary = result.summary(last_seconds=0.5)
    assert summary["nees_pose_band95"] == list(nees_band(6, len(dirs)))


def test_monte_carlo_excludes_failed_and_diverged_runs(tmp_path):
    dirs, _, _ = write_mc_runs(tmp_path, "traditional_global", runs=5, bad_final_run=True)
    failed = tmp_path / "failed"
    write_run_output(failed, RunInfo(estimator="fake", status="failed", message="diverged at frame 3"))
    result = monte_carlo_from_dirs([*dirs, failed])
    assert (result.runs, result.successful) == (6, 4)
    reasons = " ".join(r for _, r in result.excluded)
    assert "final position error" in reasons and "diverged at frame 3" in reasons
