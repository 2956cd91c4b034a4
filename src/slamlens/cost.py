"""The running cost (C++ ``cpp/slamlens/cost``): variables, residual blocks, robust losses, linear priors.

``Problem`` holds variables ``(id, kind, chart, value, fixed, first estimate)`` and residuals. Values are raw
storage (``cpp/slamlens/cost/variable_kind.hpp``): ``pose`` is R column-major (9) then p (3), ``nav_state`` is
R (9), v (3), p (3), ``pose2`` is (x, y, theta), ``point2``/``point3``/``bias``/``inverse_depth`` are plain vectors.
Residuals are added by name with ``add_residual(name, ids, **params)``; ``registered_residuals()`` lists them.
"""

import numpy as np

from slamlens import _core

registered_residuals = _core.cost.registered_residuals
storage_plus = _core.cost.storage_plus
storage_minus = _core.cost.storage_minus


def _as_param(value):
    """Scalars -> 1x1, vectors -> n x 1, matrices unchanged (float64), as the C++ registry expects."""
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        return a.reshape(1, 1)
    if a.ndim == 1:
        return a.reshape(-1, 1)
    if a.ndim == 2:
        return a
    raise ValueError(f"residual parameter must be a scalar, vector or matrix, got shape {a.shape}")


class Problem(_core.cost.Problem):
    """A ``slamlens._core.cost.Problem`` whose ``add_residual`` takes keyword parameters and numpy arrays."""

    def add_residual(self, name, ids, loss="none", loss_scale=1.0, **params):
        """Add registered residual ``name`` on variables ``ids``; ``loss`` is none, huber or cauchy."""
        converted = {key: _as_param(value) for key, value in params.items()}
        return super().add_residual(name, [int(i) for i in ids], converted, loss, float(loss_scale))

    def add_variable(self, id, kind, value, chart="traditional_global", fixed=False):
        return super().add_variable(int(id), kind, np.asarray(value, dtype=np.float64).ravel(order="F"), chart, fixed)

    def add_prior(self, id, mean, sqrt_information, loss="none", loss_scale=1.0):
        return super().add_prior(
            int(id), np.asarray(mean, dtype=np.float64).ravel(order="F"),
            np.atleast_2d(np.asarray(sqrt_information, dtype=np.float64)), loss, float(loss_scale))

    def add_linear_prior(self, ids, R, r0, x_star):
        return super().add_linear_prior(
            [int(i) for i in ids], np.atleast_2d(np.asarray(R, dtype=np.float64)),
            np.asarray(r0, dtype=np.float64).ravel(), [np.asarray(x, dtype=np.float64).ravel(order="F") for x in x_star])

    def set_value(self, id, value):
        return super().set_value(int(id), np.asarray(value, dtype=np.float64).ravel(order="F"))


def pose_storage(R, p):
    """Raw storage of a pose (R, p) (12): R column-major, then p."""
    R = np.asarray(R, dtype=np.float64).reshape(3, 3)
    return np.concatenate([R.ravel(order="F"), np.asarray(p, dtype=np.float64).reshape(3)])


def nav_state_storage(R, v, p):
    """Raw storage of a nav state (R, v, p) (15): R column-major, then v, then p."""
    return np.concatenate([pose_storage(R, v), np.asarray(p, dtype=np.float64).reshape(3)])


def split_nav_state(x):
    """(R, v, p) of a nav state's raw storage."""
    x = np.asarray(x, dtype=np.float64)
    return x[:9].reshape(3, 3, order="F"), x[9:12].copy(), x[12:15].copy()
