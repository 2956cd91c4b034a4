"""The state a peer starts from, the same as our presets': the stream's ``initial_state.yaml``, or when there is
none (a front-end stream of real or rendered images) static initialization at rest or initialization in motion
(:func:`slamlens.frontend.initialization.start_for_stream`, the very function the presets start from; run.json's
``prior_source`` says which). Never the ground truth.
"""

import numpy as np

from slamlens import lie
from slamlens.frontend.initialization import start_for_stream
from slamlens.io.initial_state import InitialState
from slamlens.peers.settings import nonzero

MAX_PRIOR_OFFSET_NS = 2_500_000  # the prior must sit at the first frame (half an EuRoC IMU period of slack)


class PriorUnavailableError(ValueError):
    """Neither an initial state nor ground truth with velocity and biases near the first frame."""


def initial_prior(stream, settings):
    """``(InitialState, source)`` for the first frame of ``stream`` from the presets' start
    (:func:`~slamlens.frontend.initialization.start_for_stream`), as GTSAM's prior wants it; ``source`` is
    written to run.json."""
    if not len(stream):
        raise PriorUnavailableError(f"{stream.path}: the stream has no frames")
    t_first = int(stream.frame_times_ns[0])
    try:
        start = start_for_stream(stream, stream.seconds(t_first))
    except ValueError as exc:
        raise PriorUnavailableError(f"{stream.path}: no initial_state.yaml, and {exc}") from exc
    written = stream.initial_state
    offset = 0 if written is None else written.t_ns - t_first
    if abs(offset) > MAX_PRIOR_OFFSET_NS:
        raise PriorUnavailableError(f"{stream.path}: the initial state is at t_ns={written.t_ns}, "
                                    f"{offset * 1e-6:.3f} ms from the first frame (at most "
                                    f"{MAX_PRIOR_OFFSET_NS * 1e-6} ms allowed)")  # fmt: skip
    b = np.asarray(start.bias, float)
    sigma = nonzero(np.sqrt(np.diag(start.covariance)), settings.prior_sigma_if_zero)
    prior = InitialState(t_ns=t_first, p=start.p, q_wxyz=lie.rot_to_quat(start.R), v=start.v, b_g=b[:3], b_a=b[3:],
                         sigma=sigma)  # fmt: skip
    return prior, start.source
