"""The shared V1_01_easy head folder (real EuRoC calibration and IMU stream); tests skip when it is absent."""

import pytest

from slamlens.datasets.paths import shared_data_dir


def mav0():
    root = shared_data_dir(required=False)
    if root is None:
        pytest.skip("shared data not available (set SLAMLENS_DATA)")
    return root / "euroc" / "V1_01_easy_head" / "mav0"


def stereo_rig():
    from slamlens.io.calibration import read_euroc_stereo_rig

    folder = mav0()
    return read_euroc_stereo_rig(folder / "cam0" / "sensor.yaml", folder / "cam1" / "sensor.yaml")
