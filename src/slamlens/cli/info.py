"""``slamlens info PATH [--json]``: what a stream directory or EuRoC folder holds."""

import json
from pathlib import Path


def register(subparsers):
    p = subparsers.add_parser("info", help="summarize a measurement stream directory or a EuRoC ASL folder")
    p.add_argument("path", help="stream directory (with stream.yaml) or EuRoC sequence / mav0 folder")
    p.add_argument("--groundtruth", help="EuRoC only: ground-truth TUM file or ASL states CSV")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def summarize(path, groundtruth=None):
    from slamlens.datasets.euroc import is_euroc_folder
    from slamlens.datasets.summary import summarize_euroc, summarize_stream
    from slamlens.io.errors import InputFileError

    path = Path(path)
    if (path / "stream.yaml").is_file():
        return summarize_stream(path)
    if is_euroc_folder(path):
        return summarize_euroc(path, groundtruth)
    raise InputFileError(path, "neither a slamlens stream (stream.yaml) nor a EuRoC folder (mav0/cam0, imu0)")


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
    summary = summarize(args.path, args.groundtruth)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print("\n".join(_lines(summary)))
    return 0
