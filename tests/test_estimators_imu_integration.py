"""The engine's IMU step (setting imu_integration, models/imu_preintegration.hpp) on P2's torus: the readings of
an IMU are instants, and each step integrates the mean of its two ends, the force at mid-step. Applied at the
step's start attitude (Forster's and GTSAM's step, "euler") that is a velocity error of dt^2/2 |w x a| per
step, which the estimator cannot tell from motion; at the mid-step attitude ("midpoint", the default) the error
is O(dt^3). On a noise-free replay the difference is the whole error budget."""

import pytest

from estimator_streams import run_ate
from peer_streams import torus
from slamlens.estimators.runner import run_stream


@pytest.fixture(scope="module")
def clean_torus(tmp_path_factory):
    return torus(tmp_path_factory.mktemp("imu_step") / "stream", seed=2, duration=20.0, noise=False, exact_prior=True)


# Measured (fls; ri-fls alike): translation RMSE 0.51 mm (midpoint) vs 44.6 mm (euler) over 20 s.
def test_mid_step_attitude_removes_most_of_the_noise_free_error(clean_torus, tmp_path):
    errors = {}
    for scheme in ("midpoint", "euler"):
        result = run_stream(clean_torus, tmp_path / scheme, "fls", [f"imu_integration={scheme}"], progress=False)
        assert result.failure == ""
        errors[scheme] = run_ate(tmp_path / scheme)[0].translation_rmse_m
    assert errors["euler"] > 0.01, errors
    assert errors["midpoint"] < min(0.05 * errors["euler"], 0.005), errors


# Forster's body-frame IMU error (imu_error=body, models/imu_residual.hpp) is the same model in other coordinates:
# on the noise-free replay it must reach the world-frame error's accuracy, with FEJ too (measured 0.51 mm).
def test_body_frame_imu_error_in_the_engine(clean_torus, tmp_path):
    result = run_stream(clean_torus, tmp_path / "body", "fls", ["imu_error=body", "fej=true"], progress=False)
    assert result.failure == ""
    assert run_ate(tmp_path / "body")[0].translation_rmse_m < 0.005
