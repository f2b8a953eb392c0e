"""Run a study on all local cores or on a Dask cluster, through one code path, resumably.

The parent expands the study into runs, skips those already in the store, and hands chunks of
runs to an executor: a local process pool (``--workers N``, default all cores) or a Dask
``distributed`` cluster (``--scheduler tcp://HOST:PORT``), both as ``concurrent.futures``
executors. Each chunk comes back as rows that are committed to the SQLite store at once, so
an interrupted study carries on where it stopped, and every run depends only on its own seed:
the results do not depend on the number of workers or on interruptions.

One run at a time holds a results folder (an exclusive lock, :mod:`spacerobot.studies._files`).
Local workers are capped at the number of runs to do and at :data:`WORKERS_PER_CORE` times the
cores, and exit within about a second of their parent's death (``kill -9`` included): on Linux
by a parent-death signal, elsewhere by a thread that watches the parent's process id.
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from spacerobot.config import (
    InputError,
    resolve,
    scenario_file_from_dict,
    scenario_from_dict,
    scenario_to_dict,
)
from spacerobot.folders import adopt, open_workspace
from spacerobot.studies._files import folder_lock, write_atomic
from spacerobot.studies.spec import RunSpec, expand, load_study, scenario_dict_of, study_hash
from spacerobot.studies.store import ResultStore, StoreError

__all__ = [
    "WORKERS_PER_CORE",
    "chunk_size",
    "results_frame",
    "run_chunk",
    "run_study",
    "worker_count",
]

#: Local workers are capped at this many per core (and at the number of runs to do).
WORKERS_PER_CORE = 4
_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def simulate_dict(d: dict[str, Any]) -> tuple[str, str, dict[str, Any], dict[str, Any]]:
    """Validate, run and describe one scenario mapping, planar or ``kind = "spatial"``.

    Returns
    -------
    (status, message, metrics, resolved scenario mapping)

    Raises
    ------
    InputError
        For an invalid mapping.
    """
    from spacerobot.simulation.runner import simulate

    spec = scenario_file_from_dict(d)
    scenario = resolve(spec)
    result = simulate(scenario)
    return result.status, result.message, result.metrics, scenario_to_dict(spec, scenario)


def run_chunk(
    base: dict[str, Any], runs: Sequence[dict[str, Any]], threads: int | None = 1
) -> list[dict[str, Any]]:
    """Simulate a chunk of runs (executed in a worker); returns one row per run, in order.

    The chunk's valid runs go through :func:`~spacerobot.simulation.runner.simulate_batch`
    together (planar runs of one structure advance in lockstep on the vector lanes; the
    results are those of ``simulate``, bit for bit). A run that fails (singularity, NaN,
    divergence, torque limit) is a row with its status; an invalid run is a row with status
    "invalid": nothing here raises for one bad run. A run's ``elapsed`` is its own validation
    and description time plus its share of the batch's simulation time. ``threads``: those of
    ``simulate_batch`` (1 in a pool's worker, None for numba's count in the parent).
    """
    from threadpoolctl import threadpool_limits

    from spacerobot.simulation.runner import simulate_batch

    rows: list[dict[str, Any] | None] = [None] * len(runs)
    valid = []  # (position, run, scenario, spec, seconds so far)
    for pos, raw in enumerate(runs):
        run = RunSpec.model_validate(raw)
        t0 = time.perf_counter()
        d = scenario_dict_of(base, run)
        try:
            spec = scenario_file_from_dict(d)
            scenario = resolve(spec)
        except InputError as exc:
            rows[pos] = _row(run, d, "invalid", str(exc), {}, time.perf_counter() - t0)
            continue
        valid.append((pos, run, scenario, spec, time.perf_counter() - t0))
    # one BLAS thread: the workers (or the batches' threads) already fill the cores, and small
    # solves (the gamma* ridge fit) slow down by 100x when BLAS threads compete for them
    with threadpool_limits(limits=1, user_api="blas"):
        t0 = time.perf_counter()
        results = simulate_batch([v[2] for v in valid], threads=threads)
        share = (time.perf_counter() - t0) / max(len(valid), 1)
    for (pos, run, scenario, spec, spent), result in zip(valid, results, strict=True):
        t1 = time.perf_counter()
        resolved = scenario_to_dict(spec, scenario)
        elapsed = spent + share + time.perf_counter() - t1
        rows[pos] = _row(run, resolved, result.status, result.message, result.metrics, elapsed)
    return [r for r in rows if r is not None]


def _row(
    run: RunSpec,
    scenario: dict[str, Any],
    status: str,
    message: str,
    metrics: dict[str, Any],
    elapsed: float,
) -> dict[str, Any]:
    return {
        "run_id": run.run_id, "index": run.index, "seed": run.seed, "params": run.params,
        "scenario": scenario, "status": status, "message": message,
        "metrics": {k: v for k, v in metrics.items() if k != "status"}, "elapsed": elapsed,
    }  # fmt: skip


def _chunks(runs: Sequence[RunSpec], size: int) -> Iterator[list[dict[str, Any]]]:
    for i in range(0, len(runs), size):
        yield [r.model_dump() for r in runs[i : i + size]]


def _warm_up(base: dict[str, Any], run: RunSpec) -> None:
    """Compile (or load) the kernels once in the parent, so forked workers inherit them: the
    single-run kernel and, for a planar study, the lockstep kernel (a batch of two steps)."""
    from spacerobot.simulation.runner import engine_of, simulate_batch

    d = scenario_dict_of(base, run)
    d["t_final"] = 2 * float(d.get("dt", 1e-3))
    if d.get("log_every", 1) > 1:
        d["log_every"] = 1
    try:
        scenario = scenario_from_dict(d)
    except InputError:
        return
    engine = engine_of(scenario)
    simulate_batch([scenario] * engine.MIN_LANES, threads=1)


def chunk_size(
    base: dict[str, Any], todo: Sequence[RunSpec], workers: int, scheduler: str | None
) -> int:
    """Runs per chunk: in this process, a full batch of the study's engine per thread; in a
    pool, a full batch for large studies and at least 4 chunks a worker otherwise (balance;
    a chunk is committed as a whole, so it is also what an interruption can cost)."""
    from spacerobot.simulation.runner import _thread_count

    lanes = _lanes(base, todo[0]) if todo else 1
    if workers <= 1 and scheduler is None:
        return lanes * _thread_count(None)
    return max(1, min(lanes, math.ceil(len(todo) / (workers * 4))))


def _lanes(base: dict[str, Any], run: RunSpec) -> int:
    """Runs per chunk that fill a batch of the study's engine (1 where the first run is
    invalid: its row is all the chunk gives)."""
    from spacerobot.simulation.runner import engine_of

    try:
        scenario = scenario_from_dict(scenario_dict_of(base, run))
    except InputError:
        return 1
    return int(engine_of(scenario).lanes())


def _executor(workers: int, scheduler: str | None) -> tuple[cf.Executor, Callable[[], None]]:
    if scheduler is not None:
        try:
            from distributed import Client
        except ImportError:
            raise InputError(
                "--scheduler: needs dask.distributed; install spacerobot[distributed]"
            ) from None
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError) as exc:
            raise InputError(
                f"--scheduler: cannot reach {scheduler} ({type(exc).__name__}); is the scheduler running?"
            ) from None
        return client.get_executor(), client.close
    method = "fork" if sys.platform.startswith("linux") else "spawn"
    pool = cf.ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context(method),
        initializer=_die_with_parent,
        initargs=(os.getpid(),),
    )
    return pool, lambda: pool.shutdown(wait=True, cancel_futures=True)


def worker_count(requested: int | None, n_runs: int) -> int:
    """The local worker processes for ``n_runs`` runs.

    Parameters
    ----------
    requested : int, optional
        Workers asked for (default: all cores).
    n_runs : int
        Runs to do (or, for tuning, candidates per generation).

    Returns
    -------
    int
        ``requested``, capped at ``n_runs`` and at :data:`WORKERS_PER_CORE` x the cores; at
        least 1.
    """
    cores = os.cpu_count() or 1
    return max(1, min(requested or cores, n_runs, WORKERS_PER_CORE * cores))


def _die_with_parent(parent: int) -> None:
    """Pool-worker initializer: exit when the parent process ``parent`` dies.

    On Linux the kernel sends SIGKILL at the parent's death (``prctl(PR_SET_PDEATHSIG)``);
    everywhere a daemon thread also polls ``os.getppid()`` and exits when it changes.
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the thread below still watches
            pass
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)
    threading.Thread(
        target=_watch_parent, args=(parent,), name="spacerobot-parent-watch", daemon=True
    ).start()


def _watch_parent(parent: int, interval: float = 0.5) -> None:
    while os.getppid() == parent:
        time.sleep(interval)
    os._exit(1)


def run_study(
    path: str | Path,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    force: bool = False,
) -> pd.DataFrame:
    """Run (or carry on) a study and write its results folder.

    Parameters
    ----------
    path : path
        The study TOML file.
    out : path
        The results folder: ``store.sqlite`` while running, then ``results.parquet``,
        ``results.csv``, figures and ``report.html``.
    workers : int, optional
        Local worker processes (default: all cores), capped at the number of runs to do and
        at :data:`WORKERS_PER_CORE` x the cores; 1 runs in this process.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a Dask scheduler; the runs then execute on its workers.
    resume : bool
        Carry on a study whose store exists (required when it does).
    progress : bool
        Show a live progress bar on stderr.
    force : bool
        Start afresh in ``out`` even if it holds other files or an earlier study (replaced).

    Returns
    -------
    pandas.DataFrame
        The results table, one row per run.

    Raises
    ------
    InputError
        For a bad study file, a folder in use by another run, or a store that cannot be
        carried on (one line each; nothing is then written).
    """
    spec, base = load_study(path)
    out = Path(out)
    runs = expand(spec, base)
    if scheduler is not None:  # reach the cluster before anything is written
        _executor(1, scheduler)[1]()
    out = open_workspace(out, command="study", run=spec.name, force=force, resume=resume)
    with folder_lock(out):
        store = _open_store(out, study_hash(spec, base), resume, "a study")
        adopt(out, command="study", run=spec.name)
        try:
            done = store.done()
            todo = [r for r in runs if r.run_id not in done]
            _execute(store, base, runs, todo, workers, scheduler, progress)
            frame = results_frame(store)
        finally:
            store.close()
        _write_tables(out, frame)
        from spacerobot.studies.report import write_study_outputs

        write_study_outputs(out, spec, frame)
    return frame


def _open_store(out: Path, fingerprint: str, resume: bool, what: str) -> ResultStore:
    """The store of a results folder: a new one, or (with ``resume``) the existing one.

    Raises
    ------
    InputError
        When ``out`` holds a store and ``resume`` is false, or the store cannot be carried on.
    """
    db = out / "store.sqlite"
    if (db.exists() or db.is_symlink()) and not resume:
        raise InputError(
            f"--out: {out} already holds {what}; pass --resume to carry on, or choose another folder"
        )
    try:
        return ResultStore(db, fingerprint)
    except StoreError as exc:
        raise InputError(f"--out: {exc}") from None


def _execute(
    store: ResultStore,
    base: dict[str, Any],
    runs: list[RunSpec],
    todo: list[RunSpec],
    requested: int | None,
    scheduler: str | None,
    progress: bool,
) -> None:
    from tqdm import tqdm

    workers = worker_count(requested, len(todo))
    bar = tqdm(total=len(runs), initial=len(runs) - len(todo), unit="run", disable=not progress,
               file=sys.stderr, dynamic_ncols=True, smoothing=0.1)  # fmt: skip
    failures = sum(1 for r in store.rows() if r["status"] != "success")
    bar.set_postfix(failed=failures)

    def commit(rows: list[dict[str, Any]]) -> None:
        nonlocal failures
        store.add(rows)
        failures += sum(1 for r in rows if r["status"] != "success")
        bar.update(len(rows))
        bar.set_postfix(failed=failures)

    try:
        if not todo:
            return
        size = chunk_size(base, todo, workers, scheduler)
        if workers <= 1 and scheduler is None:
            for chunk in _chunks(todo, size):
                commit(run_chunk(base, chunk, threads=None))
            return
        _warm_up(base, todo[0])
        executor, close = _executor(workers, scheduler)
        try:
            _pump(
                executor,
                base,
                list(_chunks(todo, size)),
                2 * workers if scheduler is None else 64,
                commit,
            )
        finally:
            close()
    finally:
        bar.close()


def _pump(
    executor: cf.Executor,
    base: dict[str, Any],
    chunks: list[list[dict[str, Any]]],
    window: int,
    commit: Callable[[list[dict[str, Any]]], None],
) -> None:
    """Keep ``window`` chunks in flight; commit each as it completes."""
    pending: set[cf.Future[list[dict[str, Any]]]] = set()
    it = iter(chunks)
    for chunk in it:
        pending.add(executor.submit(run_chunk, base, chunk))
        if len(pending) >= window:
            break
    while pending:
        done, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
        for fut in done:
            commit(fut.result())
            nxt = next(it, None)
            if nxt is not None:
                pending.add(executor.submit(run_chunk, base, nxt))


def results_frame(store: ResultStore) -> pd.DataFrame:
    """The results table: run_id, index, the varied fields, seed, status, message, metrics."""
    records = []
    for r in store.rows():
        rec: dict[str, Any] = {"run_id": r["run_id"], "index": r["index"]}
        rec.update({k: _cell(v) for k, v in r["params"].items()})
        rec.update({"seed": r["seed"], "status": r["status"], "message": r["message"]})
        rec.update({k: _cell(v) for k, v in r["metrics"].items()})
        rec["elapsed_s"] = r["elapsed"]
        records.append(rec)
    return pd.DataFrame.from_records(records)


def _cell(v: Any) -> Any:
    if isinstance(v, dict | list):
        import json

        return json.dumps(v, sort_keys=True)
    return v


def _write_tables(out: Path, frame: pd.DataFrame) -> None:
    """results.parquet and results.csv, each written to a unique temporary name then moved."""
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "results.parquet", lambda tmp: frame.to_parquet(tmp, index=False))
    write_atomic(out / "results.csv", lambda tmp: frame.to_csv(tmp, index=False))
