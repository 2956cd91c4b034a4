"""Presets are configurations of one engine: listed, overridable, and bad overrides are clear errors."""

import json

import pytest

from slamlens.cli.main import main
from slamlens.estimators.presets import PRESETS, caveats, resolve, schema

P1_P2_ESTIMATORS = {"ekf", "iekf", "msckf", "imsckf", "swf", "okvis", "fls", "ri-fls", "batch"}
OURS = {"fej-fls", "fej-msckf"}  # compared beside the papers' estimators


def differing(a, b):
    """The settings whose values differ between two Settings (applicable or not)."""
    return {row["name"] for row in schema() if getattr(a, row["name"]) != getattr(b, row["name"])}


def test_every_named_estimator_is_a_preset():
    assert set(PRESETS) == P1_P2_ESTIMATORS | OURS


def test_ekf_is_a_window_of_one_and_iekf_differs_only_in_iterations():
    ekf, iekf = resolve("ekf"), resolve("iekf")
    assert ekf.window == 1
    assert differing(ekf, iekf) == {"gauss_newton"}


def test_ri_fls_differs_from_fls_only_in_chart_and_imu_jacobians():
    fls, ri = resolve("fls"), resolve("ri-fls")
    assert differing(fls, ri) == {"chart", "imu_jacobians"}


def test_fej_fls_differs_from_fls_only_in_fej_and_the_imu_error():
    fls, fej = resolve("fls"), resolve("fej-fls")
    assert differing(fls, fej) == {"fej", "imu_error"}
    assert (fej.fej, fej.imu_error) == (True, "body")


def test_fej_msckf_is_the_msckf_with_sliding_clones_and_first_estimates():
    msckf, fej = resolve("msckf"), resolve("fej-msckf")
    assert differing(msckf, fej) == {"window", "marginalize", "clones", "fej", "imu_error", "max_triangulation_px",
                                     "robust_scale", "gating_chi2", "min_parallax_deg", "min_depth",
                                     "max_depth"}  # fmt: skip
    assert (fej.window, fej.marginalize, fej.clones, fej.fej) == (11, "msckf_sliding", "full", True)
    assert (fej.min_depth, fej.max_depth) == (0.25, 40.0)  # OpenVINS's min_dist / max_dist
    assert fej.gating_chi2 == pytest.approx(5 * msckf.gating_chi2, rel=1e-3)  # OpenVINS's chi2_multipler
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


def test_presets_command_prints_the_schema_as_json(capsys):
    assert main(["presets", "--json"]) == 0
    table = json.loads(capsys.readouterr().out)
    rows = {row["name"]: row for row in table["settings"]}
    assert rows["solver"]["choices"] == ["gn", "lm"] and rows["solver"]["default"] == "gn"
    assert rows["window"]["range"] == "[0, 10000]" and rows["window"]["type"] == "int"
    assert rows["reanchor"]["applies_to"] == "landmarks=state with landmark_model=inverse_depth"
    assert all(row["doc"] for row in rows.values())
    assert table["presets"]["msckf"]["values"]["landmarks"] == "msckf"
    assert table["presets"]["msckf"]["resolved"]["window"] == 5
    assert table["presets"]["swf"]["resolved"]["clones"] is None  # clones apply to landmarks=msckf only
    assert "gtsam-inc-fls" in table["peers"]
