"""One run of an experiment: which estimator, with which settings, on which input, with which seed.

A spec's identity is the SHA-256 of its canonical JSON; its output folder is
``<estimator>/<input stem>/seed<seed>-<first 10 hex digits>``, so two specs never share a folder and the same
spec always finds its cached result again.
"""

import hashlib
import json
import re
from dataclasses import dataclass, field
from pathlib import PurePath


def safe_name(text):
    """A file- and folder-name-safe version of ``text`` (runs of other characters become one ``_``)."""
    return re.sub(r"[^A-Za-z0-9._+-]+", "_", str(text)).strip("_") or "_"


@dataclass(frozen=True)
class RunSpec:
    estimator: str
    input: str
    seed: int = 0
    settings: dict = field(default_factory=dict)

    def to_dict(self):
        return {"estimator": self.estimator, "input": self.input, "seed": int(self.seed), "settings": self.settings}

    @classmethod
    def from_dict(cls, data):
        return cls(estimator=data["estimator"], input=data["input"], seed=int(data["seed"]),
                   settings=dict(data.get("settings", {})))  # fmt: skip

    def key(self):
        """SHA-256 hex digest of the canonical JSON of the spec (settings must be JSON-serializable)."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def folder(self):
        """Relative output folder of this run."""
        stem = PurePath(self.input).stem if self.input else "none"
        return PurePath(safe_name(self.estimator), safe_name(stem), f"seed{int(self.seed):04d}-{self.key()[:10]}")


def seeded_specs(estimator, input, runs, settings=None, first_seed=0):
    """``runs`` Monte Carlo specs of one estimator on one input, seeds first_seed, first_seed + 1, ..."""
    return [RunSpec(estimator, input, seed, dict(settings or {})) for seed in range(first_seed, first_seed + runs)]
