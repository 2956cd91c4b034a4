"""The whole pipeline on real images: front end + msckf on the shared V1_01_easy head (95 stereo frames, 4.7 s),
with static initialization from the real IMU. The vehicle stands on the floor with its rotors running for all
95 frames, so the estimate must stay where it started.

Measured (brisk / klt): largest distance from the start 7.6 mm / 9.3 mm. The bound, 3 cm, is "a few
centimetres" of the issue; a wrong extrinsic, time offset or gravity alignment drifts by decimetres within the
4.7 s (IMU-only integration with a 0.1 deg tilt error alone drifts ~2 cm by then, growing quadratically).
"""

import numpy as np
import pytest

from slamlens.cli.main import main
from slamlens.io.run_output import read_run_output


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("frontend-cache")


@pytest.mark.parametrize("tracker", ["brisk", "klt"])
def test_static_vehicle_stays_put_with_frontend_and_msckf(tracker, v101_head, cache, tmp_path):
    out = tmp_path / "run"
    code = main(["run", str(v101_head), "--estimator", "msckf", "--tracker", tracker, "--cache", str(cache),
                 "--out", str(out), "--no-progress"])  # fmt: skip
    assert code == 0
    run = read_run_output(out)
    assert run.info["status"] == "ok"
    assert len(run.trajectory) == 95
    assert "static initialization" in run.timing["start"]
    p = run.trajectory.p
    assert np.linalg.norm(p - p[0], axis=1).max() < 0.03
    assert np.all(np.isfinite(run.covariance.covariance))
