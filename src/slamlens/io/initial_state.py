"""``initial_state.yaml``: the prior an estimator starts from (written by the simulators).

P2 (Simulation Setup): estimators start at the true pose with a velocity corrupted by N(0, 0.05^2 I). The file
holds the prior mean (t_ns, p, q_wxyz, v, b_g, b_a) and its standard deviations per error block in the
navigation error order of DESIGN.md Sec. 3: (dtheta, dv, dp, db_g, db_a).
"""

from dataclasses import dataclass

import numpy as np
import yaml

from slamlens.io.atomic import atomic_write
from slamlens.io.calibration import read_yaml, yaml_field, yaml_floats
from slamlens.io.errors import InputFileError

BLOCKS = ("theta", "v", "p", "b_g", "b_a")


@dataclass
class InitialState:
    """Prior mean at ``t_ns`` and ``sigma`` (15,) standard deviations in (dtheta, dv, dp, db_g, db_a) order."""

    t_ns: int
    p: np.ndarray
    q_wxyz: np.ndarray
    v: np.ndarray
    b_g: np.ndarray
    b_a: np.ndarray
    sigma: np.ndarray

    @property
    def covariance(self):
        return np.diag(self.sigma**2)


def write_initial_state(path, prior):
    sigma = np.asarray(prior.sigma, dtype=float).reshape(15)
    doc = {
        "t_ns": int(prior.t_ns),
        "p": [float(x) for x in prior.p],
        "q_wxyz": [float(x) for x in prior.q_wxyz],
        "v": [float(x) for x in prior.v],
        "b_g": [float(x) for x in prior.b_g],
        "b_a": [float(x) for x in prior.b_a],
        "sigma": {name: [float(x) for x in sigma[3 * k:3 * k + 3]] for k, name in enumerate(BLOCKS)},
    }
    with atomic_write(path) as f:
        f.write("# Initial-state prior: mean and per-axis standard deviations, error order (dtheta, dv, dp, "
                "db_g, db_a)\n")  # fmt: skip
        yaml.safe_dump(doc, f, sort_keys=False, default_flow_style=None)


def read_initial_state(path):
    data = read_yaml(path)
    t_ns = yaml_field(data, "t_ns", path)
    if not isinstance(t_ns, int):
        raise InputFileError(path, f"field 't_ns' must be an integer, got {t_ns!r}")
    vec = {key: yaml_floats(yaml_field(data, key, path), key, path, 3) for key in ("p", "v", "b_g", "b_a")}
    q = yaml_floats(yaml_field(data, "q_wxyz", path), "q_wxyz", path, 4)
    if abs(np.linalg.norm(q) - 1) > 1e-6:
        raise InputFileError(path, f"field 'q_wxyz' has norm {np.linalg.norm(q):.6f}, expected 1")
    sigmas = yaml_field(data, "sigma", path)
    sigma = np.concatenate([yaml_floats(yaml_field(sigmas, name, path, "sigma."), f"sigma.{name}", path, 3)
                            for name in BLOCKS])  # fmt: skip
    if (sigma < 0).any():
        raise InputFileError(path, "field 'sigma' has a negative standard deviation")
    return InitialState(t_ns=t_ns, q_wxyz=q, sigma=sigma, **vec)
