"""P2's peer anomaly (issue 21): GTSAM's Inc. FLS and Batch FLS on table2's streams with the GTSAM this interpreter
imports, so that two GTSAM versions run on the same streams: P2 Table 2 reports them grossly inconsistent
(position NEES 644 / 694), GTSAM 4.3 here is not (results/table2).

The streams are table2's (300 s torus, 40 landmarks per frame, seeds 0..N-1, the same specs as
``slamlens reproduce table2``), made once under ``--out``/streams; the runs go to ``--out``/runs-gtsam<version>, so
two versions never share a cached run. ``--set key=value`` passes peer settings (PeerSettings), e.g. to probe a
setting of the peer rather than its version; they name the run folder too. Prints and writes
``--out``/gtsam<version>[-<settings>].json: NEES position / orientation / pose over the last 10 s and RMSE, per peer,
and the same NEES with GTSAM's Pose3 marginal taken as if it were world-frame (``as_world``: the body-frame
(omega, rho) blocks not rotated by R_WB, an evaluation slip that P2's numbers could come from).

Run with GTSAM 4.3 (the project's venv) and 4.2 (a separate venv, ``pip install gtsam==4.2``; its site-packages put
first on the path, the rest from the project's venv):
    .venv/bin/python benchmarks/peer_gtsam_version.py --out /tmp/peer42 --runs 4
    PYTHONPATH=/work/venv-gtsam42/lib/python3.11/site-packages .venv/bin/python benchmarks/peer_gtsam_version.py \
        --out /tmp/peer42 --runs 4
"""

import argparse
import importlib.metadata
import json
import re
from pathlib import Path

from dataclasses import replace

import numpy as np

from slamlens.eval import monte_carlo, monte_carlo_from_dirs
from slamlens.io.run_output import read_run_output
from slamlens.eval.monte_carlo import run_errors
from slamlens.lie import quat_to_rot
from slamlens.peers.covariance import covariance_to_gtsam, covariance_to_slamlens
from slamlens.experiments.estimators import peer, run_estimator
from slamlens.experiments.runner import failed, run_all
from slamlens.experiments.streams import make_stream, torus_spec
from slamlens.experiments.table2 import FULL, LAST_SECONDS, PEER_COVARIANCE_EVERY
from slamlens.settings_overrides import parse_overrides
from slamlens.peers import PeerSettings

PEERS = {"Inc. FLS": "gtsam-inc-fls", "Batch FLS": "gtsam-batch-fls"}


def body_frame_as_world(run_dir):
    """RunErrors of a peer run with GTSAM's own marginal (Pose3 tangent (omega, rho) in the body frame) put in
    slamlens' order without the rotation to the world frame: what an evaluation that forgot GTSAM's right
    perturbation of the pose sees."""
    errors = run_errors(run_dir)
    states = read_run_output(run_dir).states
    attitudes = states.q_wxyz[np.searchsorted(states.t_ns, errors.t_ns)]
    wrong = [covariance_to_slamlens(covariance_to_gtsam(P, quat_to_rot(q)), np.eye(3))
             for P, q in zip(errors.covariance, attitudes)]  # fmt: skip
    return replace(errors, covariance=np.array(wrong))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--runs", type=int, default=4)
    ap.add_argument("--duration", type=float, default=FULL["duration"])
    ap.add_argument("--peers", default=",".join(PEERS), help="labels: " + ", ".join(PEERS))
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--jobs", type=int, default=1)
    args = ap.parse_args()
    version = importlib.metadata.version("gtsam")
    settings = parse_overrides(PeerSettings, args.overrides)
    stream_specs = [torus_spec(seed, duration=args.duration, target_per_frame=FULL["landmarks"])
                    for seed in range(args.runs)]  # fmt: skip
    streams = run_all(stream_specs, make_stream, args.out / "streams", jobs=args.jobs)
    if failed(streams):
        raise SystemExit(f"stream failed: {failed(streams)[0].error}")
    tag = f"gtsam{version}" + ("-" + re.sub(r"[^A-Za-z0-9.=_-]+", "_", "-".join(args.overrides)) if args.overrides
                               else "")  # fmt: skip
    report = {"gtsam": version, "settings": settings, "runs": args.runs, "duration_s": args.duration}
    for label in args.peers.split(","):
        entry = peer(label, PEERS[label], covariance_every=PEER_COVARIANCE_EVERY, **settings)
        specs = [entry.spec(r.run_dir.resolve(), s.seed) for r, s in zip(streams, stream_specs)]
        records = run_all(specs, run_estimator, args.out / f"runs-{tag}", jobs=args.jobs)
        dirs = [r.run_dir for r in records if r.status != "error"]
        try:
            s = monte_carlo_from_dirs(dirs).summary(LAST_SECONDS)
        except ValueError as exc:
            report[label] = {"error": str(exc)}
            print(f"{label} (GTSAM {version}): {exc}")
            continue
        report[label] = {k: s[k] for k in ("successful", "nees_position", "nees_orientation", "nees_pose",
                                           "rmse_position", "rmse_orientation")}  # fmt: skip
        ok = [d for d in dirs if str(d) not in {str(x) for x, _ in monte_carlo_from_dirs(dirs).excluded}]
        w = monte_carlo([body_frame_as_world(d) for d in ok]).summary(LAST_SECONDS)
        report[label]["as_world"] = {k: w[k] for k in ("nees_position", "nees_orientation", "nees_pose")}
        print(f"  with the body-frame Pose3 marginal taken as world-frame: NEES {w['nees_position']:.1f} / "
              f"{w['nees_orientation']:.1f} / {w['nees_pose']:.1f}")
        print(f"{label} (GTSAM {version}, {s['successful']}/{args.runs}): NEES {s['nees_position']:.2f} / "
              f"{s['nees_orientation']:.2f} / {s['nees_pose']:.2f}, RMSE {s['rmse_position']:.3f} m / "
              f"{s['rmse_orientation']:.2f} deg")  # fmt: skip
    (args.out / f"{tag}.json").write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
