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


def test_every_fault_meets_its_outcome_class(outcomes):
    missed = [f"{o.fault} / {o.preset}: {'; '.join(o.problems())}" for o in outcomes if o.problems()]
    assert not missed, "\n".join(missed)


def test_no_run_ends_ok_far_outside_its_unfaulted_accuracy(outcomes):
    bad = [(o.fault, o.preset, o.ate_m, o.clean_ate_m) for o in outcomes
           if o.status == "ok" and o.ate_m > MAX_OK_ATE_FACTOR * o.clean_ate_m]  # fmt: skip
    assert not bad


def test_flagged_runs_name_their_reason(outcomes):
    for o in outcomes:
        if o.status in ("degraded", "failed"):
            assert o.reasons and all(r.strip() for r in o.reasons), (o.fault, o.preset)
            assert not any("[1125899906842" in r or "variable(s) [" in r for r in o.reasons), o.reasons
