"""PNG figures of the reproductions that compare several estimators in one plot (P1 Fig. 1, P2 Figs. 2-4).

matplotlib's object API with the Agg canvas (no display, no global state), saved atomically.
"""

import numpy as np
from matplotlib.figure import Figure

from slamlens.eval.plots import _save

RMSE_UNITS = {"position": ("m", 1.0), "orientation": ("deg", float(np.degrees(1.0))),
              "gyro_bias": ("rad/s", 1.0), "accel_bias": ("m/s^2", 1.0)}  # fmt: skip


def plot_drift_curves(curves, path, title):
    """P1 Fig. 1: drift against distance travelled; ``curves`` maps an estimator label to a DriftResult."""
    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    for label, drift in curves.items():
        ax.plot(drift.distance_m, drift.translation_m, ".-", label=label)
    ax.set(xlabel="distance travelled [m]", ylabel="drift [m]", title=title)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_nees_histories(results, path, title, component="pose"):
    """P2 Figs. 2 and 4: run-averaged NEES of ``component`` over time per estimator (label -> MonteCarloResult),
    with the 95 % chi-square band of the largest successful run count."""
    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.subplots()
    for label, mc in results.items():
        ax.semilogy(mc.t, mc.nees[component], lw=1, label=f"{label} ({mc.successful} runs)")
    most = max(results.values(), key=lambda mc: mc.successful)
    low, high = most.band[component]
    ax.axhspan(low, high, color="0.5", alpha=0.2, label=f"95 % band, {most.successful} runs")
    dof = 6 if component == "pose" else 3
    ax.axhline(dof, color="k", ls="--", lw=1, label=f"expected ({dof})")
    ax.set(xlabel="t [s]", ylabel=f"{component} NEES", title=title)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_rmse_per_axis(results, path, title):
    """P2 Fig. 3: RMSE over runs of each axis of position, orientation and the biases, one panel per component
    and axis, one line per estimator (label -> MonteCarloResult)."""
    components = [c for c in RMSE_UNITS if all(c in mc.rmse_axes for mc in results.values())]
    fig = Figure(figsize=(12, 2.6 * len(components)), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(components), 3, sharex=True))
    for row, component in zip(axes, components):
        unit, factor = RMSE_UNITS[component]
        for axis, ax in enumerate(row):
            for label, mc in results.items():
                ax.plot(mc.t, mc.rmse_axes[component][:, axis] * factor, lw=1, label=label)
            ax.set(title=f"{component} {'xyz'[axis]}", ylabel=f"[{unit}]")
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set(xlabel="t [s]")
    fig.suptitle(title)
    return _save(fig, path)


def plot_pareto(points, path, title):
    """ATE against CPU per frame, one point per estimator: ``points`` = [(label, ate_m, ms_per_frame, consistent)].
    Consistent estimators are filled, the others hollow; the line joins the Pareto front (no other point is both
    faster and more accurate)."""
    fig = Figure(figsize=(9, 6), layout="constrained")
    ax = fig.subplots()
    for label, ate, ms, consistent in points:
        ax.scatter(ms, ate, s=36, marker="o", facecolors="C0" if consistent else "none", edgecolors="C0")
        ax.annotate(label, (ms, ate), fontsize=6, xytext=(3, 2), textcoords="offset points")
    front, best = [], np.inf
    for label, ate, ms, _ in sorted(points, key=lambda p: (p[2], p[1])):
        if ate < best:
            front.append((ms, ate))
            best = ate
    ax.plot(*zip(*front), "-", color="0.6", lw=1, zorder=0, label="Pareto front")
    ax.scatter([], [], marker="o", color="C0", label="NEES inside the 95 % band")
    ax.scatter([], [], marker="o", facecolors="none", edgecolors="C0", label="NEES outside")
    ax.set(xscale="log", yscale="log", xlabel="CPU per frame, median [ms]", ylabel="ATE mean [m]", title=title)
    ax.legend(fontsize=8)
    return _save(fig, path)
