"""Presets are configurations of one engine: listed, overridable, and bad overrides are clear errors."""

import json

import pytest

from slamlens.cli.main import main
from slamlens.estimators.presets import PRESETS, caveats, resolve

P1_P2_ESTIMATORS = {"ekf", "iekf", "msckf", "imsckf", "swf", "okvis", "fls", "ri-fls", "batch"}
OURS = {"fej-fls", "fej-msckf"}  # compared beside the papers' estimators


def test_every_named_estimator_is_a_preset():
    assert set(PRESETS) == P1_P2_ESTIMATORS | OURS


def test_ekf_is_a_window_of_one_and_iekf_differs_only_in_iterations():
    ekf, iekf = resolve("ekf"), resolve("iekf")
    assert ekf.window == 1
    differing = {k for k in ekf.__dataclass_fields__ if getattr(ekf, k) != getattr(iekf, k)}
    assert differing == {"gauss_newton"}


def test_ri_fls_differs_from_fls_only_in_chart_and_imu_jacobians():
    fls, ri = resolve("fls"), resolve("ri-fls")
    differing = {k for k in fls.__dataclass_fields__ if getattr(fls, k) != getattr(ri, k)}
    assert differing == {"chart", "imu_jacobians"}


def test_fej_fls_differs_from_fls_only_in_fej_and_the_imu_error():
    fls, fej = resolve("fls"), resolve("fej-fls")
    differing = {k for k in fls.__dataclass_fields__ if getattr(fls, k) != getattr(fej, k)}
    assert differing == {"fej", "imu_error"}
    assert (fej.fej, fej.imu_error) == (True, "body")


def test_fej_msckf_is_the_msckf_with_sliding_clones_and_first_estimates():
    msckf, fej = resolve("msckf"), resolve("fej-msckf")
    differing = {k for k in msckf.__dataclass_fields__ if getattr(msckf, k) != getattr(fej, k)}
    assert differing == {"window", "max_window", "marginalize", "fej", "imu_error", "max_triangulation_px"}
    assert (fej.max_window, fej.marginalize, fej.fej) == (11, "msckf_sliding", True)
    assert not caveats(fej)


def test_fej_with_a_non_invariant_imu_error_is_flagged():
    assert caveats(resolve("fls", ["fej=true"])) and caveats(resolve("ri-fls", ["fej=true", "imu_jacobians=exact"]))
    assert not caveats(resolve("fej-fls")) and not caveats(resolve("ri-fls", ["fej=true"]))
    assert not caveats(resolve("fls")) and not caveats(resolve("fls", ["fej=true", "imu_error=body"]))


def test_overrides_are_typed_and_validated():
    s = resolve("swf", ["window=20", "fej=true", "robust_loss=huber"])
    assert (s.window, s.fej, s.robust_loss) == (20, True, "huber")
    with pytest.raises(ValueError, match="unknown setting 'windw'"):
        resolve("swf", ["windw=3"])
    with pytest.raises(ValueError, match="expected an integer"):
        resolve("swf", ["window=three"])
    with pytest.raises(ValueError, match="expected one of"):
        resolve("swf", ["chart=left_invariant"])
    with pytest.raises(ValueError, match="unknown estimator preset 'kf'"):
        resolve("kf")


def test_presets_command_prints_json(capsys):
    assert main(["presets", "--json"]) == 0
    table = json.loads(capsys.readouterr().out)
    assert table["msckf"]["landmarks"] == "msckf"
