"""The fault suite: every fault of slamlens.sim.faults through every preset on a short stream; each run meets
its fault's outcome class (slamlens.experiments.fault_table: completes within an ATE bound, or ends degraded /
failed), and no preset ends ok with an ATE ten times its unfaulted run's. The grid is docs/reliability.md's."""

import pytest

from slamlens.experiments.fault_table import MAX_OK_ATE_FACTOR, run_grid


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    return run_grid(tmp_path_factory.mktemp("faults"))


def test_unfaulted_runs_are_ok(outcomes):
    clean = [o for o in outcomes if o.fault == "none"]
    assert clean and all(o.status == "ok" for o in clean), [(o.preset, o.status, o.reasons) for o in clean]
    assert all(o.ate_m < 0.2 for o in clean), [(o.preset, o.ate_m) for o in clean]


# Cells that miss their class (docs/reliability.md marks them **!**); none today. A cell listed here is still
# asserted to miss, so that a fix shortens the list.
KNOWN_GAPS = set()


def test_every_fault_meets_its_outcome_class(outcomes):
    missed = {(o.fault, o.preset): "; ".join(o.problems()) for o in outcomes if o.problems()}
    unexpected = {k: v for k, v in missed.items() if k not in KNOWN_GAPS}
    assert not unexpected, "\n".join(f"{f} / {p}: {why}" for (f, p), why in unexpected.items())
    assert set(missed) == KNOWN_GAPS, f"fixed, remove from KNOWN_GAPS: {sorted(KNOWN_GAPS - set(missed))}"


def test_no_run_ends_ok_far_outside_its_unfaulted_accuracy(outcomes):
    bad = {(o.fault, o.preset) for o in outcomes if o.status == "ok" and o.ate_m > MAX_OK_ATE_FACTOR * o.clean_ate_m}
    assert bad <= KNOWN_GAPS, sorted(bad - KNOWN_GAPS)


def test_flagged_runs_name_their_reason(outcomes):
    for o in outcomes:
        if o.status in ("degraded", "failed"):
            assert o.reasons and all(r.strip() for r in o.reasons), (o.fault, o.preset)
            assert not any("[1125899906842" in r or "variable(s) [" in r for r in o.reasons), o.reasons


def test_an_imu_that_contradicts_the_images_ends_the_run(outcomes):
    # Swapped accelerometer axes: the images stop agreeing within a second. Stray low-parallax tracks among the
    # views the diverged state cannot explain do not pass for a hover, nor do the one or two landmarks it keeps
    # fitting while it refuses every new track (engine: max_frames_without_landmarks), so every preset fails
    # rather than drifting on `degraded`.
    swapped = {o.preset: o.status for o in outcomes if o.fault == "swapped accel x/z"}
    assert swapped and all(s == "failed" for s in swapped.values()), swapped
