"""The initial-state prior written with a simulation (P2, Simulation Setup): estimators start at the true pose
with a velocity corrupted by N(0, sigma_v^2 I).

Biases: when the true initial biases were themselves drawn from N(0, sigma_b^2 I) (the torus; replays whose
ground truth has no biases) the prior mean is zero; when they come from the ground truth (real biases, often
several sigma from zero) the mean is truth + N(0, sigma_b^2 I). Either way the truth is a sample of the prior,
so NEES starts consistent. With the real IMU and no bias ground truth, the mean is zero and the truth unknown.
"""

import numpy as np

from slamlens.io.initial_state import InitialState


def simulation_prior(truth, rng, velocity_sigma, bias_sigma, biases_drawn_from_prior, pose_sigma=1e-4):
    """InitialState at the first sample of ``truth`` (NavStates; ``b_g`` may be None when unknown)."""
    sg, sa = bias_sigma
    v = truth.v[0] + rng.normal(scale=velocity_sigma, size=3)
    if biases_drawn_from_prior or truth.b_g is None:
        b_g, b_a = np.zeros(3), np.zeros(3)
    else:
        b_g = truth.b_g[0] + rng.normal(scale=sg, size=3)
        b_a = truth.b_a[0] + rng.normal(scale=sa, size=3)
    sigma = np.concatenate([np.full(3, pose_sigma), np.full(3, velocity_sigma), np.full(3, pose_sigma),
                            np.full(3, sg), np.full(3, sa)])  # fmt: skip
    return InitialState(t_ns=int(truth.t_ns[0]), p=truth.p[0], q_wxyz=truth.q_wxyz[0], v=v, b_g=b_g, b_a=b_a,
                        sigma=sigma)  # fmt: skip
