"""One vocabulary for every engine setting, from the CLI to C++ and back into run.json (settings_schema.cpp):
each setting set with ``--set`` reaches the engine under its own name and value and run.json records what the
engine used; a setting that does not apply to the policy, an unknown one and an out-of-range value are refused
with a message naming the setting and what is valid."""

import json
import math
from pathlib import Path

import pytest

from slamlens.cli.main import main
from slamlens.cli.presets import GENERATED_BEGIN, GENERATED_END, settings_markdown
from slamlens.estimators.presets import PRESETS, Settings, preset_settings, resolve, schema

DOCS = Path(__file__).resolve().parents[1] / "docs" / "settings.md"
ROWS = {row["name"]: row for row in schema()}
# What makes a setting apply where no preset has it on.
ENABLING = {"robust_scale": ["robust_loss=huber"]}


def _text(value):
    return ("true" if value else "false") if isinstance(value, bool) else str(value)


def _candidates(row):
    """Values other than the default, in the setting's type and range."""
    default = row["default"]
    if row["type"] == "bool":
        return [not default]
    if row["type"] == "choice":
        return [c for c in row["choices"] if c != default]
    lo, hi = (float(x) for x in row["range"][1:-1].split(","))
    if row["type"] == "int":
        return [v for v in (default + 1, default + 2, default - 1) if lo <= v <= hi]
    return [v for v in (2 * default, default + 0.5, 0.5 * default) if lo < v < hi and v != default]


def _applicable_case(row, stream):
    """(preset, --set items, value): a preset on which setting the row's name to a non-default value applies
    and that an engine accepts for ``stream``."""
    from slamlens.estimators.runner import engine_for

    for value in _candidates(row):
        item = f"{row['name']}={_text(value)}"
        for preset in PRESETS:
            items = [*ENABLING.get(row["name"], []), item]
            try:
                engine_for(stream, preset, items)
            except ValueError:
                continue
            return preset, items, value
    raise AssertionError(f"no preset takes {row['name']}")


def test_python_settings_are_the_schema():
    """One name per setting: the Settings attributes, to_dict's keys and the schema rows are the same names."""
    settings = Settings()
    assert list(settings.to_dict()) == list(ROWS)
    for name, row in ROWS.items():
        assert getattr(settings, name) == row["default"], name
        assert row["doc"] and row["applies_to"], name
        assert ("choices" in row) == (row["type"] == "choice") and ("range" in row) == (row["type"] in ("int", "float"))


@pytest.mark.parametrize("name", list(ROWS))
def test_every_setting_round_trips_from_the_cli_to_the_engine_and_run_json(name, clean_replay, tmp_path):
    from slamlens.io.stream import Stream

    preset, items, value = _applicable_case(ROWS[name], Stream.open(clean_replay))
    out = tmp_path / "run"
    args = ["run", str(clean_replay), "--estimator", preset, "--out", str(out), "--max-frames", "3", "--no-progress"]
    assert main(args + [a for item in items for a in ("--set", item)]) in (0, 3)  # 3: an estimator failure
    recorded = json.loads((out / "run.json").read_text())["settings"]
    assert set(recorded) == set(ROWS) | {"overrides"}
    assert recorded[name] == value and type(recorded[name]) is type(value), (recorded[name], value)
    assert recorded["overrides"] == items


def test_the_engine_reports_what_it_uses(clean_replay):
    """pixel_sigma=0 takes the stream's (1 px for this noise-free one); stereo needs a right camera (it has one)."""
    from slamlens.estimators.runner import engine_for
    from slamlens.io.stream import Stream

    stream = Stream.open(clean_replay)
    assert stream.calibration.pixel_sigma == 0.0
    used = engine_for(stream, "swf", ["pixel_sigma=0"]).settings
    assert (used.pixel_sigma, used.stereo) == (1.0, True)
    assert engine_for(stream, "swf", ["pixel_sigma=0.7"]).settings.pixel_sigma == 0.7


def test_a_setting_left_from_the_preset_that_does_not_apply_is_recorded_as_unused(clean_replay, tmp_path):
    """ri-fls with smart landmarks: its landmark_model and reanchor do nothing there, and run.json says so."""
    out = tmp_path / "run"
    assert main(["run", str(clean_replay), "--estimator", "ri-fls", "--set", "landmarks=smart", "--out", str(out),
                 "--max-frames", "3", "--no-progress"]) == 0  # fmt: skip
    recorded = json.loads((out / "run.json").read_text())["settings"]
    assert recorded["landmarks"] == "smart" and recorded["chart"] == "right_invariant"
    assert recorded["landmark_model"] is None and recorded["reanchor"] is None and recorded["fej"] is None


@pytest.mark.parametrize("preset, items, message", [
    ("ri-fls", ["landmarks=smart", "reanchor=true"],
     "--set reanchor=true: reanchor applies only with landmarks=state with landmark_model=inverse_depth"),
    ("ri-fls", ["landmarks=smart", "landmark_model=world_point"], "landmark_model applies only with landmarks=state or msckf"),
    ("swf", ["batch=true"], "batch applies only with marginalize=none"),
    ("msckf", ["batch=true"], "batch applies only with marginalize=none"),
    ("swf", ["keyframes=3"], "keyframes applies only with marginalize=okvis"),
    ("ekf", ["max_iterations=5"], "max_iterations applies only with gauss_newton=converged or batch=true"),
    ("swf", ["clones=pose"], "clones applies only with landmarks=msckf"),
    ("swf", ["robust_loss=none", "robust_scale=2"], "robust_scale applies only with robust_loss=huber or cauchy"),
])  # fmt: skip
def test_a_setting_that_does_not_apply_is_refused_with_the_reason(preset, items, message):
    with pytest.raises(ValueError, match=_literal(message)):
        resolve(preset, items)


@pytest.mark.parametrize("preset, item, message", [
    ("swf", "window=1000000000000", "window=1000000000000: expected an integer in [0, 10000]"),
    ("swf", "window=-3", "window=-3: expected an integer in [0, 10000]"),
    ("msckf", "window=-3", "window=-3: expected an integer in [0, 10000]"),
    ("msckf", "window=0", "window=0: marginalize=msckf_third needs window in [3, 10000]"),
    ("swf", "window=2.5", "window=2.5: expected an integer in [0, 10000]"),
    ("swf", "min_parallax_deg=-5", "min_parallax_deg=-5: expected a number in [0, 180)"),
    ("swf", "pixel_sigma=inf", "pixel_sigma=inf: expected a number in [0, 1000000]"),
    ("swf", "pixel_sigma=nan", "pixel_sigma=nan: expected a number in [0, 1000000]"),
    ("swf", "gating_chi2=0", "gating_chi2=0: expected a number in (0, 1e+12]"),
    ("swf", "gating_chi2=-inf", "gating_chi2=-inf: expected a number in (0, 1e+12]"),
    ("fls", "cost_tolerance=1", "cost_tolerance=1: expected a number in [0, 1)"),
    ("swf", "fej=maybe", "fej=maybe: expected true or false"),
    ("swf", "solver=newton", "solver=newton: expected one of gn, lm"),
    ("swf", "windw=3", "unknown setting 'windw' (known: window,"),
    ("swf", "window", "--set window: expected key=value"),
    ("swf", "min_depth=200", "min_depth=200, max_depth=100: expected min_depth < max_depth"),
])  # fmt: skip
def test_bad_values_are_refused_naming_the_setting_and_the_valid_range(preset, item, message):
    with pytest.raises(ValueError, match=_literal(message)):
        resolve(preset, [item])


def test_bad_values_are_refused_by_the_cli_before_any_work(clean_replay, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", str(clean_replay), "--estimator", "swf", "--set", "pixel_sigma=inf", "--out", str(out),
                 "--no-progress"]) == 1  # fmt: skip
    assert "pixel_sigma=inf: expected a number in [0, 1000000]" in capsys.readouterr().err
    assert not out.exists()


def test_assigning_an_attribute_is_checked_too():
    settings = Settings()
    settings.window = 7
    assert settings.window == 7
    with pytest.raises(ValueError, match=_literal("window=-1: expected an integer in [0, 10000]")):
        settings.window = -1
    with pytest.raises(ValueError, match="expected true or false"):
        settings.fej = 1
    with pytest.raises(ValueError, match="expected one of gn, lm"):
        settings.solver = "newton"
    settings.horizon_s = 2  # an int where a float is expected
    assert settings.horizon_s == 2.0 and isinstance(settings.horizon_s, float)
    assert math.isclose(Settings().reintegrate_gyro, 0.02)  # one default, in C++


@pytest.mark.parametrize("preset", list(PRESETS))
def test_every_value_a_preset_sets_applies_to_it(preset):
    """A preset lists only settings its engine uses (else `slamlens presets` would show knobs that do nothing)."""
    settings = preset_settings(preset)
    unused = [name for name in PRESETS[preset] if not settings.applies(name)]
    assert not unused, unused


def test_docs_settings_table_is_generated_from_the_schema():
    """docs/settings.md holds `slamlens presets --markdown` between its markers; after changing a setting,
    regenerate it with `slamlens presets --write-doc docs/settings.md`."""
    text = DOCS.read_text()
    assert GENERATED_BEGIN in text and GENERATED_END in text
    assert text.split(GENERATED_BEGIN, 1)[1].split(GENERATED_END, 1)[0] == settings_markdown()


def _literal(message):
    import re

    return re.escape(message)


def test_settings_are_equal_when_every_setting_is_and_hash_alike():
    ri = resolve("ri-fls")
    assert resolve("fls", ["chart=right_invariant", "imu_jacobians=identity"]) == ri
    assert hash(resolve("fls", ["chart=right_invariant", "imu_jacobians=identity"])) == hash(ri)
    assert resolve("fls") != ri and resolve("ri-fls", ["robust_scale=2"]) != ri
    assert len({resolve("fls"), resolve("fls"), ri}) == 2
