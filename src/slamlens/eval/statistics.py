"""Summary statistics of an error series, as evo reports them (rmse, mean, median, std, min, max, sse)."""

import numpy as np


def rmse(values):
    """Root mean square of a 1-D array; ValueError on an empty or non-finite series (never a silent NaN)."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        raise ValueError("cannot compute an RMSE of an empty error series")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"error series holds {np.count_nonzero(~np.isfinite(values))} NaN or infinite values")
    return float(np.sqrt(np.mean(values**2)))


def summary(values):
    """Dict of evo's statistics of an error series."""
    values = np.asarray(values, dtype=float)
    return {
        "rmse": rmse(values),
        "mean": float(np.mean(values)),
        "median": float(np.median(values)),
        "std": float(np.std(values)),
        "min": float(np.min(values)),
        "max": float(np.max(values)),
        "sse": float(np.sum(values**2)),
        "count": int(values.size),
    }
