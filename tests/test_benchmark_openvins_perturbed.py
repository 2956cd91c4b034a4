"""benchmarks/openvins_perturbed.py: its copies of a stream perturb what they say and nothing else, and a bad
copy name is a clear error (the runs themselves need the shared OpenVINS stream)."""

import numpy as np
import pytest

from benchmark_scripts import load_benchmark


@pytest.fixture(scope="module")
def perturbed():
    return load_benchmark("openvins_perturbed")


def frame_pixels(rng, n=40):
    """(n, 2, 2) pixels: every landmark in the left camera, about two thirds in the right one too."""
    uv = rng.uniform(0, 500, (n, 2, 2))
    uv[rng.random(n) < 0.3, 1] = np.nan
    return uv


def test_drop_right_removes_k_right_pixels_and_nothing_else(perturbed):
    rng = np.random.default_rng(0)
    uv = frame_pixels(rng)
    keep, out = perturbed.perturbed_pixels(uv, "drop-right", 5, np.random.default_rng(1))
    assert keep.all()
    assert np.array_equal(out[:, 0], uv[:, 0])
    assert np.isfinite(uv[:, 1, 0]).sum() - np.isfinite(out[:, 1, 0]).sum() == 5
    seen = np.isfinite(out[:, 1, 0])
    assert np.array_equal(out[seen, 1], uv[seen, 1])


def test_jitter_moves_every_pixel_and_keeps_who_sees_what(perturbed):
    uv = frame_pixels(np.random.default_rng(2), n=2000)
    keep, out = perturbed.perturbed_pixels(uv, "jitter", 0.3, np.random.default_rng(3))
    assert keep.all()
    assert np.array_equal(np.isnan(out), np.isnan(uv))
    moved = (out - uv)[np.isfinite(uv)]
    assert moved.std() == pytest.approx(0.3, rel=0.05) and abs(moved.mean()) < 0.02


def test_drop_rows_drops_about_the_fraction_asked(perturbed):
    uv = frame_pixels(np.random.default_rng(4), n=5000)
    keep, out = perturbed.perturbed_pixels(uv, "drop-rows", 0.02, np.random.default_rng(5))
    assert 1.0 - keep.mean() == pytest.approx(0.02, abs=0.006)
    assert np.array_equal(out, uv, equal_nan=True)


@pytest.mark.parametrize("text", ["drop-rows:1.5", "drop-right:-1", "jitter:x", "shuffle:3", "drop-rows"])
def test_a_bad_copy_is_refused_with_what_is_valid(perturbed, text):
    with pytest.raises(ValueError, match="expected 'jitter:S'"):
        perturbed.parse_copy(text)
