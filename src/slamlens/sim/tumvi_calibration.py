"""TUM-VI's calibration (Schubert et al., IROS 2018; the 512 x 512 ``dso/camchain.yaml`` and ``imu_config.yaml``
of its sequences): two equidistant (Kannala-Brandt) fisheye cameras at 20 Hz and a BMI160 IMU at 200 Hz, so that
simulations replay trajectories through a fisheye rig without data files."""

import numpy as np

from slamlens.io.calibration import CameraCalibration
from slamlens.models import ImuNoise

# Kalibr's T_cam_imu (IMU points into the camera) of cam0 and cam1.
_T_CAM0_IMU = [[-0.9995250378696743, 0.029615343885863205, -0.008522328211654736, 0.04727988224914392],
               [0.0075019185074052044, -0.03439736061393144, -0.9993800792498829, -0.047443232143367084],
               [-0.02989013031643309, -0.998969345370175, 0.03415885127385616, -0.0681999605066297],
               [0.0, 0.0, 0.0, 1.0]]  # fmt: skip
_T_CAM1_IMU = [[-0.9995110484978581, 0.030299116376600627, -0.0077218830287333565, -0.053697434688869734],
               [0.008104079263822521, 0.012511643720192351, -0.9998888851620987, -0.046131737923635924],
               [-0.030199136245891378, -0.9994625667418545, -0.012751072573940885, -0.07149261284195751],
               [0.0, 0.0, 0.0, 1.0]]  # fmt: skip


def tumvi_cameras():
    """cam0 and cam1: 512x512, equidistant distortion k1..k4, 20 Hz."""
    cam0 = CameraCalibration(np.array([190.97847715128717, 190.9733070521226, 254.93170605935475, 256.8974428996504]),
                             "equidistant", np.array([0.0034823894022493434, 0.0007150348452162257,
                                                      -0.0020532361418706202, 0.00020293673591811182]),
                             512, 512, np.linalg.inv(np.array(_T_CAM0_IMU)), 20.0)  # fmt: skip
    cam1 = CameraCalibration(np.array([190.44236969414825, 190.4344384721956, 252.59949716835982, 254.91723064636983]),
                             "equidistant", np.array([0.0034003170790442797, 0.001766278153469831,
                                                      -0.00266312569781606, 0.0003299517423931039]),
                             512, 512, np.linalg.inv(np.array(_T_CAM1_IMU)), 20.0)  # fmt: skip
    return [cam0, cam1]


def tumvi_imu_noise():
    """BMI160 noise densities and bias random walks of TUM-VI's ``imu_config.yaml``, 200 Hz."""
    return ImuNoise(gyroscope_noise_density=0.00016, gyroscope_random_walk=2.2e-05,
                    accelerometer_noise_density=0.0028, accelerometer_random_walk=0.00086, rate_hz=200.0)  # fmt: skip
