"""IMU sample tables: ``t_ns, wx, wy, wz, ax, ay, az`` (EuRoC ``imu0/data.csv`` layout; the stream's imu.csv)."""

from dataclasses import dataclass

import numpy as np

from slamlens.io.csv_table import append_rows, columns, read_table, time_table_spec, write_table

IMU_COLUMNS = tuple(columns("t_ns:int,wx,wy,wz,ax,ay,az"))
IMU_FORMATS = ["%d"] + ["%.10g"] * 6


@dataclass
class ImuSamples:
    """Gyroscope ``omega`` (N, 3) rad/s and accelerometer ``accel`` (N, 3) m/s^2 at ``t_ns`` (N,) int64 ns."""

    t_ns: np.ndarray
    omega: np.ndarray
    accel: np.ndarray

    def __len__(self):
        return self.t_ns.size

    def slice(self, start, stop):
        """Samples ``start:stop`` (indices) as a new ImuSamples sharing memory."""
        return ImuSamples(self.t_ns[start:stop], self.omega[start:stop], self.accel[start:stop])

    def between(self, t0_ns, t1_ns):
        """Samples with ``t0_ns < t <= t1_ns``."""
        lo, hi = np.searchsorted(self.t_ns, [t0_ns, t1_ns], side="right")
        return self.slice(lo, hi)

    def rate_hz(self):
        """Median sampling rate, 0 with fewer than two samples."""
        return 1e9 / float(np.median(np.diff(self.t_ns))) if len(self) > 1 else 0.0


def interval_readings(t_ns, readings, t_start_ns, t_end_ns):
    """The readings over ``[t_start_ns, t_end_ns]`` as pieces cut at every sample time: ``(dt (M,), values (M, K))``,
    each piece's value the readings (``(N, K)`` at ``t_ns``) linearly interpolated at its midpoint -- second-order
    accurate, exact for readings that vary linearly in time; beyond the first or last sample the reading is held.
    """
    times = (np.asarray(t_ns, dtype=np.int64) - int(t_start_ns)) * 1e-9
    readings = np.asarray(readings, dtype=float)
    duration = (int(t_end_ns) - int(t_start_ns)) * 1e-9
    cuts = np.concatenate(([0.0], times[(times > 0) & (times < duration)], [duration]))
    mid = 0.5 * (cuts[:-1] + cuts[1:])
    values = np.column_stack([np.interp(mid, times, readings[:, j]) for j in range(readings.shape[1])])
    return np.diff(cuts), values


def read_imu_csv(path, euroc=False):
    """Read an IMU table; ``euroc=True`` accepts EuRoC's header names (checked by count) and any final newline."""
    table = read_table(path, time_table_spec(IMU_COLUMNS, external=euroc))
    return ImuSamples(
        t_ns=table["t_ns"],
        omega=np.column_stack([table["wx"], table["wy"], table["wz"]]),
        accel=np.column_stack([table["ax"], table["ay"], table["az"]]),
    )


def write_imu_rows(handle, samples, header=True):
    """Write samples (and the header line) to an open text file."""
    arrays = [samples.t_ns, *samples.omega.T, *samples.accel.T]
    if header:
        write_table(handle, [c.name for c in IMU_COLUMNS], arrays, IMU_FORMATS)
    else:
        append_rows(handle, arrays, IMU_FORMATS)
