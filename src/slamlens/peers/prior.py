"""The state a peer starts from: the stream's ``initial_state.yaml`` or, when there is none, the ground truth's
state at the first frame with the fixed sigmas of ``PeerSettings.groundtruth_prior_sigma`` (run.json says which).
"""

import numpy as np

from slamlens.io.initial_state import InitialState
from slamlens.peers.settings import nonzero

MAX_PRIOR_OFFSET_NS = 2_500_000  # the prior must sit at the first frame (half an EuRoC IMU period of slack)


class PriorUnavailableError(ValueError):
    """Neither an initial state nor ground truth with velocity and biases near the first frame."""


def initial_prior(stream, settings):
    """``(InitialState, source)`` for the first frame of ``stream``; ``source`` is written to run.json."""
    if not len(stream):
        raise PriorUnavailableError(f"{stream.path}: the stream has no frames")
    t_first = int(stream.frame_times_ns[0])
    prior = stream.initial_state
    if prior is not None:
        source = "initial_state.yaml"
    else:
        truth = stream.groundtruth_states
        if truth is None:
            raise PriorUnavailableError(f"{stream.path}: no initial_state.yaml and no groundtruth_states.csv to "
                                        "start from")  # fmt: skip
        k = int(np.argmin(np.abs(truth.t_ns - t_first)))
        sigma = np.repeat(np.asarray(settings.groundtruth_prior_sigma, dtype=float), 3)
        prior = InitialState(t_ns=int(truth.t_ns[k]), p=truth.p[k], q_wxyz=truth.q_wxyz[k], v=truth.v[k],
                             b_g=truth.b_g[k], b_a=truth.b_a[k], sigma=sigma)  # fmt: skip
        source = "groundtruth_states.csv (the stream has no initial_state.yaml)"
    offset = prior.t_ns - t_first
    if abs(offset) > MAX_PRIOR_OFFSET_NS:
        raise PriorUnavailableError(f"{stream.path}: the initial state is at t_ns={prior.t_ns}, "
                                    f"{offset * 1e-6:.3f} ms from the first frame (at most "
                                    f"{MAX_PRIOR_OFFSET_NS * 1e-6} ms allowed)")  # fmt: skip
    sigma = nonzero(prior.sigma, settings.prior_sigma_if_zero)
    prior = InitialState(t_ns=prior.t_ns, p=prior.p, q_wxyz=prior.q_wxyz, v=prior.v, b_g=prior.b_g, b_a=prior.b_a,
                         sigma=sigma)  # fmt: skip
    return prior, source
