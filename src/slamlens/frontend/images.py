"""Loading one stereo pair from disk, with the checks that decide whether a frame can be used at all."""

from pathlib import Path

import cv2
import numpy as np


class FrameSkipped(Exception):
    """A frame the front end cannot use; the message says which file and why. The run goes on without it."""


def read_image(source):
    """8-bit grayscale image of a PNG path, or of an image object with ``read_gray()`` (a bag's image)."""
    if hasattr(source, "read_gray"):
        try:
            return source.read_gray()
        except ValueError as exc:
            raise FrameSkipped(str(exc)) from exc
    path = Path(source)
    if not path.is_file():
        raise FrameSkipped(f"{path}: image file missing")
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise FrameSkipped(f"{path}: cannot decode image (truncated, empty or not an image file)")
    return image


def load_gray(path, calibration, min_std):
    """8-bit grayscale image of ``path`` (see :func:`read_image`), checked against the calibration's resolution
    and for texture."""
    image = read_image(path)
    if image.shape != (calibration.height, calibration.width):
        raise FrameSkipped(f"{path}: image is {image.shape[1]}x{image.shape[0]}, calibration says "
                           f"{calibration.width}x{calibration.height}")  # fmt: skip
    std = float(np.std(image))
    if std < min_std:
        raise FrameSkipped(f"{path}: no texture (gray-level std {std:.2f} < {min_std})")
    return image


def load_stereo_pair(left_path, right_path, rig, min_std):
    return load_gray(left_path, rig.left, min_std), load_gray(right_path, rig.right, min_std)
