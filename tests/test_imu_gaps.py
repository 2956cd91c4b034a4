"""IMU gaps and odd rates never end a run with a non-positive-definite preintegration: an interval with one or no
sample, a long gap, an IMU that ends before the last frame, an IMU at the camera rate, a 2 s gap in the real
V1_01 IMU. The gap is integrated across from its bracketing samples in pieces, so the interval's covariance grows
with the gap's length, and the run's health names the gap."""

import numpy as np
import pytest

from slamlens import models
from slamlens.estimators.presets import PRESETS
from slamlens.estimators.runner import run_stream
from slamlens.io.run_output import read_run_output
from slamlens.sim import faults


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    from estimator_streams import replay_stream

    return replay_stream(tmp_path_factory.mktemp("gaps") / "stream", seed=2, duration=6.0, landmarks=40)


def _faulted(base, tmp_path, function, **kwargs):
    return faults.inject(base, tmp_path / function.__name__, function, **kwargs)


def _frame_interval(base):
    """IMU rows strictly between frames 40 and 41 (the whole interval of frame 41)."""
    data = faults.read_stream_data(base)
    t = data.seconds(data.frame_t_ns)
    return t[40] + 1e-6, t[41] - t[40] - 2e-6 + 1e-9


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_one_interval_without_samples_every_preset(base, tmp_path, preset):
    start, length = _frame_interval(base)
    stream = _faulted(base, tmp_path, faults.imu_gap, start_s=start, length_s=length)
    result = run_stream(stream, tmp_path / "run", preset, progress=False)
    assert result.failure == "", result.failure
    run = read_run_output(tmp_path / "run")
    assert run.info["status"] in ("ok", "degraded") and len(run.states) == 121


@pytest.mark.parametrize("fault, kwargs, reason", [
    (faults.imu_gap, {"start_s": 2.0, "length_s": 2.0}, "imu gap"),
    (faults.imu_ends_early, {"before_end_s": 1.0}, "imu gap"),
    (faults.imu_at_rate, {"rate_hz": 20.0}, None),
])  # fmt: skip
@pytest.mark.parametrize("preset", ["ekf", "msckf", "fls"])
def test_long_gaps_and_low_rates_complete(base, tmp_path, preset, fault, kwargs, reason):
    stream = _faulted(base, tmp_path, fault, **kwargs)
    result = run_stream(stream, tmp_path / "run", preset, progress=False)
    assert result.failure == "", result.failure
    run = read_run_output(tmp_path / "run")
    assert np.all(np.isfinite(run.covariance.covariance))
    reasons = {s["reason"] for s in run.info["health"]["stretches"]}
    if reason is not None:
        assert run.info["status"] == "degraded" and reason in reasons, run.info["health"]


def test_gap_covariance_grows_with_its_length():
    """One held sample over a gap of T seconds: the preintegrated covariance is positive definite and its
    rotation block grows like sigma_g^2 T (white noise integrated over the gap)."""
    from slamlens.estimators.runner import EUROC_IMU_DENSITIES

    g, a = EUROC_IMU_DENSITIES[0], EUROC_IMU_DENSITIES[1]
    traces = []
    for gap in (0.05, 0.5, 2.0):
        pim = models.ImuPreintegration(models.ImuNoise(g, a, 1e-5, 1e-4), np.zeros(3), np.zeros(3))
        engine_like_interval(pim, gap)
        cov = np.asarray(pim.covariance)
        assert np.all(np.linalg.eigvalsh(cov) > 0), gap
        traces.append(np.trace(cov[:3, :3]))
        assert np.trace(cov[:3, :3]) == pytest.approx(3 * g * g * gap, rel=1e-4)
    assert traces[0] < traces[1] < traces[2]


def engine_like_interval(pim, gap):
    """The engine's integration of an interval whose only sample is the one before it (bound for tests)."""
    from slamlens import _core

    _core.estimators.integrate_interval(pim, np.array([0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 9.81]), np.zeros((0, 7)),
                                        0.0, gap)  # fmt: skip


def test_real_euroc_imu_with_a_2s_gap(v101_head, data_dir, tmp_path):
    """The real V1_01 IMU with 2 s of samples removed, replayed along the real ground truth: no preset fails."""
    from slamlens.sim.euroc_replay import ReplayConfig, simulate_euroc_replay

    imu_file = v101_head / "mav0" / "imu0" / "data.csv"
    lines = imu_file.read_text().splitlines(keepends=True)
    rows = [line for line in lines if not line.startswith("#")]
    t0 = int(rows[0].split(",", 1)[0])
    gap = (t0 + int(6e9), t0 + int(8e9))
    kept = [lines[0]] + [r for r in rows if not gap[0] <= int(r.split(",", 1)[0]) < gap[1]]
    (tmp_path / "imu.csv").write_text("".join(kept))
    stream = tmp_path / "stream"
    config = ReplayConfig(imu="real", start=0.0, duration=10.0, target_per_frame=40)
    simulate_euroc_replay(stream, data_dir / "euroc" / "groundtruth" / "V1_01_easy.txt", seed=0, config=config,
                          imu_file=tmp_path / "imu.csv", progress=False)  # fmt: skip
    for preset in ("ekf", "msckf", "swf"):
        result = run_stream(stream, tmp_path / preset, preset, progress=False)
        assert "positive definite" not in result.failure, (preset, result.failure)
        run = read_run_output(tmp_path / preset)
        assert run.info["status"] != "ok", (preset, run.info)  # the gap is named, or the run failed on it
