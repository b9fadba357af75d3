"""Running a sweep on Dask: the runs of a :class:`~unstick.sweep.spec.SweepSpec` go in chunks to
a ``dask.distributed`` cluster — a ``LocalCluster`` of one single-threaded worker process per
core by default, or an existing cluster (``scheduler``, ``$DASK_SCHEDULER_ADDRESS``). Each
worker thread keeps one :class:`~unstick.sweep.outcome.RunWorker` (one extracted FMU, one plant
reset between runs) for the whole sweep. A run that raises is a failed row with its message; a
worker that dies has its chunk rescheduled by Dask (``distributed.scheduler.allowed-failures``).
Finished chunks go to the :class:`~unstick.sweep.store.ChunkStore` as they arrive; the jobs and
their results are :mod:`unstick.sweep.jobs`.
"""

from __future__ import annotations

import contextlib
import importlib.util
import itertools
import logging
import os
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from unstick import signals
from unstick.backends import check_available
from unstick.backends.base import parse_transport
from unstick.errors import UserError, quote, shorten
from unstick.fmi.cache import file_sha256
from unstick.sweep.engine import CEngine, resolve_engine
from unstick.sweep.jobs import ChunkJob, ChunkResult, SweepStats
from unstick.sweep.outcome import OUTCOME_COLUMNS, RunWorker, run_outcome
from unstick.sweep.parse import load_sweep, sweep_from_dict
from unstick.sweep.scheduler import probe
from unstick.sweep.spec import MAX_CHUNK, SweepSpec
from unstick.sweep.store import ChunkStore, MemoryStore, chunk_file, chunk_proof

if TYPE_CHECKING:
    import pandas as pd
    from distributed import Client, LocalCluster

__all__ = [
    "MAX_WORKERS_PER_CORE",
    "SCHEDULER_ENV",
    "check_workers",
    "connect",
    "max_workers",
    "run_chunk",
    "run_chunks",
    "run_sweep",
    "scheduler_address",
]

#: The environment variable naming an existing Dask scheduler (Dask's own name for it).
SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"

#: ``progress(done_runs, total_runs)``, called as chunks finish.
Progress = Callable[[int, int], None]


_LOCAL = threading.local()


def _plant_fmu(job: ChunkJob) -> str | None:
    """The job's plant FMU file (None: the installed one), checked to hold the bytes the sweep
    was planned with: a file rebuilt at the same path since, or another file at that path on a
    worker of a cluster, would run other runs under the same spec hash."""
    if job.fmu is None:
        return None
    digest = file_sha256(Path(job.fmu))
    if digest != job.fmu_sha256:
        raise UserError(
            f"plant FMU {quote(job.fmu, 120)} on worker {_worker_name()}: not the file the sweep "
            f"was planned with (SHA-256 {digest[:12]}…, planned {str(job.fmu_sha256)[:12]}…)"
        )
    return job.fmu


def _run_worker(fmi: int, transport: str, fmu: str | None, digest: str | None) -> RunWorker:
    """This thread's RunWorker for (fmi, transport, the FMU file and its bytes), made once and
    reused by every chunk."""
    cache: dict[tuple[int, str, str | None, str | None], RunWorker] = _LOCAL.__dict__.setdefault(
        "workers", {}
    )
    key = (fmi, transport, fmu, digest)
    if key not in cache:
        path = None if fmu is None else Path(fmu)
        cache[key] = RunWorker(fmi=fmi, transport=transport, fmu=path)
    return cache[key]


def _c_engine(fmi: int, fmu: str | None, digest: str | None) -> CEngine:
    """This thread's C engine for (fmi, the FMU file and its bytes), made once and reused by
    every chunk."""
    cache: dict[tuple[int, str | None, str | None], CEngine] = _LOCAL.__dict__.setdefault(
        "engines", {}
    )
    key = (fmi, fmu, digest)
    if key not in cache:
        cache[key] = CEngine(fmi, fmu=None if fmu is None else Path(fmu))
    return cache[key]


def run_chunk(job: ChunkJob, worker: str | None = None) -> ChunkResult:
    """Run one chunk on this worker with the job's engine, and make its Parquet file
    (:func:`~unstick.sweep.store.chunk_file`). Never raises for a run: a run that raises
    anything is recorded as failed with its message."""
    start = time.perf_counter()
    reference_runs = 0
    if job.engine == "c":
        engine = _c_engine(job.fmi, _plant_fmu(job), job.fmu_sha256)
        outcomes = engine.run_chunk(job.base, job.values)
        reference_runs = engine.last_reference_runs
    else:
        run_worker = _run_worker(job.fmi, job.transport, _plant_fmu(job), job.fmu_sha256)
        outcomes = {name: [] for name in OUTCOME_COLUMNS}
        for i in range(len(job.runs)):
            values = {name: col[i] for name, col in job.values.items()}
            row = run_outcome(run_worker, job.base, values)
            for name in OUTCOME_COLUMNS:
                outcomes[name].append(row.get(name))
    parquet = chunk_file(job, outcomes)
    return ChunkResult(
        job.index,
        parquet,
        len(job.runs),
        time.perf_counter() - start,
        _worker_name() if worker is None else worker,
        reference_runs,
    )


def run_chunks(jobs: Sequence[ChunkJob]) -> list[ChunkResult]:
    """Run chunks one after the other on this worker (the task Dask schedules:
    :func:`chunks_per_task` of them)."""
    worker = _worker_name()
    return [run_chunk(job, worker) for job in jobs]


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"pid {os.getpid()}"


# ---- the cluster --------------------------------------------------------------------------
#: Local worker processes per core at most: more only wait for a core, each holding its own
#: Python, numpy, fmpy and FMU (some 100 MB).
MAX_WORKERS_PER_CORE = 4


def max_workers() -> int:
    """The most worker processes a local cluster may have on this machine."""
    return MAX_WORKERS_PER_CORE * (os.cpu_count() or 1)


def scheduler_address(scheduler: str | None) -> str | None:
    """The scheduler a sweep runs on: ``scheduler``, else ``$DASK_SCHEDULER_ADDRESS``, else
    None (a local cluster)."""
    return scheduler or os.environ.get(SCHEDULER_ENV) or None


def check_workers(workers: int | None, address: str | None) -> None:
    """UserError unless ``workers`` (None: one per core) is a local cluster's worker count
    this machine can hold; an existing cluster (``address``) brings its own workers."""
    if workers is None:
        return
    if address is not None:
        raise UserError(
            f"--workers {workers}: the workers of the cluster at {quote(address)} are its own; "
            "--workers sizes the local cluster (drop it, or the scheduler)"
        )
    if isinstance(workers, bool) or not isinstance(workers, int) or not workers >= 1:
        raise UserError(f"--workers must be at least 1, got {quote(workers)}")
    if workers > max_workers():
        raise UserError(
            f"--workers {workers}: more than {max_workers()} ({MAX_WORKERS_PER_CORE} per core of "
            f"this machine's {os.cpu_count() or 1}); each worker is a process of its own"
        )


@contextlib.contextmanager
def connect(scheduler: str | None = None, workers: int | None = None) -> Iterator[Client]:
    """A Dask client: of the cluster at ``scheduler`` (or ``$DASK_SCHEDULER_ADDRESS``), else of
    a new LocalCluster with ``workers`` single-threaded worker processes (default: one per
    core), closed at the end. UserError when the scheduler cannot be reached."""
    import dask
    from distributed import Client

    address = scheduler_address(scheduler)
    check_workers(workers, address)
    if address is not None:
        probe(address)  # a Dask scheduler, in bounded wall time (unstick.sweep.scheduler)
        try:
            client = Client(address, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise UserError(
                f"--scheduler {quote(address)}: cannot reach a Dask scheduler "
                f"({shorten(str(exc) or type(exc).__name__, 160)})"
            ) from None
        with client:
            yield client
        return
    n = workers if workers is not None else (os.cpu_count() or 1)
    dashboard = ":0" if importlib.util.find_spec("bokeh") is not None else None
    with dask.config.set(LOCAL_CLUSTER_CONFIG):  # read as the servers start
        cluster = _local_cluster(n, dashboard)
    try:
        # the results come from the workers themselves, not forwarded by the scheduler
        with Client(cluster, direct_to_workers=True) as client:
            yield client
    finally:
        with signals.held():  # cut short, it leaves its scratch directory to exit's cleanup
            cluster.close()


#: Dask's settings for the local cluster a sweep starts itself (an existing cluster keeps its
#: own). The diagnostics that run on timers cost CPU on the sweep's own cores: the scheduler
#: and both nannies live in the driver process, which with 2 workers on 2 cores takes its CPU
#: from them. Measured on an idle LocalCluster of 2 workers (docs/performance.md, "Sweeps"):
#: the driver 56 ms of CPU per second with Dask's defaults, 11 ms/s with these; the two workers
#: 88 ms/s together, 8 ms/s.
LOCAL_CLUSTER_CONFIG: dict[str, object] = {
    # every server's event-loop tick, only timed to warn of a blocked loop (default 20 ms: 50
    # callbacks a second on each of the scheduler, the nannies and the workers)
    "distributed.admin.tick.interval": "1s",
    # the CPU / memory / network / disk samples of each server, for the dashboard's graphs
    # (default 500 ms)
    "distributed.admin.system-monitor.interval": "5s",
    # the nanny's check of its worker against the memory limit, and the worker's own (pause,
    # spill): a sweep worker's memory is flat (default 100 ms)
    "distributed.worker.memory.monitor-interval": "1s",
    # the statistical profiler of each worker's thread, the dashboard's profile page: it
    # samples the chunk being run every 10 ms
    "distributed.worker.profile.enabled": False,
}


def _local_cluster(n: int, dashboard: str | None) -> LocalCluster:
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        dashboard_address=dashboard,
        # CRITICAL: the cluster's scratch space is inside the command's private temporary
        # directory, which the CLI removes as a whole when it ends; a worker's exit hook that
        # then finds its directory gone logs an ERROR after the command's last line (a task's
        # own error reaches the driver as the task's exception, not through these logs)
        silence_logs=logging.CRITICAL,
        # the workers' temporary files (extracted FMUs) go where this process puts its own
        env={"TMPDIR": tempfile.gettempdir()},
    )


def dashboard_link(client: Client) -> str | None:
    """The Dask dashboard's address, when the scheduler runs one (a LocalCluster does when
    bokeh is installed)."""
    from distributed import LocalCluster

    if isinstance(client.cluster, LocalCluster) and importlib.util.find_spec("bokeh") is None:
        return None
    try:
        services = client.scheduler_info().get("services", {})
    except Exception:  # an old or unusual scheduler: no link, not an error
        return None
    return str(client.dashboard_link) if "dashboard" in services else None


def _n_workers(client: Client) -> int:
    return len(client.scheduler_info().get("workers", {}))


# ---- one sweep ----------------------------------------------------------------------------
def resolve(spec: SweepSpec | str | Path | Mapping[str, Any]) -> SweepSpec:
    """A SweepSpec from a spec, a shipped study name, a sweep file, or a parsed document."""
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, Mapping):
        return sweep_from_dict(
            str(spec.get("name", "sweep")),
            {k: v for k, v in spec.items() if k != "name"},
            "sweep",
            Path.cwd(),
        )
    return load_sweep(spec)


def _jobs(spec: SweepSpec, pending: Sequence[int], engine: str) -> Iterator[ChunkJob]:
    """The chunk jobs, made as they are submitted (each carries its slice of the run table and
    the proof its file will carry)."""
    columns = spec.columns()
    spec_hash = spec.spec_hash()
    for index in pending:
        start, stop = spec.chunk_bounds(index)
        yield ChunkJob(
            index=index,
            base=spec.base,
            transport=spec.transport,
            fmi=spec.fmi,
            fmu=spec.fmu,
            fmu_sha256=spec.fmu_sha256,
            runs=range(start, stop),
            values={name: col[start:stop] for name, col in columns.items()},
            engine=engine,
            seed=spec.seed,
            proof=chunk_proof(spec, spec_hash, index),
        )


#: Tasks in flight per worker: enough that no worker waits for the driver, few enough that the
#: driver and the scheduler hold a bounded part of the run table.
IN_FLIGHT_PER_WORKER = 3

#: The most runs one task gets, per engine, in whole chunks (:func:`chunks_per_task`). Dask
#: costs the driver's process (client and scheduler) some 5-7 ms of CPU per task on this
#: machine (docs/performance.md, "Sweeps"), a C-engine chunk of 4 096 runs takes a worker
#: some 0.18 s: two chunks a task halve that cost (to 1 %), and keep the progress bar's
#: steps (a task's runs arrive together) at 8 192 runs, some 0.2 s of a 2-worker sweep. A
#: Python-engine chunk is already seconds.
TASK_RUNS: dict[str, int] = {"c": 2 * MAX_CHUNK, "python": MAX_CHUNK // 2}


def chunks_per_task(engine: str, runs_per_chunk: int, remaining: int, workers: int) -> int:
    """How many of the ``remaining`` chunks the next task gets: as many as make
    :data:`TASK_RUNS` of ``engine``, but no more than a ``2 * workers``-th of the remaining
    chunks (guided self-scheduling), so that the tasks shrink towards the end of the sweep and
    the last ones are single chunks: no worker waits long for another one's last task."""
    most = max(1, TASK_RUNS.get(engine, 1) // max(1, runs_per_chunk))
    return max(1, min(most, remaining // (2 * max(1, workers))))


def _chunk_names(jobs: Sequence[ChunkJob]) -> str:
    if len(jobs) == 1:
        return f"chunk {jobs[0].index}"
    return f"chunks {', '.join(str(j.index) for j in jobs)}"


def execute(
    spec: SweepSpec,
    client: Client,
    pending: Sequence[int],
    on_chunk: Callable[[ChunkResult], None],
    progress: Progress | None = None,
    done_runs: int = 0,
    engine: str = "python",
) -> SweepStats:
    """Submit the ``pending`` chunks of ``spec`` to ``client`` in tasks of
    :func:`chunks_per_task` chunks -- a bounded number of tasks in flight, the next one as each
    finishes -- and hand each chunk's result to ``on_chunk`` as its task finishes. UserError
    when Dask gives a task up (its workers kept dying) or a worker cannot run it."""
    from distributed import as_completed

    stats = SweepStats(workers=_n_workers(client), engine=engine)
    total = spec.n_runs
    start = time.perf_counter()
    prefix = f"unstick-sweep-{spec.spec_hash()[:12]}"
    jobs = _jobs(spec, pending, engine)
    remaining = len(pending)
    live: dict[Any, list[ChunkJob]] = {}
    queue = as_completed()

    def submit_next() -> None:
        nonlocal remaining
        k = chunks_per_task(engine, spec.runs_per_chunk, remaining, stats.workers)
        batch = list(itertools.islice(jobs, k))
        if batch:
            remaining -= len(batch)
            key = f"{prefix}-{batch[0].index}"
            future = client.submit(run_chunks, batch, key=key, pure=False)
            live[future] = batch
            queue.add(future)

    for _ in range(max(2, IN_FLIGHT_PER_WORKER * stats.workers)):
        submit_next()
    if progress is not None:
        progress(done_runs, total)
    try:
        for future in queue:
            batch = live.pop(future)
            try:
                results: list[ChunkResult] = future.result()
            except Exception as exc:
                raise UserError(
                    f"sweep {_chunk_names(batch)} failed on the cluster: "
                    f"{type(exc).__name__}: {shorten(str(exc), 200)}"
                ) from None
            future.release()
            submit_next()
            for result in results:
                on_chunk(result)
                n = result.runs
                stats.runs_executed += n
                stats.chunks_executed += 1
                stats.compute_s += result.compute_s
                stats.reference_runs += result.reference_runs
                per = stats.chunks_per_worker
                per[result.worker] = per.get(result.worker, 0) + 1
                done_runs += n
                if progress is not None:
                    progress(done_runs, total)
    finally:
        for f in live:
            f.cancel()
    stats.wall_s = time.perf_counter() - start
    return stats


def run_sweep(
    spec: SweepSpec | str | Path | Mapping[str, Any],
    client: Client | None = None,
    *,
    out_dir: str | Path | None = None,
    resume: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Progress | None = None,
    maps: bool = True,
    on_start: Callable[[SweepSpec, SweepStats], None] | None = None,
    engine: str | None = None,
    table: bool = True,
) -> pd.DataFrame | None:
    """Run a sweep and return its table (pandas; one row per run: ``run``, ``seed``, the axes,
    the outcome columns), or None with ``table=False``.

    ``spec``: a :class:`SweepSpec`, a shipped study name, a sweep file, or a parsed sweep
    document (a mapping). ``client``: a ``distributed.Client`` to run on; without one, the
    cluster at ``scheduler`` (or ``$DASK_SCHEDULER_ADDRESS``), else a LocalCluster of
    ``workers`` processes (default one per core) for the duration of the call. ``out_dir``:
    write the chunks, ``sweep.parquet``, ``sweep.json`` and (``maps``) the heat maps there;
    ``resume`` skips the chunks a previous run of the same sweep finished there. ``engine``:
    ``auto``, ``c`` or ``python`` (:mod:`unstick.sweep.engine`; default: the spec's, ``auto``:
    the C master on ``sil``); both give the same rows. ``table=False`` with ``out_dir``: the
    driver keeps no table at all (the results stream from the chunk files to
    ``sweep.parquet``), for sweeps of millions of runs. Bad input raises
    :class:`~unstick.errors.UserError`."""
    sweep = resolve(spec)
    used = resolve_engine(sweep.engine if engine is None else engine, sweep.transport)
    client_given = client is not None
    # bounds before any work: the worker count, and a transport this machine has
    address = scheduler_address(scheduler) if client is None else None
    check_workers(workers, address)
    if client is None and address is None:  # the workers will run here
        check_available(parse_transport(sweep.transport))
    with contextlib.ExitStack() as stack:
        store: ChunkStore | MemoryStore
        if out_dir is not None:
            store = stack.enter_context(ChunkStore(Path(out_dir), sweep, resume=resume))
        else:
            store = MemoryStore(sweep)
        pending = store.pending()
        done = sweep.n_runs - sum(b - a for a, b in (sweep.chunk_bounds(i) for i in pending))
        stats = SweepStats(chunks_resumed=sweep.n_chunks - len(pending), engine=used)
        # the directory is locked and checked, but nothing in it is touched until the cluster is
        # reached and its workers checked (ChunkStore.start): a bad --scheduler loses nothing
        with contextlib.ExitStack() as cluster:  # a cluster of this call: closed before the maps
            if client is None and pending:
                client = cluster.enter_context(connect(scheduler, workers))
            if client is not None:
                if pending and (client_given or address is not None):
                    _check_on_cluster(client, sweep.transport)
                stats.workers = _n_workers(client)
                stats.scheduler = _scheduler_name(client, scheduler)
                stats.dashboard = dashboard_link(client)
            if isinstance(store, ChunkStore):  # every check that can refuse has passed
                store.start()
            if on_start is not None:
                on_start(sweep, stats)
            if pending:
                assert client is not None
                ran = execute(sweep, client, pending, store.write, progress, done, used)
                ran.scheduler, ran.dashboard = stats.scheduler, stats.dashboard
                stats = ran
        stats.chunks_resumed = sweep.n_chunks - len(pending)
        if isinstance(store, ChunkStore):
            return store.finish(stats, maps=maps, table=table)
        return store.finish(stats, table=table)


def transport_problem(transport: str) -> str | None:
    """Why ``transport`` cannot run on this machine (a worker's), or None (the task the
    driver sends one worker of an existing cluster before any chunk)."""
    try:
        check_available(parse_transport(transport))
    except UserError as exc:
        return str(exc)
    return None


def _check_on_cluster(client: Client, transport: str) -> None:
    """UserError, once, if a worker of the cluster cannot run ``transport``."""
    try:
        problem = client.submit(transport_problem, transport, pure=False).result(timeout=120)
    except Exception as exc:  # the cluster could not run the check at all
        raise UserError(
            f"the cluster could not check transport {quote(transport)}: "
            f"{type(exc).__name__}: {shorten(str(exc), 200)}"
        ) from None
    if problem is not None:
        raise UserError(f"transport {quote(transport)} on the cluster's workers: {problem}")


def _scheduler_name(client: Client, scheduler: str | None) -> str:
    """``local`` for a LocalCluster this call made, else the scheduler's address."""
    from distributed import LocalCluster

    if isinstance(client.cluster, LocalCluster) and not scheduler:
        return "local"
    return str(client.scheduler.address) if client.scheduler is not None else "unknown"
