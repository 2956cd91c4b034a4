"""What ``slamlens evaluate`` accepts as a trajectory: a TUM file, a states CSV, or a run folder."""

from pathlib import Path

from slamlens.io.run_output import INFO_FILE, TRAJECTORY_FILE, read_run_output
from slamlens.io.errors import InputFileError
from slamlens.io.states import read_asl_csv
from slamlens.io.tum import Trajectory, read_tum


def load_trajectory(path):
    """Poses from ``path``: a run folder (its trajectory.txt), ``*.csv`` (a states CSV, slamlens' or EuRoC's
    ASL ground truth: header checked by count; or an ASL pose CSV, as TUM-VI's mocap0) or a TUM file."""
    path = Path(path)
    if path.is_dir():
        if not (path / INFO_FILE).is_file():
            raise InputFileError(path, f"a folder must be a run folder holding '{INFO_FILE}'")
        return read_tum(path / TRAJECTORY_FILE)
    if path.suffix.lower() == ".csv":
        return read_asl_csv(path).trajectory()
    return read_tum(path)


def load_reference(ref, est):
    """The reference trajectory: ``ref`` if given, else the ground truth stored in run folder ``est``."""
    if ref is not None:
        return load_trajectory(ref)
    est = Path(est)
    if est.is_dir():
        groundtruth = read_run_output(est).groundtruth
        if groundtruth is not None:
            return groundtruth if isinstance(groundtruth, Trajectory) else groundtruth.trajectory()
    raise InputFileError(est, "no reference given (--ref) and the estimate is not a run folder with ground truth")
