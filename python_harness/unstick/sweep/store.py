"""Where a sweep's results go: one Parquet file per finished chunk (``DIR/chunks/``, written
atomically, so a chunk is either whole or absent), the final table ``DIR/sweep.parquet`` (one
row per run), ``DIR/sweep.json`` (totals) and the heat maps.

A chunk file is named by the spec hash and the chunk index, and ``DIR/chunks/manifest.json``
names the sweep the directory holds: ``--resume`` runs only the chunks without a file, and
refuses a directory that holds a different sweep. Without ``--resume`` a sweep starts over
(the directory's old chunks and results are removed first).

A chunk proves which runs it holds (docs/spec.md §7): its Parquet schema metadata
(``unstick.chunk``) names the chunk format, the full spec hash, its chunk index and its runs
``[start, stop)``, and its ``run`` column lists them. On ``--resume`` every chunk file already
there is checked against the plan before anything runs -- its metadata against the sweep's hash
and the slot it fills, its ``run`` column against the slot's runs -- and one that fails (a copy
of another chunk, a chunk of another sweep, a file that is not a chunk) is refused by name. The
final table is checked once more: every run exactly once, in order.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from unstick.errors import UserError, quote, shorten
from unstick.output.files import (
    OutputError,
    atomic_path,
    lock_directory,
    output_errors,
    probe_directory,
    write_json,
)
from unstick.output.staging import Staging
from unstick.sweep.jobs import ChunkJob, ChunkResult, SweepStats
from unstick.sweep.maps import MapAccumulator
from unstick.sweep.outcome import OUTCOME_COLUMNS
from unstick.sweep.spec import SweepSpec

if TYPE_CHECKING:
    import pandas as pd
    import pyarrow as pa

__all__ = [
    "CHUNK_FORMAT",
    "TABLE_NAME",
    "TOTALS_NAME",
    "ChunkStore",
    "MemoryStore",
    "check_chunk",
    "chunk_file",
    "chunk_proof",
    "chunk_schema",
    "chunk_table",
]

TABLE_NAME = "sweep.parquet"
TOTALS_NAME = "sweep.json"
CHUNK_DIR = "chunks"
MANIFEST_NAME = "manifest.json"
_CHUNK_FILE = re.compile(r"^[0-9a-f]{16}-\d{6}\.parquet$")


def _arrow_type(dtype: object) -> pa.DataType:
    import pyarrow as pa

    if isinstance(dtype, pa.DataType):
        return dtype
    if isinstance(dtype, str):  # a pyarrow alias: "bool", "int64", "float64", "string"
        return pa.type_for_alias(dtype)
    np_dtype = np.dtype(dtype)  # type: ignore[call-overload]
    if np_dtype == np.dtype(object) or np_dtype.kind in "US":
        return pa.string()
    return pa.from_numpy_dtype(np_dtype)


def _outcome_array(values: Sequence[Any], dtype: object) -> pa.Array:
    import pyarrow as pa

    typ = _arrow_type(dtype)
    if isinstance(values, np.ndarray) and values.dtype.kind in "biuf":  # the C engine's
        if pa.types.is_floating(typ) or values.dtype.kind != "f":
            return pa.array(values, type=typ)
        null = np.isnan(values)  # a failed run's NaN in an integer/bool column: null
        return pa.array(
            np.where(null, 0, values).astype(typ.to_pandas_dtype()), type=typ, mask=null
        )
    if not pa.types.is_floating(typ):  # a failed run's NaN in an integer/bool column: null
        values = [None if isinstance(v, float) and math.isnan(v) else v for v in values]
    if pa.types.is_string(typ):
        values = [None if v is None else str(v) for v in values]
    return pa.array(values, type=typ)


#: The key of a chunk file's schema metadata that proves its runs, and the format it has.
CHUNK_META_KEY = b"unstick.chunk"
CHUNK_FORMAT = 1


def chunk_proof(spec: SweepSpec, spec_hash: str, index: int) -> dict[str, Any]:
    """What chunk ``index`` of ``spec`` (whose :meth:`~SweepSpec.spec_hash` is ``spec_hash``)
    says of itself: its schema metadata ``unstick.chunk``."""
    start, stop = spec.chunk_bounds(index)
    return {"format": CHUNK_FORMAT, "spec_hash": spec_hash, "chunk": index, "runs": [start, stop]}


def chunk_schema(columns: dict[str, np.ndarray]) -> pa.Schema:
    """The columns a chunk of the run table ``columns`` holds, and their types (what
    :func:`chunk_table` writes), without the metadata."""
    import pyarrow as pa

    fields = [pa.field("run", pa.int64()), pa.field("seed", pa.int64())]
    fields += [pa.field(name, pa.array(col[:1]).type) for name, col in columns.items()]
    fields += [pa.field(name, _arrow_type(dtype)) for name, dtype in OUTCOME_COLUMNS.items()]
    return pa.schema(fields)


def chunk_table(job: ChunkJob, outcomes: Mapping[str, Sequence[Any]]) -> pa.Table:
    """The rows of the chunk of ``job`` with the ``outcomes`` of its runs (column -> values: a
    list, or a numpy array whose NaN in an integer or boolean column is a null): ``run``,
    ``seed``, every axis and link value, the outcome columns; its schema metadata proves the
    runs it holds (``job.proof``, :func:`chunk_proof`)."""
    import pyarrow as pa

    n = len(job.runs)
    data: dict[str, pa.Array] = {
        "run": pa.array(np.arange(job.runs.start, job.runs.stop, dtype=np.int64)),
        "seed": pa.array(np.full(n, job.seed, dtype=np.int64)),
    }
    for name, col in job.values.items():
        data[name] = pa.array(col)
    for name, dtype in OUTCOME_COLUMNS.items():
        data[name] = _outcome_array(outcomes[name], dtype)
    proof = json.dumps(dict(job.proof), sort_keys=True).encode()
    return pa.table(data).replace_schema_metadata({CHUNK_META_KEY: proof})


def _parquet_options(schema: pa.Schema) -> dict[str, Any]:
    """How the chunk files and ``sweep.parquet`` are written: no dictionary for the floating
    columns (the axis draws and the outcomes' reals hardly ever repeat: trying one is a third
    of the write's time), pyarrow's defaults otherwise."""
    import pyarrow as pa

    return {"use_dictionary": [f.name for f in schema if not pa.types.is_floating(f.type)]}


def chunk_file(job: ChunkJob, outcomes: Mapping[str, Sequence[Any]]) -> bytes:
    """The bytes of the Parquet file of :func:`chunk_table` (what a worker sends back: the
    driver stores them without decoding them)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = chunk_table(job, outcomes)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, **_parquet_options(table.schema))
    return bytes(sink.getvalue())


def check_chunk(
    spec: SweepSpec, spec_hash: str, index: int, path: Path, schema: pa.Schema | None = None
) -> None:
    """UserError naming ``path`` unless it is chunk ``index`` of ``spec`` (hash ``spec_hash``):
    its proof (schema metadata) and its ``run`` column say so, and (given ``schema``,
    :func:`chunk_schema`) it has the columns and types of the sweep's chunks."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    where = quote(str(path), 200)
    remedy = "remove it and run again with --resume"
    try:
        columns = pq.read_schema(path)
        meta = columns.metadata or {}
        runs = pq.read_table(path, columns=["run"]).column("run").to_numpy()
    except (OSError, pa.ArrowException, KeyError) as exc:
        reason = shorten(str(exc) or type(exc).__name__, 120)
        raise UserError(
            f"--resume: {where} is not a readable sweep chunk ({reason}); {remedy}"
        ) from None
    try:
        proof = json.loads(meta[CHUNK_META_KEY])
    except (KeyError, ValueError):
        raise UserError(
            f"--resume: {where} does not say which runs it holds (no unstick.chunk metadata: "
            f"not a chunk of this unstick); {remedy}"
        ) from None
    want = chunk_proof(spec, spec_hash, index)
    if not isinstance(proof, dict) or proof.get("spec_hash") != want["spec_hash"]:
        other = str(proof.get("spec_hash"))[:12] if isinstance(proof, dict) else "?"
        raise UserError(
            f"--resume: {where} is a chunk of another sweep (spec hash {other}, this one "
            f"{want['spec_hash'][:12]}); {remedy}"
        )
    if schema is not None and not columns.remove_metadata().equals(schema):
        have, need = set(columns.names), set(schema.names)
        if have != need:
            diff = ", ".join(
                [f"no {quote(n)}" for n in sorted(need - have)]
                + [f"an extra {quote(n)}" for n in sorted(have - need)]
            )
        else:
            diff = "other column types or order"
        raise UserError(
            f"--resume: {where} has a valid proof but not the columns of this sweep's chunks "
            f"({shorten(diff, 160)}): written by another unstick?; {remedy}"
        )
    start, stop = want["runs"]
    if proof != want or not np.array_equal(runs, np.arange(start, stop)):
        held = proof.get("runs") if proof.get("chunk") != index else f"runs {runs[:1]}..."
        raise UserError(
            f"--resume: {where} holds chunk {proof.get('chunk')} ({held}), not chunk {index} "
            f"(runs {start}..{stop - 1}): a copy or a damaged file; {remedy}"
        )


@dataclasses.dataclass
class Counts:
    """What the totals count of the table, gathered chunk by chunk."""

    runs: int = 0
    converged: int = 0
    failed: int = 0

    def add(self, table: pa.Table) -> None:
        import pyarrow.compute as pc

        self.runs += table.num_rows
        self.converged += int(pc.sum(table.column("converged")).as_py() or 0)
        self.failed += table.num_rows - table.column("error").null_count


def _totals(spec: SweepSpec, counts: Counts, stats: SweepStats) -> dict[str, Any]:
    n, converged, failed = counts.runs, counts.converged, counts.failed
    busy = (
        stats.compute_s / (stats.wall_s * stats.workers) if stats.wall_s and stats.workers else None
    )
    return {
        "sweep": spec.name,
        "description": spec.description,
        "spec_hash": spec.spec_hash(),
        "base": spec.base.name,
        "transport": spec.transport,
        "fmi": spec.fmi,
        "fmu": spec.fmu,
        "engine": stats.engine,
        "reference_runs": stats.reference_runs,
        "axes": [
            {"name": a.name, "kind": a.kind, "args": list(a.args), "points": len(a.values) or None}
            for a in spec.axes
        ],
        "links": [{"name": lk.name, "axis": lk.axis, "scale": lk.scale} for lk in spec.links],
        "samples": spec.samples,
        "seed": spec.seed,
        "runs": n,
        "chunks": spec.n_chunks,
        "runs_per_chunk": spec.runs_per_chunk,
        "converged": converged,
        "failed": failed,
        "converged_fraction": converged / n if n else None,
        "runs_executed": stats.runs_executed,
        "chunks_executed": stats.chunks_executed,
        "chunks_resumed": stats.chunks_resumed,
        "wall_time_s": stats.wall_s,
        "runs_per_s": stats.runs_executed / stats.wall_s if stats.wall_s else None,
        "compute_s": stats.compute_s,
        "workers": stats.workers,
        "worker_busy_fraction": busy,
        "chunks_per_worker": stats.chunks_per_worker or {},
        "scheduler": stats.scheduler,
        "dashboard": stats.dashboard,
    }


class MemoryStore:
    """The chunks of a sweep kept in memory (the Python API without ``out_dir``)."""

    def __init__(self, spec: SweepSpec) -> None:
        self.spec = spec
        self._tables: dict[int, pa.Table] = {}

    def pending(self) -> list[int]:
        return list(range(self.spec.n_chunks))

    def write(self, result: ChunkResult) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pq.ParquetFile(pa.BufferReader(result.parquet)).read()
        self._tables[result.index] = table.replace_schema_metadata(None)

    def finish(self, stats: SweepStats, *, table: bool = True) -> pd.DataFrame | None:
        """The table of the runs (pandas), or None when not ``table``."""
        import pyarrow as pa

        tables = [self._tables[i] for i in sorted(self._tables)]
        return pa.concat_tables(tables).to_pandas() if table else None


class ChunkStore(contextlib.AbstractContextManager["ChunkStore"]):
    """A sweep's files in ``out`` (module docstring); holds the directory's lock while open."""

    def __init__(self, out: Path, spec: SweepSpec, *, resume: bool) -> None:
        self.out = Path(out)
        self.spec = spec
        self.hash = spec.spec_hash()
        self.resume = resume
        self.chunks = self.out / CHUNK_DIR
        self.files: list[Path] = []
        self._started = False
        probe_directory(self.out)
        self._lock = contextlib.ExitStack()
        self._lock.enter_context(lock_directory(self.out))
        try:
            self._check(resume)
        except BaseException:
            self._lock.close()
            raise
        self._columns = spec.columns()
        self._schema = chunk_schema(self._columns)

    def __exit__(self, *exc: object) -> None:
        self._lock.close()

    def close(self) -> None:
        self._lock.close()

    # ---- chunks ---------------------------------------------------------------------------
    def chunk_path(self, index: int) -> Path:
        return self.chunks / f"{self.hash[:16]}-{index:06d}.parquet"

    def _chunk_files(self) -> list[Path]:
        if not self.chunks.is_dir():
            return []
        return sorted(p for p in self.chunks.iterdir() if _CHUNK_FILE.match(p.name))

    def _check(self, resume: bool) -> None:
        """Refuse, touching nothing, a directory in the way of the table or the totals, and a
        ``--resume`` the directory cannot serve: chunks of another sweep, or chunk files
        without the manifest that says whose they are."""
        for name in (TABLE_NAME, TOTALS_NAME):
            target = self.out / name
            if target.is_dir() and not target.is_symlink():
                raise OutputError(target, "a directory of that name is in the way")
        if not resume:
            return
        old = _read_manifest(self.chunks / MANIFEST_NAME)
        if old is None:
            if self._chunk_files():
                raise UserError(
                    f"--resume: {quote(str(self.chunks), 200)} holds chunk files but no "
                    f"{MANIFEST_NAME} saying which sweep they belong to: use another --out, or "
                    "drop --resume to start over"
                )
            return
        if old.get("spec_hash") != self.hash:
            raise UserError(
                f"--resume: {quote(str(self.out), 200)} holds chunks of a different sweep "
                f"({quote(old.get('sweep'))}, spec hash {str(old.get('spec_hash'))[:12]}; this "
                f"one is {self.hash[:12]}): use another --out, or drop --resume to start over"
            )

    def start(self) -> None:
        """Once the work is certain to start (every check that can refuse has passed): without
        ``resume``, remove the directory's old chunks and results; then write the manifest."""
        if self._started:
            return
        if not self.resume:
            self._clear()
        try:
            self.chunks.mkdir(exist_ok=True)
        except OSError as exc:
            raise UserError(
                f"{quote(str(self.chunks), 200)}: cannot create it ({exc.strerror})"
            ) from None
        write_json(
            self.chunks / MANIFEST_NAME,
            {
                "sweep": self.spec.name,
                "spec_hash": self.hash,
                "runs": self.spec.n_runs,
                "chunks": self.spec.n_chunks,
                "runs_per_chunk": self.spec.runs_per_chunk,
            },
        )
        self._started = True

    def _clear(self) -> None:
        """Start over: remove the directory's chunk files, manifest and results (only files
        of these names: the chunks, the manifest, ``sweep.parquet``, ``sweep.json`` and the
        heat maps ``map-*.png``)."""
        for p in self._chunk_files():
            p.unlink()
        with contextlib.suppress(FileNotFoundError):
            (self.chunks / MANIFEST_NAME).unlink()
        for name in (TABLE_NAME, TOTALS_NAME):
            with contextlib.suppress(FileNotFoundError):
                (self.out / name).unlink()
        for p in _old_maps(self.out):
            p.unlink()

    def pending(self) -> list[int]:
        """The chunks without a file, in order; every chunk file there is checked against the
        plan first (:func:`check_chunk`: refused by name)."""
        if not self.resume:  # starting over: every chunk
            return list(range(self.spec.n_chunks))
        todo = []
        for i in range(self.spec.n_chunks):
            path = self.chunk_path(i)
            if path.is_file():
                check_chunk(self.spec, self.hash, i, path, self._schema)
            else:
                todo.append(i)
        return todo

    def write(self, result: ChunkResult) -> None:
        """Store a chunk's file as the worker made it (:func:`chunk_file`), atomically."""
        self.start()
        path = self.chunk_path(result.index)
        with atomic_path(path) as tmp, output_errors(path):
            tmp.write_bytes(result.parquet)

    # ---- results --------------------------------------------------------------------------
    def _read_chunk(self, index: int) -> pa.Table:
        import pyarrow as pa
        import pyarrow.parquet as pq

        path = self.chunk_path(index)
        try:
            # one file: ParquetFile, not read_table's dataset layer (half the CPU)
            with pq.ParquetFile(path) as file:
                table = file.read().replace_schema_metadata(None)
        except (OSError, pa.ArrowException) as exc:
            raise UserError(
                f"{quote(str(path), 200)}: cannot read the chunk "
                f"({shorten(str(exc), 120)}); remove it and run again with --resume"
            ) from None
        start, stop = self.spec.chunk_bounds(index)
        runs = table.column("run").to_numpy()
        if not np.array_equal(runs, np.arange(start, stop)):  # nothing lost, nothing twice
            raise UserError(
                f"{quote(str(path), 200)}: not the runs of chunk {index} ({start}..{stop - 1}): "
                "the chunks do not hold every run once (changed while the sweep ran?); remove "
                "them and run the sweep again"
            )
        return table

    def finish(
        self, stats: SweepStats, *, maps: bool = True, table: bool = True
    ) -> pd.DataFrame | None:
        """Write ``sweep.parquet`` from the chunk files, one chunk at a time (a row group
        each), with the totals and (``maps``) the heat maps gathered on the way, so the driver
        never holds more than a chunk; then ``sweep.json``. The three are staged and committed
        together (:class:`~unstick.output.staging.Staging`: all or none), and heat maps of an
        earlier sweep left in the directory are removed. Returns the table as a DataFrame
        (read back from ``sweep.parquet``), or None when not ``table``."""
        import pyarrow.parquet as pq

        self.start()
        counts = Counts()
        acc = None
        if maps:
            axes = {a.name: self._columns[a.name] for a in self.spec.axes}
            acc = MapAccumulator(axes, base=self.spec.base, title=self.spec.name)
        with Staging(self.out) as stage:
            path = stage.dir / TABLE_NAME
            with output_errors(path):
                writer: pq.ParquetWriter | None = None
                try:
                    for i in range(self.spec.n_chunks):
                        chunk = self._read_chunk(i)
                        if writer is None:
                            options = _parquet_options(chunk.schema)
                            writer = pq.ParquetWriter(path, chunk.schema, **options)
                        writer.write_table(chunk)
                        counts.add(chunk)
                        if acc is not None:
                            acc.feed(
                                self.spec.chunk_bounds(i)[0],
                                chunk.column("converged")
                                .fill_null(False)
                                .to_numpy(zero_copy_only=False),
                                chunk.column("error").is_valid().to_numpy(zero_copy_only=False),
                                chunk.column("max_ratio").to_numpy(zero_copy_only=False),
                                chunk.column("q").to_numpy(zero_copy_only=False),
                            )
                finally:
                    if writer is not None:
                        writer.close()
            staged = [path]
            if acc is not None:
                staged.extend(Path(p) for p in acc.write(stage.dir))
            self.files = [self.out / p.name for p in staged]
            totals = _totals(self.spec, counts, stats)
            totals["files"] = [p.name for p in self.files]
            write_json(stage.dir / TOTALS_NAME, totals)
        for old in _old_maps(self.out):  # another sweep's (or run's) maps: not this table's
            if old not in self.files:
                old.unlink()
        return pq.read_table(self.out / TABLE_NAME).to_pandas() if table else None


def _old_maps(out: Path) -> list[Path]:
    """The heat maps in ``out`` (``map-*.png``: the only files of that name a sweep writes)."""
    return sorted(p for p in out.glob("map-*.png") if p.is_file())


def _read_manifest(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        return {"sweep": "unreadable manifest", "spec_hash": ""}
    return data if isinstance(data, dict) else {"sweep": "unreadable manifest", "spec_hash": ""}
