"""Timestamp association of two trajectories, as evo's ``sync.associate_trajectories`` (nearest time).

Each stamp of the trajectory with fewer poses is paired with the nearest stamp of the other one if the two
differ by at most ``max_diff`` seconds; stamps without a partner are dropped. Ties go to the earlier stamp.
"""

import numpy as np

from slamlens.io.tum import Trajectory


def match_timestamps(t_short, t_long, max_diff):
    """Indices (i_short, i_long) pairing each ``t_short`` stamp with its nearest ``t_long`` stamp within max_diff.

    Both arrays must increase. Returns two int arrays of equal length (possibly empty).
    """
    t_short = np.asarray(t_short, dtype=float)
    t_long = np.asarray(t_long, dtype=float)
    if t_long.size == 0 or t_short.size == 0:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    upper = np.clip(np.searchsorted(t_long, t_short, side="right"), 0, t_long.size - 1)
    lower = np.clip(upper - 1, 0, t_long.size - 1)
    diff_upper = np.abs(t_long[upper] - t_short)
    diff_lower = np.abs(t_short - t_long[lower])
    nearest = np.where(diff_lower <= diff_upper, lower, upper)
    diff = np.minimum(diff_lower, diff_upper)
    keep = diff <= max_diff
    return np.nonzero(keep)[0], nearest[keep]


def associate_indices(t_ref, t_est, max_diff=0.01):
    """Index pairs (i_ref, i_est) of associated stamps, starting from the shorter of the two series (as evo)."""
    t_ref = np.asarray(t_ref, dtype=float)
    t_est = np.asarray(t_est, dtype=float)
    if t_est.size <= t_ref.size:
        i_est, i_ref = match_timestamps(t_est, t_ref, max_diff)
    else:
        i_ref, i_est = match_timestamps(t_ref, t_est, max_diff)
    return i_ref, i_est


def subset(trajectory, indices):
    """The poses of ``trajectory`` at ``indices``, as a new Trajectory."""
    q = None if trajectory.q_wxyz is None else trajectory.q_wxyz[indices]
    return Trajectory(t=trajectory.t[indices], p=trajectory.p[indices], q_wxyz=q)


def associate(ref, est, max_diff=0.01):
    """(ref', est') holding only the associated poses, pairwise at matching times.

    Raises ValueError if no stamps match, naming both time ranges so a clock mismatch is visible.
    """
    i_ref, i_est = associate_indices(ref.t, est.t, max_diff)
    if i_ref.size == 0:
        raise ValueError(
            f"no timestamps match within {max_diff} s: reference spans [{ref.t[0]:.6f}, {ref.t[-1]:.6f}] s, "
            f"estimate spans [{est.t[0]:.6f}, {est.t[-1]:.6f}] s (different clocks?)"
        )
    return subset(ref, i_ref), subset(est, i_est)
