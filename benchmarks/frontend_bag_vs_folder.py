"""The front end on the 95 shared V1_01 frames read from the ASL folder, a ROS 1 bag and a ROS 2 bag written from
it (tests/bag_writer.py, rosbags' writer): CPU seconds of each, the bag/folder ratio, and whether the streams are
byte-identical. ``python benchmarks/frontend_bag_vs_folder.py`` (results/README.md, "ROS bags")."""

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from bag_writer import write_bag  # noqa: E402

from slamlens.datasets.inputs import SequenceInput  # noqa: E402
from slamlens.datasets.paths import shared_data_dir  # noqa: E402
from slamlens.frontend.run import run_frontend  # noqa: E402

FILES = ("frames.csv", "observations.csv", "imu.csv", "calibration.yaml")


def main():
    mav0 = shared_data_dir() / "euroc" / "V1_01_easy_head" / "mav0"
    last = int((mav0 / "cam0" / "data.csv").read_text().splitlines()[-1].split(",")[0])
    out = Path(tempfile.mkdtemp(prefix="bag_vs_folder_"))
    for name, ros2 in (("ros1.bag", False), ("ros2", True)):
        write_bag(out / name, mav0, ros2=ros2, imu_until_ns=last + 10**9)
    t = time.process_time()
    run_frontend(mav0.parent, out / "folder")
    folder = time.process_time() - t
    print(f"ASL folder: {folder:.2f} s CPU (95 frames)")
    for name in ("ros1.bag", "ros2"):
        t = time.process_time()
        run_frontend(SequenceInput.of(out / name, calibration=mav0.parent), out / f"stream_{name}")
        seconds = time.process_time() - t
        same = all((out / f"stream_{name}" / f).read_bytes() == (out / "folder" / f).read_bytes() for f in FILES)
        print(f"{name}: {seconds:.2f} s CPU, {seconds / folder:.3f} x the folder's; stream identical: {same}")


if __name__ == "__main__":
    main()
