"""How much of one run's RMSE on OpenVINS's stream is its noise realization: runs on perturbed copies (issue 19).

OpenVINS's seed-5 stream is a single draw of the measurement noise, and OpenVINS's 0.0285 m on it is its best of
four seeds (0.040-0.049 m on the others). A difference between two estimators on it is only evidence if it is
larger than what a change of realization does. The copies here change the realization without changing the
information in expectation, or remove a known amount of it:

- ``jitter:S`` adds Gaussian noise of S px to every pixel (S=0.3: 1.044 px in all, 4 % less information; the
  realization is what changes);
- ``drop-rows:F`` removes each observation row (a landmark in a frame, both pixels) with probability F (a gap
  ends a track, so the tracks also get shorter);
- ``drop-right:K`` removes K random right-camera pixels per frame (K=5 removes about 8,500: as many as the
  right-camera-only views OpenVINS had and the stream lacks, so the loss estimates their worth).

Each copy is made ``--seeds`` times (seed 1, 2, ...); every run of ``--runs`` runs on each, scored like
benchmarks/openvins_stream.py (position RMSE after posyaw alignment, whole-run NEES). The table has one row per
run and copy, and a mean and standard deviation per run over the copies of each kind.

Run: .venv/bin/python benchmarks/openvins_perturbed.py --out results/benchmarks/openvins_perturbed
     [--runs fej-msckf "full:fej-msckf:clones=full"] [--copies jitter:0.3 drop-rows:0.02 drop-right:5] [--seeds 3]
"""

import shlex
import shutil
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

from bench_common import cell, script_parser, write_table  # first: BLAS
from openvins_stream import default_data, our_row, parse_run  # noqa: E402

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from slamlens.estimators.presets import PRESETS  # noqa: E402
from slamlens.sim.faults import read_stream_data, write_stream_data  # noqa: E402
from slamlens.io.tum import read_tum  # noqa: E402

HEADER = ["run", "stream", "RMSE pos [m]", "RMSE rot [deg]", "NEES pos", "NEES ori", "NEES pose", "NEES in band"]
DEFAULT_COPIES = ("jitter:0.3", "drop-rows:0.02", "drop-right:5")


def parse_copy(text):
    """``jitter:S`` (S >= 0), ``drop-rows:F`` (0 <= F < 1) or ``drop-right:K`` (K >= 0) -> (kind, amount)."""
    kind, _, amount = text.partition(":")
    try:
        value = int(amount) if kind == "drop-right" else float(amount)
    except ValueError:
        value = None
    if kind == "jitter" and value is not None and 0.0 <= value < 1e3:
        return kind, value
    if kind == "drop-rows" and value is not None and 0.0 <= value < 1.0:
        return kind, value
    if kind == "drop-right" and value is not None and value >= 0:
        return kind, value
    raise ValueError(f"copy {text!r}: expected 'jitter:S' with S >= 0, 'drop-rows:F' with 0 <= F < 1 or "
                     "'drop-right:K' with K >= 0")


def perturbed_pixels(uv, kind, amount, rng):
    """One frame's (N, C, 2) pixels with the copy's perturbation; returns (kept rows mask, pixels)."""
    uv = uv.copy()
    if kind == "jitter":
        return np.ones(uv.shape[0], bool), uv + rng.normal(0.0, amount, uv.shape)  # NaN stays NaN
    if kind == "drop-rows":
        return rng.random(uv.shape[0]) >= amount, uv
    right = np.flatnonzero(np.isfinite(uv[:, 1, 0]) & np.isfinite(uv[:, 0, 0]))
    uv[rng.choice(right, size=min(amount, right.size), replace=False), 1] = np.nan
    return np.ones(uv.shape[0], bool), uv


def write_copy(source, out, kind, amount, seed):
    """``source`` with its observations perturbed, as the stream ``out`` (sim.faults' reader and writer: the
    calibration, prior, landmarks and ground truth of ``source``)."""
    data = read_stream_data(source)
    rng = np.random.default_rng(seed)
    observations = []
    for ids, left, right in data.observations:
        keep, uv = perturbed_pixels(np.stack([left, right], axis=1), kind, amount, rng)
        observations.append((ids[keep], uv[keep, 0], uv[keep, 1]))
    write_stream_data(source, out, replace(data, observations=observations), f"{kind}:{amount} seed {seed}")


def summary_rows(rows, copies, runs):
    """Per run and kind of copy: mean and standard deviation of the RMSE over its seeds."""
    out = []
    for label, _, _ in runs:
        for copy in copies:
            values = [r["rmse_m"] for r in rows if r["label"] == label and r["copy"] == copy and r["rmse_m"]]
            if values:
                out.append([label, f"{copy}: mean ± std of {len(values)}",
                            f"{np.mean(values):.4f} ± {np.std(values, ddof=1) if len(values) > 1 else 0:.4f}",
                            None, None, None, None, None])  # fmt: skip
    return out


def main(argv=None):
    parser = script_parser(__doc__, "folder for openvins_perturbed.md and .csv")
    parser.add_argument("--data", type=Path, help="the OpenVINS folder (default: the shared "
                        "openvins_sim/udel_gore_seed5)")  # fmt: skip
    parser.add_argument("--runs", nargs="+", default=["fej-msckf"], help="runs: 'preset' or "
                        "'label:preset:key=value,...'")  # fmt: skip
    parser.add_argument("--copies", nargs="+", default=list(DEFAULT_COPIES), help="'jitter:S', 'drop-rows:F' or "
                        "'drop-right:K'")  # fmt: skip
    parser.add_argument("--seeds", type=int, default=3, help="copies of each kind (seeds 1..N)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    try:
        copies = [(text, *parse_copy(text)) for text in args.copies]
    except ValueError as exc:
        parser.error(str(exc))
    runs = [parse_run(r) for r in args.runs]
    for _, preset, _ in runs:
        if preset not in PRESETS:
            parser.error(f"unknown preset {preset!r}: expected one of {', '.join(PRESETS)}")
    if args.seeds < 1:
        parser.error("--seeds must be at least 1")
    source = (args.data or default_data()) / "stream"
    reference = read_tum(source / "groundtruth.txt")
    rows = []
    with tempfile.TemporaryDirectory(prefix="slamlens-openvins-perturbed-") as work:
        work = Path(work)
        jobs = [(None, None, None, 0)] + [(text, kind, amount, seed) for text, kind, amount in copies
                                          for seed in range(1, args.seeds + 1)]  # fmt: skip
        for text, kind, amount, seed in tqdm(jobs, desc="streams", unit="stream", disable=args.quiet):
            name = "original" if text is None else f"{text} seed {seed}"
            stream_dir = source
            if text is not None:
                stream_dir = work / name.replace(" ", "_").replace(":", "_")
                write_copy(source, stream_dir, kind, amount, seed)
            for label, preset, overrides in runs:
                row = our_row(label, preset, overrides, stream_dir, work / "runs" / f"{name}_{label}".replace(" ", "_"),
                              reference, False)  # fmt: skip
                row.update(copy=text or "original", stream=name)
                rows.append(row)
            if text is not None:
                shutil.rmtree(stream_dir)
    table = [[r["label"], r["stream"], cell(r["rmse_m"], 4), cell(r["rmse_deg"], 3), *[cell(v, 2) for v in r["nees"]],
              r["in_band"]] for r in rows]  # fmt: skip
    table += summary_rows(rows, [c[0] for c in copies], runs)
    command = "benchmarks/openvins_perturbed.py " + shlex.join(sys.argv[1:] if argv is None else argv)
    comments = ["Runs on perturbed copies of OpenVINS's seed-5 stream: RMSE after posyaw alignment, whole-run NEES "
                "(95 % band of one run: 3 dof [0.216, 9.35], 6 dof [1.24, 14.45]).",
                f"Command: {command}"]  # fmt: skip
    print(write_table(args.out, "openvins_perturbed", HEADER, table, comments))
    return 0


if __name__ == "__main__":
    sys.exit(main())
