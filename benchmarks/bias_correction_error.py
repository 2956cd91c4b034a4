"""How far a bias estimate may move before an IMU interval should be re-preintegrated.

The IMU residual applies a moved bias b = b_bar + db to the preintegrated deltas to first order (Forster eq. 44).
This prints, for one interval of 200 Hz samples (rate ~1.1 rad/s, specific force ~g, EuRoC's ADIS16448 noise
densities), the error of that correction against an exact re-preintegration at b, in units of the deltas' own
standard deviations (rotation, velocity, position), for a grid of |db_g| and |db_a| and two frame intervals.
The engine's thresholds (presets.py reintegrate_gyro, reintegrate_accel) are chosen from this table.

Run: .venv/bin/python benchmarks/bias_correction_error.py
"""

import numpy as np

from slamlens.lie import so3_log
from slamlens.models import preintegrate

EUROC_DENSITIES = (1.6968e-04, 2.0e-3, 1.9393e-05, 3.0e-3)  # imu0/sensor.yaml
SAMPLE_DT = 0.005


def main():
    rng = np.random.default_rng(0)
    print(f"{'interval s':>10}{'|db_g|':>8}{'|db_a|':>8}{'rot/sigma':>11}{'vel/sigma':>11}{'pos/sigma':>11}")
    for interval in (0.05, 0.1):
        n = int(round(interval / SAMPLE_DT))
        gyro = np.tile([0.6, -0.8, 0.5], (n, 1)) + rng.normal(0, 0.05, (n, 3))
        accel = np.tile([0.5, 0.3, 9.81], (n, 1)) + rng.normal(0, 0.5, (n, 3))
        zero = np.zeros(3)
        pim = preintegrate(SAMPLE_DT, gyro, accel, zero, zero, *EUROC_DENSITIES)
        sigma = np.sqrt(np.diag(pim.covariance))
        for dbg in (0.01, 0.02, 0.05, 0.1, 0.2):
            for dba in (0.0, 0.1, 0.5):
                bg = dbg * rng.normal(size=3)
                ba = dba * rng.normal(size=3)
                bg, ba = dbg * bg / np.linalg.norm(bg), (dba * ba / np.linalg.norm(ba) if dba else ba)
                exact = preintegrate(SAMPLE_DT, gyro, accel, bg, ba, *EUROC_DENSITIES)
                e_rot = np.linalg.norm(so3_log(pim.corrected_delta_R(bg).T @ exact.delta_R)) / sigma[0]
                e_vel = np.linalg.norm(pim.corrected_delta_v(bg, ba) - exact.delta_v) / sigma[3]
                e_pos = np.linalg.norm(pim.corrected_delta_p(bg, ba) - exact.delta_p) / sigma[6]
                print(f"{interval:>10.2f}{dbg:>8.2f}{dba:>8.1f}{e_rot:>11.1e}{e_vel:>11.1e}{e_pos:>11.1e}")


if __name__ == "__main__":
    main()
