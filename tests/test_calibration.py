"""EuRoC sensor.yaml readers on the shared data, and their errors on malformed files."""

import numpy as np
import pytest

from slamlens.datasets.paths import shared_data_dir
from slamlens.io.calibration import read_euroc_camera_yaml, read_euroc_imu_yaml
from slamlens.io.errors import InputFileError


@pytest.fixture
def mav0():
    root = shared_data_dir(required=False)
    if root is None:
        pytest.skip("shared data not available")
    return root / "euroc/V1_01_easy_head/mav0"


def test_reads_real_euroc_calibration(mav0):
    cam0 = read_euroc_camera_yaml(mav0 / "cam0/sensor.yaml")
    np.testing.assert_allclose(cam0.intrinsics, [458.654, 457.296, 367.215, 248.375])
    assert cam0.distortion_model == "radial-tangential" and (cam0.width, cam0.height) == (752, 480)
    assert cam0.T_BC[0, 3] == pytest.approx(-0.0216401454975)
    imu = read_euroc_imu_yaml(mav0 / "imu0/sensor.yaml")
    assert imu.gyroscope_noise_density == pytest.approx(1.6968e-04)
    assert imu.accelerometer_random_walk == pytest.approx(3.0e-3)
    assert imu.rate_hz == 200


def test_missing_field_names_file_and_field(mav0, tmp_path):
    text = (mav0 / "cam0/sensor.yaml").read_text().replace("intrinsics:", "intrinsix:")
    bad = tmp_path / "sensor.yaml"
    bad.write_text(text)
    with pytest.raises(InputFileError, match=r"sensor.yaml: missing field 'intrinsics'"):
        read_euroc_camera_yaml(bad)


def test_wrong_length_and_non_rigid_transform(mav0, tmp_path):
    bad = tmp_path / "sensor.yaml"
    bad.write_text((mav0 / "cam0/sensor.yaml").read_text().replace("[752, 480]", "[752]"))
    with pytest.raises(InputFileError, match="'resolution' must hold 2"):
        read_euroc_camera_yaml(bad)
    bad.write_text((mav0 / "cam0/sensor.yaml").read_text().replace("0.0148655429818", "2.0"))
    with pytest.raises(InputFileError, match="not a rigid transform"):
        read_euroc_camera_yaml(bad)


def test_invalid_yaml_reports_line(tmp_path):
    bad = tmp_path / "sensor.yaml"
    bad.write_text("%YAML:1.0\nsensor_type: imu\nrate_hz: [200\n")
    with pytest.raises(InputFileError, match=r"sensor.yaml:\d+: invalid YAML"):
        read_euroc_imu_yaml(bad)
