"""The inputs the front end reads: an ASL folder (EuRoC, TUM-VI) or a ROS bag, with the options a bag needs.

:class:`SequenceInput` is what ``slamlens run``, ``frontend`` and ``info`` build from their command line; it reads
the sequence (:meth:`read`) and fingerprints its files for the front-end cache (:meth:`fingerprint`).
"""

from dataclasses import dataclass, replace
from pathlib import Path

from slamlens.io.errors import InputFileError

# Files of an ASL folder whose change means the input changed (the PNGs are listed in the data.csv files).
FOLDER_FILES = ("cam0/data.csv", "cam1/data.csv", "imu0/data.csv", "cam0/sensor.yaml", "cam1/sensor.yaml",
                "imu0/sensor.yaml", "../dso/camchain.yaml", "../dso/imu_config.yaml")  # fmt: skip


@dataclass(frozen=True)
class SequenceInput:
    """``path``: an ASL folder (sequence or ``mav0``) or a bag; ``groundtruth``: a TUM / ASL file overriding the
    input's own; for bags: ``calibration`` (ASL folder or Kalibr camchain), ``imu_calibration`` (Kalibr IMU yaml),
    ``topics`` ({role: topic}, see :func:`slamlens.io.rosbag.parse_topics`)."""

    path: Path
    groundtruth: Path = None
    calibration: Path = None
    imu_calibration: Path = None
    topics: tuple = ()  # (role, topic) pairs, hashable

    @classmethod
    def of(cls, path, groundtruth=None, calibration=None, imu_calibration=None, topics=None):
        """A SequenceInput from command-line values (paths as given, topics as a dict); ``path`` may be one."""
        if isinstance(path, cls):
            return path if groundtruth is None else replace(path, groundtruth=Path(groundtruth))
        as_path = lambda p: None if p is None else Path(p)  # noqa: E731
        return cls(Path(path), as_path(groundtruth), as_path(calibration), as_path(imu_calibration),
                   tuple(sorted((topics or {}).items())))  # fmt: skip

    @property
    def is_bag(self):
        from slamlens.io.rosbag import is_rosbag

        return is_rosbag(self.path)

    def check(self):
        """Raise a clear error unless the path is an ASL folder or a bag (and bag-only options go with a bag)."""
        from slamlens.datasets.euroc import mav0_folder

        if self.is_bag:
            return self
        try:
            mav0_folder(self.path)
        except InputFileError as exc:
            raise InputFileError(self.path, f"{exc.problem}, nor a ROS bag (FILE.bag, or a ROS 2 bag folder with "
                                            "metadata.yaml)") from None  # fmt: skip
        if self.topics or self.imu_calibration:
            raise ValueError(f"{self.path}: --topics and --imu-calibration apply to ROS bags only")
        return self

    def read(self):
        """The sequence (:class:`slamlens.datasets.euroc.EurocSequence`)."""
        self.check()
        if self.is_bag:
            from slamlens.datasets.rosbag_sequence import read_rosbag

            return read_rosbag(self.path, self.calibration, self.imu_calibration, dict(self.topics), self.groundtruth)
        from slamlens.datasets.euroc import read_euroc

        if self.calibration is not None:
            raise ValueError(f"{self.path}: --calibration applies to ROS bags (an ASL folder carries its own)")
        return read_euroc(self.path, groundtruth=self.groundtruth)

    @property
    def name(self):
        from slamlens.datasets.euroc import mav0_folder

        if self.is_bag:
            return self.path.resolve().stem if self.path.is_file() else self.path.resolve().name
        return mav0_folder(self.path).resolve().parent.name

    def fingerprint(self):
        """What identifies this input for the cache: resolved paths, and size + mtime of the files read."""
        from slamlens.datasets.euroc import mav0_folder

        if self.is_bag:
            root = self.path.resolve()
            files = sorted(root.iterdir()) if root.is_dir() else [root]
            files += [p.resolve() for p in (self.calibration, self.imu_calibration) if p is not None and p.is_file()]
            if self.calibration is not None and self.calibration.is_dir():
                root_cal = mav0_folder(self.calibration).resolve()
                files += [root_cal / name for name in FOLDER_FILES]
            stamp = {str(f): _stat(f) for f in files}
        else:
            root = mav0_folder(self.path).resolve()
            stamp = {name: _stat(root / name) for name in FOLDER_FILES}
        return {"root": str(root), "files": stamp, "topics": [list(t) for t in self.topics],
                "groundtruth": str(self.groundtruth.resolve()) if self.groundtruth else None}  # fmt: skip


def _stat(path):
    path = Path(path)
    return [path.stat().st_size, path.stat().st_mtime_ns] if path.is_file() else None
