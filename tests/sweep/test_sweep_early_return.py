"""``unstick sweep`` on a misbehaving FMI 3.0 plant (the sweep file's ``fmu``; tests/faulty_fmu.py):
the runs that reach its faulty step (a lastSuccessfulTime beyond the step, from t = 2 s on) are
failed rows naming the FMU, the step and the value -- the early-return rule of docs/spec.md §7
-- and the others are the plant's; the C engine and the Python engine give one table, bit for
bit, through a real Dask cluster. The FMU's bytes are part of the spec hash, its path is not."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest
from faulty_fmu import assert_names_the_fault
from sweep_support import Cluster, unstick
from unstick.errors import UserError
from unstick.fmi.installed import fmu_path
from unstick.sweep import load_sweep
from unstick.sweep.parse import sweep_from_dict

#: stop times 1 and 2 s end before the fault (t >= 2 s), 5 and 10 s reach it
SPEC = """
base = "paper-spring"
fmu = "{fmu}"
[axes]
stop_time = [1.0, 2.0, 5.0, 10.0]
x_start = [2.5, 3.0]
"""


def _sweep(spec: Path, out: Path, engine: str, cluster: Cluster) -> pd.DataFrame:
    r = unstick(
        "sweep",
        str(spec),
        "--out",
        str(out),
        "--engine",
        engine,
        "--scheduler",
        cluster.address,
        "--no-progress",
        "--no-maps",
        cwd=spec.parent,
    )
    assert r.returncode == 0, r.stderr
    return pd.read_parquet(out / "sweep.parquet")


def test_both_engines_give_one_table_of_refused_and_plain_runs(
    dask_cluster: Cluster, faulty_fmu: Callable[..., Path], tmp_path: Path
) -> None:
    fmu = faulty_fmu("beyond")
    spec = tmp_path / "faulty.toml"
    spec.write_text(SPEC.format(fmu=fmu), encoding="utf-8")
    by_c = _sweep(spec, tmp_path / "c", "c", dask_cluster)
    by_python = _sweep(spec, tmp_path / "python", "python", dask_cluster)
    pd.testing.assert_frame_equal(by_c, by_python, check_exact=True)
    refused = by_c["stop_time"] > 2.0
    assert refused.sum() == 4
    for error in by_c.loc[refused, "error"]:
        assert error.startswith("plant (FMU) error: ")
        assert_names_the_fault(error, "beyond")
    assert by_c.loc[refused, "impulses"].isna().all() and not by_c.loc[refused, "converged"].any()
    assert by_c.loc[~refused, "error"].isna().all()
    totals = json.loads((tmp_path / "c" / "sweep.json").read_text(encoding="utf-8"))
    assert totals["fmu"] == str(fmu) and totals["engine"] == "c"
    assert totals["reference_runs"] == 4  # the C master failed them itself: the reference's rows


def test_the_fmus_bytes_are_in_the_spec_hash_its_path_is_not(
    faulty_fmu: Callable[..., Path], tmp_path: Path
) -> None:
    beyond, nan = faulty_fmu("beyond"), faulty_fmu("nan")
    moved = tmp_path / "elsewhere.fmu"
    shutil.copyfile(beyond, moved)

    def spec_hash(fmu: Path) -> str:
        path = tmp_path / f"{fmu.stem}.toml"
        path.write_text(SPEC.format(fmu=fmu), encoding="utf-8")
        return load_sweep(path).spec_hash()

    assert spec_hash(beyond) == spec_hash(moved) != spec_hash(nan)


@pytest.mark.parametrize(
    ("fmu", "says"),
    [
        (3, "fmu: expected an FMU file, got 3"),
        ("missing.fmu", "missing.fmu': no such file"),
        ("installed-fmi2", "FrictionOscillator.fmu': an FMI 2.0 FMU, not FMI 3"),
        ("not-a-zip", "not-a-zip.fmu': not a readable FMU"),
    ],
)
def test_a_bad_fmu_key_is_one_line(tmp_path: Path, fmu: object, says: str) -> None:
    (tmp_path / "not-a-zip.fmu").write_text("no archive", encoding="utf-8")
    value = {"installed-fmi2": str(fmu_path(2)), "not-a-zip": "not-a-zip.fmu"}.get(str(fmu), fmu)
    doc = {"base": "paper-spring", "fmu": value, "axes": {"x_start": [2.5]}}
    with pytest.raises(UserError) as info:
        sweep_from_dict("bad", doc, "bad.toml", tmp_path)
    assert says in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("engine", ["c", "python"])
def test_a_worker_runs_only_the_fmu_the_sweep_was_planned_with(
    faulty_fmu: Callable[..., Path], tmp_path: Path, engine: str
) -> None:
    """The FMU file rebuilt at the same path after the sweep was planned (or another file at
    that path on a worker): the spec hash holds the planned bytes, so the chunk is refused by
    name instead of running another plant -- and a worker that ran the first file before does
    not keep running it from its cache."""
    from unstick.sweep.runner import _jobs, run_chunk

    plant = tmp_path / "plant.fmu"
    shutil.copyfile(fmu_path(3), plant)
    doc = {"base": "paper-spring", "fmi": 3, "fmu": str(plant), "axes": {"x_start": [2.5, 2.7]}}
    spec = sweep_from_dict("rebuilt", doc, "rebuilt.toml", tmp_path)
    (job,) = list(_jobs(spec, [0], engine))
    first = run_chunk(job)  # runs, and leaves this thread's engine cached for the file
    assert _errors(first) == [None, None]
    shutil.copyfile(faulty_fmu("nan"), plant)  # rebuilt at the same path
    with pytest.raises(UserError, match="not the file the sweep was planned with"):
        run_chunk(job)
    replanned = sweep_from_dict("rebuilt", doc, "rebuilt.toml", tmp_path)
    assert replanned.spec_hash() != spec.spec_hash()
    (job,) = list(_jobs(replanned, [0], engine))
    errors = _errors(run_chunk(job))  # the new file's runs, not the cached engine's old ones
    assert len(errors) == 2 and all("lastSuccessfulTime=nan" in str(e) for e in errors), errors


def _errors(result: object) -> list[object]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pq.read_table(pa.BufferReader(result.parquet))  # type: ignore[attr-defined]
    return list(table.column("error").to_pylist())
