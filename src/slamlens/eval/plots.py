"""PNG figures of the metrics (matplotlib's object API with the Agg canvas: no display, no global state)."""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from slamlens.io.atomic import atomic_write


def _save(fig, path):
    path = Path(path)
    with atomic_write(path, "wb") as f:
        fig.savefig(f, format="png", dpi=120)
    return path


def plot_ate(result, path):
    """Top view of reference and aligned estimate, and the translation error over time."""
    fig = Figure(figsize=(10, 4.5), layout="constrained")
    top, err = fig.subplots(1, 2)
    top.plot(result.ref.p[:, 0], result.ref.p[:, 1], "k-", label="reference")
    est = result.est_aligned.p
    top.plot(est[:, 0], est[:, 1], "b-", label=f"estimate ({result.alignment.method})")
    top.set(xlabel="x [m]", ylabel="y [m]", aspect="equal", title="trajectory (top view)")
    top.legend()
    t = result.errors.t - result.errors.t[0]
    err.plot(t, result.errors.translation_m, "b-")
    rotation = "" if result.rotation_rmse_deg is None else f", {result.rotation_rmse_deg:.2f} deg"
    err.set(xlabel="t [s]", ylabel="translation error [m]", title=f"ATE RMSE {result.translation_rmse_m:.3f} m{rotation}")
    return _save(fig, path)


def plot_rpe(result, path):
    """Translation and rotation error of each RPE segment."""
    fig = Figure(figsize=(10, 4), layout="constrained")
    trans, rot = fig.subplots(1, 2)
    k = np.arange(result.pairs.shape[0])
    trans.plot(k, result.translation_m, "b.-")
    trans.set(xlabel="segment", ylabel="translation error [m]", title=f"RPE per {result.delta_m:g} m")
    rot.plot(k, result.rotation_deg, "r.-")
    rot.set(xlabel="segment", ylabel="rotation error [deg]")
    return _save(fig, path)


def plot_drift(results, path):
    """P1 Fig. 1: drift against distance travelled; ``results`` maps a label to a DriftResult."""
    fig = Figure(figsize=(6, 4), layout="constrained")
    ax = fig.subplots()
    for label, result in results.items():
        ax.plot(result.distance_m, result.translation_m, ".-", label=label)
    ax.set(xlabel="distance travelled [m]", ylabel="drift [m]", title="drift vs distance")
    ax.legend()
    return _save(fig, path)


def plot_nees(result, path):
    """P2 Fig. 2: run-averaged NEES of position, orientation and pose with the 95 % chi-square band."""
    fig = Figure(figsize=(10, 7), layout="constrained")
    axes = fig.subplots(len(result.nees), 1, sharex=True)
    for ax, (name, series) in zip(axes, result.nees.items()):
        low, high = result.band[name]
        ax.semilogy(result.t, series, "b-", label=f"NEES ({result.successful} runs)")
        ax.axhspan(low, high, color="g", alpha=0.2, label="95 % band")
        ax.set(ylabel=f"{name} NEES")
        ax.legend(loc="upper left")
    axes[-1].set(xlabel="t [s]")
    return _save(fig, path)


def plot_rmse(result, path):
    """P2 Fig. 3: RMSE over runs per axis of position, orientation and (when known) the IMU biases."""
    units = {"position": ("m", 1.0), "orientation": ("deg", np.degrees(1.0)), "gyro_bias": ("rad/s", 1.0),
             "accel_bias": ("m/s^2", 1.0)}  # fmt: skip
    fig = Figure(figsize=(10, 2.5 * len(result.rmse_axes)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(result.rmse_axes), 1, sharex=True))
    for ax, (name, series) in zip(axes, result.rmse_axes.items()):
        unit, factor = units[name]
        for axis in range(series.shape[1]):
            ax.plot(result.t, series[:, axis] * factor, label="xyz"[axis])
        ax.set(ylabel=f"{name} [{unit}]")
        ax.legend(loc="upper left")
    axes[-1].set(xlabel="t [s]")
    return _save(fig, path)
