"""The estimators an experiment compares, by the names the papers give them, and the ``run_fn`` that runs one.

An :class:`Entry` is a row of a paper's table: its label ("OKVIS(n=10;k=5)", "Inc. FLS"), and either a slamlens
preset with ``key=value`` overrides, a GTSAM peer (``gtsam-*``) with peer settings, or nothing at all (an
estimator the engine does not implement yet: listed in the table as such, never faked).
"""

import json
from dataclasses import dataclass, field
from pathlib import Path

from slamlens.estimator_names import is_peer
from slamlens.experiments.run_spec import RunSpec


@dataclass(frozen=True)
class Entry:
    label: str  # the paper's name of the estimator
    estimator: str | None  # slamlens preset or GTSAM peer; None = not implemented
    settings: dict = field(default_factory=dict)  # peer settings, or {"overrides": [...]} for a preset
    note: str = ""  # why it is not implemented, or what it stands for
    max_runs: int | None = None  # run on the first max_runs inputs only (an estimator too slow for all of them)

    @property
    def implemented(self):
        return self.estimator is not None

    def runs(self, available):
        """How many of ``available`` inputs this estimator runs on."""
        return available if self.max_runs is None else min(available, self.max_runs)

    def spec(self, stream_dir, seed):
        """The run spec of this estimator on one stream (the stream's seed is the run's seed)."""
        return RunSpec(self.estimator, str(stream_dir), seed, {"label": self.label, **self.settings})


def preset(label, name, *overrides, note="", max_runs=None):
    return Entry(label, name, {"overrides": list(overrides)} if overrides else {}, note, max_runs)


def peer(label, name, note="", **settings):
    return Entry(label, name, dict(settings), note)


def not_implemented(label, note):
    return Entry(label, None, {}, note)


def run_estimator(spec, run_dir):
    """``run_fn`` of the experiments: a slamlens preset (``run_stream``) or a GTSAM peer (``run_peer``) on the
    stream ``spec.input``; returns the run's status for the ``done`` marker (failures are results, not crashes)."""
    settings = {k: v for k, v in spec.settings.items() if k != "label"}
    if is_peer(spec.estimator):
        from slamlens.peers import run_peer

        result = run_peer(spec.estimator, spec.input, run_dir, settings)
        return {"status": result.status, "message": result.message, "frames": result.frames}
    from slamlens.estimators.runner import run_stream

    result = run_stream(spec.input, run_dir, spec.estimator, settings.get("overrides", ()), progress=False,
                        seed=spec.seed)  # fmt: skip
    return {"status": result.status, "message": result.message, "frames": result.frames}


# What a run whose run.json lacks a setting did, where that differs from the setting's default: a run that
# records no imu_integration stepped Forster's way (euler). A setting missing here did its default.
BEFORE_THE_SETTING = {"imu_integration": "euler"}


def _consistent(name, requested, recorded):
    """Whether a run that recorded ``recorded`` (what its engine used) ran the setting now resolved to
    ``requested``. None (the setting does not apply to the policy) matches anything; two settings are decided by
    the stream: stereo=true runs mono on a mono stream, pixel_sigma=0 takes the stream's."""
    if requested is None:
        return True
    if name == "stereo" and requested:
        return True
    if name == "pixel_sigma" and requested == 0:
        return True
    return recorded == requested


def run_is_current(spec, run_dir):
    """Whether a finished preset run was made with the settings its spec resolves to today (run.json records
    them): a preset's defaults can change, and a cache keyed by the spec alone would keep the old runs. Engine
    code is not compared: after an engine change, reproduce into a new folder. Peer runs are always current."""
    if is_peer(spec.estimator):
        return True
    from slamlens.estimators.presets import resolve, schema

    try:
        recorded = json.loads((Path(run_dir) / "run.json").read_text())["settings"]
        now = resolve(spec.estimator, spec.settings.get("overrides", ())).to_dict()
    except (OSError, ValueError, KeyError, TypeError):
        return False
    defaults = {row["name"]: row["default"] for row in schema()}
    for name, requested in now.items():
        before = BEFORE_THE_SETTING.get(name, defaults[name])
        if not _consistent(name, requested, recorded.get(name, before)):
            return False
    return True
