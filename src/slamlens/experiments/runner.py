"""Execute run specs in parallel with caching: the infrastructure of ``slamlens reproduce``.

``run_fn(spec, run_dir)`` does one run and writes its outputs into ``run_dir`` (e.g. with
``slamlens.io.run_output.write_run_output``); whatever it returns (JSON-serializable) is kept in the ``done`` marker.
The marker is written last, atomically, holding the spec's key (and the git commit that ran it): a folder with
a matching ``done`` is a finished run and is not run again, so an interrupted reproduction resumes where it
stopped. A folder without it (an interrupted or crashed run) is emptied and run again, and so is a finished one
that ``is_current`` (optional) rejects: the spec names an estimator, and what that name resolves to can change
with the code.

Backends: ``"serial"`` (in this process), ``"processes"`` (a ``concurrent.futures`` pool over the local cores,
spawned workers) or ``"dask"`` (``dask.distributed``: pass ``client=`` an existing ``Client``, or ``scheduler=``
the address of a running cluster). ``run_fn`` must be importable (a module-level function) for the last two.
An exception in ``run_fn`` is a crash, not a result: it is recorded with its traceback, the other runs go on,
and the failed runs are listed in the returned records (an estimator that diverges should instead finish and
write ``status: failed`` in its run.json).
"""

import ctypes
import json
import shutil
import signal
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

from tqdm import tqdm

from slamlens.experiments.run_spec import RunSpec
from slamlens.io.atomic import atomic_write
from slamlens.version import git_commit

DONE_FILE = "done"
SPEC_FILE = "spec.json"
ERROR_FILE = "error.txt"
BACKENDS = ("serial", "processes", "dask")


@dataclass
class RunRecord:
    spec: RunSpec
    run_dir: Path
    status: str  # "done" (ran now), "cached" (finished earlier) or "error"
    result: object = None
    seconds: float = 0.0
    error: str = ""
    commit: str | None = None  # the git commit that made the run (None: not recorded, or not run from a checkout)


def read_done(run_dir, spec):
    """The ``done`` marker of ``run_dir`` if it exists and belongs to ``spec``, else None."""
    path = Path(run_dir) / DONE_FILE
    try:
        marker = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return marker if isinstance(marker, dict) and marker.get("key") == spec.key() else None


def execute(spec, run_fn, run_dir):
    """Run one spec into ``run_dir`` (emptied first) and write its ``done`` marker; returns a RunRecord.

    Runs wherever the backend puts it (this process, a pool worker, a Dask worker); never raises.
    """
    run_dir = Path(run_dir)
    start = time.perf_counter()
    try:
        if run_dir.exists():
            shutil.rmtree(run_dir)
        run_dir.mkdir(parents=True)
        with atomic_write(run_dir / SPEC_FILE) as f:
            json.dump(spec.to_dict(), f, indent=2)
        result = run_fn(spec, run_dir)
        seconds = time.perf_counter() - start
        marker = {"key": spec.key(), "seconds": seconds, "result": result, "git": git_commit()}
        with atomic_write(run_dir / DONE_FILE) as f:
            json.dump(marker, f, indent=2)
        return _record_of(spec, run_dir, "done", marker)
    except Exception:  # a crashed run is reported, and the reproduction goes on with the others
        message = traceback.format_exc()
        try:
            (run_dir / ERROR_FILE).write_text(message)
        except OSError:
            pass
        return RunRecord(spec, run_dir, "error", None, time.perf_counter() - start, message)


def _record_of(spec, run_dir, status, marker):
    """The RunRecord of a finished run from its ``done`` marker (just written, or found in the cache)."""
    return RunRecord(spec, run_dir, status, marker.get("result"), marker.get("seconds", 0.0), commit=marker.get("git"))


def _execute_packed(args):
    return execute(*args)


def run_all(specs, run_fn, out_dir, backend="processes", jobs=None, client=None, scheduler=None, progress=True,
            is_current=None):
    """Execute every spec not finished yet under ``out_dir``; returns one RunRecord per spec, in spec order.

    ``is_current(spec, run_dir)``: whether a finished run still stands for its spec (else it is run again)."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend '{backend}': expected one of {', '.join(BACKENDS)}")
    specs = list(specs)
    keys = [s.key() for s in specs]
    if len(set(keys)) != len(keys):
        raise ValueError("two run specs are identical; give them different seeds or settings")
    out_dir = Path(out_dir)
    records = [None] * len(specs)
    pending, stale = [], 0
    for k, spec in enumerate(specs):
        run_dir = out_dir / spec.folder()
        marker = read_done(run_dir, spec)
        current = marker is not None and (is_current is None or is_current(spec, run_dir))
        stale += marker is not None and not current
        if current:
            records[k] = _record_of(spec, run_dir, "cached", marker)
        else:
            pending.append((k, (spec, run_fn, run_dir)))
    bar = tqdm(total=len(specs), initial=len(specs) - len(pending), desc="runs", unit="run", disable=not progress)
    with bar:
        if stale:
            bar.write(f"{stale} finished run(s) under {out_dir} were made with other settings than their "
                      "estimator has now: running them again")
        for k, record in _dispatch(pending, backend, jobs, client, scheduler):
            records[k] = record
            bar.update(1)
            if record.status == "error":
                bar.write(f"run {record.run_dir} crashed: {record.error.strip().splitlines()[-1]}")
    return records


def _dispatch(pending, backend, jobs, client, scheduler):
    """Yield (index, RunRecord) as runs finish, on the chosen backend."""
    if not pending:
        return
    if backend == "serial" or (backend == "processes" and jobs == 1):
        for k, args in pending:
            yield k, execute(*args)
    elif backend == "processes":
        # Spawned workers: no state (threads, open files) is inherited from the parent.
        pool = ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn"), initializer=_worker_setup)
        try:
            futures = {pool.submit(_execute_packed, args): k for k, args in pending}
            for future in as_completed(futures):
                yield futures[future], future.result()
        except BaseException:
            # Interrupted (Ctrl-C, SIGTERM) or a worker lost: stop the workers now rather than wait for their runs.
            _stop_workers(pool)
            raise
        pool.shutdown()
    else:
        yield from _dispatch_dask(pending, client, scheduler)


def _worker_setup():
    """In each pool worker: die with the parent (Linux PR_SET_PDEATHSIG), so a killed reproduction leaves no
    worker blocked on its result pipe; leave Ctrl-C to the parent, which stops the workers itself."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


def _stop_workers(pool):
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=5)


def _dispatch_dask(pending, client, scheduler):
    from dask.distributed import Client, as_completed as dask_as_completed

    own_client = client is None
    if own_client:
        if scheduler is None:
            raise ValueError("the dask backend needs client= (a dask.distributed.Client) or scheduler= (an address)")
        client = Client(scheduler)
    try:
        futures = {}
        for k, (spec, run_fn, run_dir) in pending:
            future = client.submit(execute, spec, run_fn, str(run_dir), key=f"slamlens-run-{spec.key()}", pure=False)
            futures[future] = k
        for future in dask_as_completed(list(futures)):
            yield futures[future], future.result()
    finally:
        if own_client:
            client.close()


def failed(records):
    """The records of runs that crashed."""
    return [r for r in records if r.status == "error"]
