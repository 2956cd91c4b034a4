"""The figures of the HTML report (:mod:`slamlens.eval.report_html`) as PNG bytes: top-view trajectories of
every run with the ground truth, translation error over time, NEES over time with its 95 % band, and
per-frame timing histograms. Each takes a list of :class:`RunSummary` (matplotlib's object API, no display)."""

import io

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from PIL import Image

GROUND_TRUTH = "ground truth"
BAND = "95 % band (one run)"
# More lines than this in a legend cover the plot (compare and reproduce pages hold 25 or 100 runs); the page's
# table lists every run.
LEGEND_RUNS = 8


def png_bytes(fig):
    """The figure as a PNG of 256 colours at most: a plot of lines and text shows no difference, and the file is
    a third of the RGBA one's size (a page embeds four; compare and reproduce write one per table row)."""
    rendered = io.BytesIO()
    fig.savefig(rendered, format="png", dpi=100)
    image = Image.open(rendered).convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", optimize=True)
    return buffer.getvalue()


def legend(ax, loc):
    """The axes' legend with the ground truth, the band and the first LEGEND_RUNS runs, and a count of the rest."""
    entries = list(zip(*ax.get_legend_handles_labels()))
    fixed = [e for e in entries if e[1] in (GROUND_TRUTH, BAND)]
    runs = [e for e in entries if e[1] not in (GROUND_TRUTH, BAND)]
    if len(runs) > LEGEND_RUNS:
        more = len(runs) - LEGEND_RUNS
        runs = runs[:LEGEND_RUNS] + [(Line2D([], [], linestyle="none"), f"and {more} more runs (the table lists all)")]
    handles, labels = zip(*(fixed + runs)) if fixed or runs else ((), ())
    ax.legend(handles, labels, loc=loc, fontsize="small")


def trajectories_figure(runs):
    """Top view (x, y) of each run's aligned estimate, and of the ground truth of the first run that has one."""
    fig = Figure(figsize=(7, 6), layout="constrained")
    ax = fig.subplots()
    reference = next((r.ate for r in runs if r.ate is not None), None)
    if reference is not None:
        ax.plot(reference.ref.p[:, 0], reference.ref.p[:, 1], "k-", lw=2, label=GROUND_TRUTH)
    for r in runs:
        p = r.ate.est_aligned.p if r.ate is not None else r.trajectory.p
        label = f"{r.label} ({r.ate.alignment.method} aligned)" if r.ate is not None else f"{r.label} (not aligned)"
        ax.plot(p[:, 0], p[:, 1], "-", label=label)
    ax.set(xlabel="x [m]", ylabel="y [m]", aspect="equal", title="trajectories (top view)")
    legend(ax, "best")
    return png_bytes(fig)


def error_figure(runs):
    """Translation error against ground truth over time, one line per run with ground truth."""
    fig = Figure(figsize=(9, 3.5), layout="constrained")
    ax = fig.subplots()
    for r in runs:
        if r.ate is not None:
            t = r.ate.errors.t - r.ate.errors.t[0]
            ax.plot(t, r.ate.errors.translation_m, "-", label=f"{r.label}: RMSE {r.ate.translation_rmse_m:.3f} m")
    ax.set(xlabel="t [s]", ylabel="translation error [m]", title="absolute trajectory error over time")
    legend(ax, "upper left")
    return png_bytes(fig)


def nees_figure(runs):
    """Position and orientation NEES per frame of each run with covariances and full ground truth, with the
    single-run 95 % chi-square band (P2 eq. 26 with one run)."""
    fig = Figure(figsize=(9, 6), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    for ax, name in zip(axes, ("position", "orientation")):
        band = None
        for r in runs:
            if r.nees is not None:
                ax.semilogy(r.nees.t, r.nees.nees[name], "-", label=r.label)
                band = r.nees.band[name]
        if band is not None:
            ax.axhspan(*band, color="g", alpha=0.2, label=BAND)
            # A run that starts at the ground truth has a first NEES near 0 (1e-20 and less), which would stretch
            # the log axis over decades of nothing: it starts two decades below the band.
            ax.set_ylim(bottom=max(ax.get_ylim()[0], band[0] / 100))
        ax.set(ylabel=f"{name} NEES")
        legend(ax, "upper left")
    axes[-1].set(xlabel="t [s]")
    return png_bytes(fig)


def timing_figure(runs):
    """Histogram of the per-frame processing time (ms) of each run."""
    fig = Figure(figsize=(9, 3.5), layout="constrained")
    ax = fig.subplots()
    all_ms = np.concatenate([r.frame_ms for r in runs if r.frame_ms.size] or [np.zeros(1)])
    bins = np.linspace(0.0, max(float(np.percentile(all_ms, 99.5)), 1e-3), 50)
    for r in runs:
        if r.frame_ms.size:
            ax.hist(np.clip(r.frame_ms, 0, bins[-1]), bins=bins, histtype="step", lw=1.5,
                    label=f"{r.label}: median {np.median(r.frame_ms):.2f} ms")  # fmt: skip
    ax.set(xlabel="time per frame [ms] (last bin: everything above)", ylabel="frames", title="timing")
    legend(ax, "upper right")
    return png_bytes(fig)


FIGURES = {"trajectories": trajectories_figure, "error": error_figure, "nees": nees_figure, "timing": timing_figure}
