"""Running an experiment's specs on the backend the options name: streams first, then the estimators.

A run that crashes (an exception, not an estimator failure) is reported and counted as failed in the tables;
having no ``done`` marker, it is tried again by the next invocation.
"""

import sys
from pathlib import Path

from slamlens.experiments.estimators import run_estimator, run_is_current
from slamlens.experiments.runner import failed, run_all
from slamlens.experiments.streams import make_stream
from slamlens.io.run_output import COMPLETED

STREAMS_DIR = "streams"
RUNS_DIR = "runs"


class Session:
    """run_all with the options' backend. For ``dask`` without a scheduler address, a LocalCluster of ``jobs``
    workers lives as long as the session (a user with a cluster passes its address instead)."""

    def __init__(self, options):
        self.options = options
        self.cluster = self.client = None

    def __enter__(self):
        o = self.options
        if o.backend == "dask" and o.scheduler is None:
            from dask.distributed import Client, LocalCluster

            self.cluster = LocalCluster(n_workers=o.jobs or 2, threads_per_worker=1, processes=True,
                                        dashboard_address=None)  # fmt: skip
            self.client = Client(self.cluster)
        return self

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()
            self.cluster.close()

    def _run(self, specs, run_fn, folder, is_current=None):
        o = self.options
        records = run_all(specs, run_fn, Path(o.out) / folder, backend=o.backend, jobs=o.jobs, client=self.client,
                          scheduler=o.scheduler, progress=o.progress, is_current=is_current)  # fmt: skip
        for record in failed(records):
            print(f"run crashed (counted as failed; see {record.run_dir / 'error.txt'}): "
                  f"{record.error.strip().splitlines()[-1]}", file=sys.stderr)  # fmt: skip
        return records

    def streams(self, specs):
        """Simulate (or find cached) every stream; returns their folders, in spec order. A stream that could
        not be made is an error: nothing can run on it."""
        records = self._run(specs, make_stream, STREAMS_DIR)
        if failed(records):
            raise RuntimeError(f"{len(failed(records))} stream(s) could not be simulated: "
                               f"{failed(records)[0].error.strip().splitlines()[-1]}")  # fmt: skip
        return [r.run_dir.resolve() for r in records]

    def runs(self, specs):
        """Run (or find cached) every estimator spec; returns the RunRecords, in spec order."""
        return self._run(specs, run_estimator, RUNS_DIR, is_current=run_is_current)


def run_ok(record):
    """Whether a run finished and its estimator did not fail (a degraded run completed: it counts, as P1/P2
    count every run that did not fail)."""
    return record.status != "error" and (record.result or {}).get("status") in COMPLETED
