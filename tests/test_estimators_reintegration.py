"""IMU intervals are re-preintegrated when a bias estimate moves far from their linearization point
(settings reintegrate_gyro / reintegrate_accel; running_cost_imu.cpp), and only then."""

import numpy as np
import pytest

from estimator_streams import decimated, replace_prior, replay_stream, run_ate
from slamlens.estimators.runner import run_stream
from slamlens.io.initial_state import read_initial_state
from slamlens.io.stream import Stream

OFF = ["reintegrate_gyro=0", "reintegrate_accel=0"]


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    return replay_stream(tmp_path_factory.mktemp("reint") / "clean", noise=False, exact_prior=True)


def _ate(run_dir):
    return run_ate(run_dir)[0].translation_rmse_m


@pytest.mark.parametrize("preset", ["swf", "fls", "batch"])
def test_no_reintegration_when_the_biases_stay_put(preset, clean, tmp_path):
    # Noise-free, exact prior: the bias estimates move by ~1e-4 rad/s at most, far below the thresholds.
    result = run_stream(clean, tmp_path / preset, preset, progress=False)
    assert result.failure == ""
    assert result.reintegrations == 0


# Noise-free replay at 5 Hz (0.2 s intervals) with initial biases off by (0.32, 0.24, 0.2) rad/s and (1.2, 0.8,
# 1.0) m/s^2 (prior sigmas 0.4 rad/s, 2 m/s^2): the first intervals are preintegrated at the wrong biases and the
# estimates then move onto the truth. Measured translation RMSE (batch): 0.651 mm with the first-order correction
# only, 0.529 mm with 3 reintegrations; swf 0.737 -> 0.682 mm. At 20 Hz the same start changes the error by 1e-6 m
# only -- the first-order correction is then ample (benchmarks/bias_correction_error.py).
def test_reintegration_after_a_wrong_initial_bias_lowers_the_error(clean, tmp_path):
    stream = decimated(clean, tmp_path / "every4", 4)
    truth = Stream.open(stream).groundtruth_states
    prior = read_initial_state(stream / "initial_state.yaml")
    sigma = np.concatenate([prior.sigma[:9], [0.4] * 3, [2.0] * 3])
    replace_prior(stream, b_g=truth.b_g[0] + [0.32, -0.24, 0.2], b_a=truth.b_a[0] + [1.2, -0.8, 1.0], sigma=sigma)
    with_reintegration = run_stream(stream, tmp_path / "on", "batch", progress=False)
    first_order_only = run_stream(stream, tmp_path / "off", "batch", OFF, progress=False)
    assert with_reintegration.reintegrations > 0 and first_order_only.reintegrations == 0
    assert _ate(tmp_path / "on") < 0.9 * _ate(tmp_path / "off")
