"""How a sweep's chunks go into Dask tasks (unstick.sweep.runner.chunks_per_task): whole chunks,
up to the engine's runs per task, shrinking towards the end so that the last tasks are single
chunks; every chunk in exactly one task. And a chunk file made on a worker
(unstick.sweep.store.chunk_file) is what --resume checks: its proof and its runs."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import given
from hypothesis import strategies as st
from sweep_support import SMALL_SPEC
from unstick.errors import UserError
from unstick.sweep import load_sweep
from unstick.sweep.jobs import ChunkJob
from unstick.sweep.outcome import OUTCOME_COLUMNS
from unstick.sweep.runner import TASK_RUNS, chunks_per_task
from unstick.sweep.spec import MAX_CHUNK, SweepSpec
from unstick.sweep.store import check_chunk, chunk_file, chunk_proof, chunk_schema


def schedule(engine: str, runs_per_chunk: int, chunks: int, workers: int) -> list[int]:
    """The chunks of each task, in submission order, as the runner takes them."""
    sizes, left = [], chunks
    while left:
        k = min(left, chunks_per_task(engine, runs_per_chunk, left, workers))
        sizes.append(k)
        left -= k
    return sizes


def test_a_million_c_engine_runs_on_two_workers() -> None:
    """10^6 runs are 245 chunks of 4 096: tasks of 2 chunks (8 192 runs) while 8 or more are
    left (a task gets at most a quarter of what is left): 119 of them, from 245 left down to 9;
    then the last 7 one by one."""
    sizes = schedule("c", MAX_CHUNK, 245, 2)
    assert TASK_RUNS["c"] // MAX_CHUNK == 2
    assert sizes == [2] * 119 + [1] * 7


def test_python_engine_chunks_of_4096_runs_are_one_task_each() -> None:
    assert schedule("python", MAX_CHUNK, 245, 2) == [1] * 245


@given(
    engine=st.sampled_from(sorted(TASK_RUNS)),
    runs_per_chunk=st.integers(1, MAX_CHUNK),
    chunks=st.integers(1, 3000),
    workers=st.integers(1, 8),
)
def test_every_chunk_once_no_task_over_the_engines_runs_and_a_single_chunk_tail(
    engine: str, runs_per_chunk: int, chunks: int, workers: int
) -> None:
    sizes = schedule(engine, runs_per_chunk, chunks, workers)
    assert sum(sizes) == chunks and min(sizes) >= 1
    assert all(k == 1 or k * runs_per_chunk <= TASK_RUNS[engine] for k in sizes)
    # no task takes more than a 2*workers-th of the chunks left when it is made
    left = chunks
    for k in sizes:
        assert k == 1 or k <= left // (2 * workers)
        left -= k
    # below 4 * workers chunks left a task takes one: the last 4 * workers - 2 at least
    tail = min(chunks, 4 * workers - 2)
    assert sizes[-tail:] == [1] * tail


def _job(tmp_path: Path) -> tuple[ChunkJob, SweepSpec]:
    (tmp_path / "small.toml").write_text(SMALL_SPEC, encoding="utf-8")
    spec = load_sweep(tmp_path / "small.toml")
    index = 1
    start, stop = spec.chunk_bounds(index)
    job = ChunkJob(
        index=index,
        base=spec.base,
        transport=spec.transport,
        fmi=spec.fmi,
        runs=range(start, stop),
        values={name: col[start:stop] for name, col in spec.columns().items()},
        engine="c",
        seed=spec.seed,
        proof=chunk_proof(spec, spec.spec_hash(), index),
    )
    return job, spec


def test_a_chunk_file_made_on_a_worker_is_the_chunk_resume_checks(tmp_path: Path) -> None:
    """The bytes a worker sends back, stored as they are, pass --resume's check of their slot
    (proof, run column, the sweep's columns and types), and fail it for another slot."""
    job, spec = _job(tmp_path)
    n = len(job.runs)
    outcomes = {name: [None] * n for name in OUTCOME_COLUMNS}
    outcomes["converged"] = [True] * n
    outcomes["error"] = ["boom"] * n
    path = tmp_path / "chunk.parquet"
    path.write_bytes(chunk_file(job, outcomes))
    h = spec.spec_hash()
    check_chunk(spec, h, 1, path, chunk_schema(spec.columns()))
    table = pq.read_table(path)
    assert table.column("run").to_pylist() == list(job.runs)
    assert table.column("error").to_pylist() == ["boom"] * n
    assert table.column("seed").to_pylist() == [job.seed] * n
    for name, col in job.values.items():
        assert table.column(name).to_pylist() == list(col)
    assert table.column("impulses").null_count == n
    assert table.schema.field("impulses").type == pa.int64()
    with pytest.raises(UserError, match="holds chunk 1"):
        check_chunk(spec, h, 0, path)
