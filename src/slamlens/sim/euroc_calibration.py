"""EuRoC's real calibration (the VI-Sensor of every EuRoC sequence), as in its ``cam0``, ``cam1`` and ``imu0``
``sensor.yaml`` files, so that simulations need no data files. A test checks these numbers against the yaml files
of the shared V1_01_easy_head folder.
"""

import numpy as np

from slamlens.io.calibration import CameraCalibration
from slamlens.models import ImuNoise

_T_B_CAM0 = [[0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975],
             [0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768],
             [-0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949],
             [0.0, 0.0, 0.0, 1.0]]  # fmt: skip
_T_B_CAM1 = [[0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556],
             [0.999598781151, 0.0130119051815, 0.0251588363115, 0.0453689425024],
             [-0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038],
             [0.0, 0.0, 0.0, 1.0]]  # fmt: skip


def euroc_cameras():
    """cam0 and cam1: 752x480 pinhole, radial-tangential distortion, 20 Hz."""
    cam0 = CameraCalibration(np.array([458.654, 457.296, 367.215, 248.375]), "radial-tangential",
                             np.array([-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]), 752, 480,
                             np.array(_T_B_CAM0), 20.0)  # fmt: skip
    cam1 = CameraCalibration(np.array([457.587, 456.134, 379.999, 255.238]), "radial-tangential",
                             np.array([-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05]), 752, 480,
                             np.array(_T_B_CAM1), 20.0)  # fmt: skip
    return [cam0, cam1]


def euroc_imu_noise():
    """ADIS16448 noise densities and bias random walks of EuRoC's ``imu0/sensor.yaml``, 200 Hz."""
    return ImuNoise(gyroscope_noise_density=1.6968e-04, gyroscope_random_walk=1.9393e-05,
                    accelerometer_noise_density=2.0e-3, accelerometer_random_walk=3.0e-3, rate_hz=200.0)  # fmt: skip
