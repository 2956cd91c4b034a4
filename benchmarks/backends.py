"""Back-end benchmark: run back ends on the same measurement stream and print one table of
per-frame back-end time (median, p90, total), GTSAM's ``update()`` time apart from the adapter's factor
building, and ATE beside it, with ratios against a reference back end.

    python benchmarks/backends.py --stream DIR [--backends a,b,...] [--reference NAME] [--out DIR] [--json FILE]
    python benchmarks/backends.py --torus 30          # simulate a 30 s P2 torus stream first (seed 0)

Back ends are pluggable: ``BACKENDS`` maps a name to a run function with ``run_peer``'s signature
``fn(name, stream_dir, out_dir, settings) -> object with .ok/.message`` that writes a run folder
(``slamlens.io.run_output``) whose timing.json has ``per_frame_seconds`` and, where the back end has them,
``update_seconds`` / ``adapter_seconds``. slamlens' own presets join with ``register_backend("fls", fn)`` once
the engine lands. Speed is reported as ratios measured in the same run (DESIGN.md Sec. 5), never asserted.
"""

import argparse
import json
import sys
import tempfile
from pathlib import Path

from bench_common import add_stream_source, stream_source, time_stats  # first: pins numpy's BLAS to one thread

from slamlens.eval import absolute_trajectory_error
from slamlens.io.run_output import read_run_output
from slamlens.eval.inputs import load_reference
from slamlens.peers import PEER_NAMES, run_peer

BACKENDS = {name: run_peer for name in PEER_NAMES}


def _smart(peer):
    """The peer with smart-factor landmarks (slamlens.peers.smart)."""

    def run(name, stream_dir, out_dir, settings):
        return run_peer(peer, stream_dir, out_dir, {**(settings or {}), "landmarks": "smart"})

    return run


BACKENDS.update({f"{peer}-smart": _smart(peer) for peer in ("gtsam-isam2", "gtsam-inc-fls")})


def _slamlens_preset(name, stream_dir, out_dir, settings=None):
    """One of slamlens' presets through the same run-folder interface. Settings the presets know are applied as
    --set overrides; the peers' own (lag_s, covariance, ...) are ignored. The engine always computes the newest
    state's covariance, so compare with the peers run with --covariance."""
    from slamlens.estimators.presets import schema
    from slamlens.estimators.runner import run_stream

    known = {row["name"] for row in schema()}
    overrides = [f"{k}={v}" for k, v in (settings or {}).items() if k in known]
    return run_stream(stream_dir, out_dir, name, overrides, progress=False)


BACKENDS.update({name: _slamlens_preset for name in ("msckf", "okvis", "swf", "fls", "ri-fls")})
# timing.json keys -> table parts. For the peers, "estimate" is reading the new state back, which includes
# iSAM2's deferred back-substitution (ISAM2 solves for the delta lazily, on the first estimate query).
PARTS = (("per_frame_seconds", "per_frame"), ("update_seconds", "update"), ("estimate_seconds", "estimate"),
         ("adapter_seconds", "adapter"))  # fmt: skip


def register_backend(name, run):
    """Add a back end: ``run(name, stream_dir, out_dir, settings)`` writing a run folder."""
    BACKENDS[name] = run


def measure(name, stream_dir, out_dir, settings=None, align="posyaw"):
    """Run back end ``name`` and summarize its run folder: timing statistics and ATE (``align`` as in evaluate)."""
    result = BACKENDS[name](name, stream_dir, out_dir, settings)
    run = read_run_output(out_dir)
    row = {"backend": name, "status": run.info["status"], "message": run.info.get("message", ""),
           "frames": len(run.states) if run.states is not None else 0}  # fmt: skip
    for key, label in PARTS:
        row[label] = time_stats(run.timing.get(key))
    row["ate_m"] = row["ate_deg"] = None
    if run.states is not None and getattr(result, "ok", True):
        ate = absolute_trajectory_error(load_reference(None, out_dir), run.trajectory, align_method=align)
        row["ate_m"], row["ate_deg"] = ate.translation_rmse_m, ate.rotation_rmse_deg
    return row


def _ratio(value, ref):
    return value / ref if value is not None and ref not in (None, 0) else None


def add_ratios(rows, reference):
    """Each row's total back-end time, update time and ATE divided by the reference row's."""
    ref = next((r for r in rows if r["backend"] == reference), None)
    if ref is None:
        raise ValueError(f"reference back end '{reference}' is not among {', '.join(r['backend'] for r in rows)}")
    for row in rows:
        total = lambda r, part: r[part]["total_s"] if r[part] else None  # noqa: E731
        row["ratio_backend"] = _ratio(total(row, "per_frame"), total(ref, "per_frame"))
        row["ratio_update"] = _ratio(total(row, "update"), total(ref, "update"))
        row["ratio_ate"] = _ratio(row["ate_m"], ref["ate_m"])
    return rows


def _cell(value, fmt):
    return "-" if value is None else format(value, fmt)


def format_table(rows, reference):
    """One Markdown table (a row per back end)."""
    columns = [  # (header, row -> value, format)
        ("back end", lambda r: r["backend"], "s"), ("status", lambda r: r["status"], "s"),
        ("frames", lambda r: r["frames"], "d"),
    ]  # fmt: skip
    for part, label in (("per_frame", "back end"), ("update", "update()"), ("estimate", "estimate"),
                        ("adapter", "adapter")):  # fmt: skip
        for key, unit, fmt in (("median_ms", "median [ms]", ".2f"), ("p90_ms", "p90 [ms]", ".2f"),
                               ("total_s", "total [s]", ".3f")):  # fmt: skip
            if part != "per_frame" and key == "p90_ms":
                continue
            columns.append((f"{label} {unit}", lambda r, p=part, k=key: r[p][k] if r[p] else None, fmt))
    columns += [("ATE [m]", lambda r: r["ate_m"], ".4f"), ("ATE [deg]", lambda r: r["ate_deg"], ".3f"),
                (f"time / {reference}", lambda r: r["ratio_backend"], ".2f"),
                (f"update() / {reference}", lambda r: r["ratio_update"], ".2f"),
                (f"ATE / {reference}", lambda r: r["ratio_ate"], ".2f")]  # fmt: skip
    lines = ["| " + " | ".join(h for h, _, _ in columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_cell(get(r), fmt) for _, get, fmt in columns) + " |" for r in rows]
    return "\n".join(lines)


def benchmark(stream_dir, names, out_root, reference=None, settings=None, align="posyaw"):
    """Rows (with ratios against ``reference``, default the first name) for back ends ``names``."""
    unknown = [n for n in names if n not in BACKENDS]
    if unknown:
        raise ValueError(f"unknown back end(s) {', '.join(unknown)}; registered: {', '.join(BACKENDS)}")
    rows = [measure(n, stream_dir, Path(out_root) / n, settings, align) for n in names]
    return add_ratios(rows, reference or names[0])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_stream_source(parser)
    parser.add_argument("--backends", default=",".join(BACKENDS), help="comma-separated names (default: all)")
    parser.add_argument("--reference", help="back end the ratios are taken against (default: the first)")
    parser.add_argument("--align", default="posyaw", help="ATE alignment: se3, sim3, posyaw, none (default posyaw)")
    parser.add_argument("--covariance", action="store_true", help="also compute per-frame covariances (peers)")
    parser.add_argument("--out", type=Path, help="keep the run folders here (default: a temporary folder)")
    parser.add_argument("--json", type=Path, help="also write the rows as JSON")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.backends.split(",") if n.strip()]
    with tempfile.TemporaryDirectory(prefix="slamlens-bench-") as tmp:
        out = args.out or Path(tmp)
        stream, what = stream_source(args, out)
        rows = benchmark(stream, names, out, args.reference, {"covariance": bool(args.covariance)}, args.align)
        print(f"stream: {what}; per-frame back-end time = adapter + update() + estimate (reading the new state); "
              f"ATE aligned {args.align}")
        print(format_table(rows, args.reference or names[0]))
        for r in rows:
            if r["status"] != "ok":
                print(f"{r['backend']}: {r['message']}", file=sys.stderr)
        if args.json:
            args.json.write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
