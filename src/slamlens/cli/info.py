"""``slamlens info PATH [--json]``: what a stream directory, an ASL folder or a ROS bag holds."""

import json
from pathlib import Path

from slamlens.cli.input_options import add_input_arguments, sequence_input


def register(subparsers):
    p = subparsers.add_parser("info", help="summarize a measurement stream, an ASL folder or a ROS bag")
    p.add_argument("path", help="stream directory (with stream.yaml), ASL sequence / mav0 folder, or ROS bag")
    add_input_arguments(p)
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def summarize(path, groundtruth=None, source=None):
    """``source``: the SequenceInput of a bag (its calibration and topics)."""
    from slamlens.datasets.euroc import is_euroc_folder
    from slamlens.datasets.summary import summarize_bag, summarize_euroc, summarize_stream
    from slamlens.io.errors import InputFileError
    from slamlens.io.rosbag import is_rosbag

    path = Path(path)
    if (path / "stream.yaml").is_file():
        return summarize_stream(path)
    if is_euroc_folder(path):
        return summarize_euroc(path, groundtruth)
    if is_rosbag(path):
        return summarize_bag(source)
    raise InputFileError(path, "neither a slamlens stream (stream.yaml), an ASL folder (mav0/cam0, imu0) nor a ROS "
                               "bag (FILE.bag, or a folder with metadata.yaml)")  # fmt: skip


def _lines(value, indent=0):
    pad = "  " * indent
    if isinstance(value, dict):
        for key, item in value.items():
            if isinstance(item, (dict, list)) and item and not all(isinstance(x, (int, float)) for x in item):
                yield f"{pad}{key}:"
                yield from _lines(item, indent + 1)
            else:
                yield f"{pad}{key}: {item}"
    elif isinstance(value, list):
        for item in value:
            if isinstance(item, dict):
                yield f"{pad}-"
                yield from _lines(item, indent + 1)
            else:
                yield f"{pad}- {item}"


def run(args):
    summary = summarize(args.path, args.groundtruth, sequence_input(args, args.path))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print("\n".join(_lines(summary)))
    return 0
