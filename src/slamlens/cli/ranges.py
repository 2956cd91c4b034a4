"""Range-checked numbers for command-line options: argparse reports a value outside its range at parse time,
with the option's name and the valid range (``argument --duration: -5 is not in (0, 86400] s``)."""

import argparse
import math


def number_in(low=None, high=None, low_open=False, high_open=False, kind=float, unit=""):
    """An argparse ``type``: ``kind`` (float or int) in the interval from ``low`` to ``high`` (None: unbounded;
    ``*_open``: the bound itself excluded); non-finite floats are refused."""
    left = "(" if low_open or low is None else "["
    right = ")" if high_open or high is None else "]"
    span = f"{left}{'-inf' if low is None else low}, {'inf' if high is None else high}{right}"
    suffix = f" {unit}" if unit else ""

    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {'an integer' if kind is int else 'a number'}")
        inside = math.isfinite(value)
        if inside and low is not None:
            inside = value > low if low_open else value >= low
        if inside and high is not None:
            inside = value < high if high_open else value <= high
        if not inside:
            raise argparse.ArgumentTypeError(f"{text} is not in {span}{suffix}")
        return value

    parse.__name__ = kind.__name__  # argparse names the type in its messages
    return parse


MAX_DURATION_S = 86400.0  # a simulated day; the simulators hold the IMU series in memory
DURATION = number_in(0.0, MAX_DURATION_S, low_open=True, unit="s")
PROBABILITY = number_in(0.0, 1.0)
SEED = number_in(0, 2**63 - 1, kind=int)
