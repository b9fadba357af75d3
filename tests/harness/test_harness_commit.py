"""A run's outputs are committed together or not at all (docs/spec.md §7), and a file that
cannot be written is one line naming it: the rows file, the figure, ``summary.json`` and the CAN
log are written in a staging directory inside ``--out`` and renamed into place when the command
has finished; a run that fails -- at its first step or its last, in a command of several runs --
leaves the output directory as it was. A full disk is a real one: a 1 MiB tmpfs (the tests run
as root, as CI does)."""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
import unstick
from unstick.cli import host as cli
from unstick.errors import UnstickError, UserError
from unstick.output.staging import Staging
from unstick.runs import FileRuns, run_to_files


def run_main(args: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = cli.main(args)
    return rc, out.getvalue(), err.getvalue()


def one_line(rc: int, err: str, *needles: str) -> str:
    lines = err.splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("unstick: error: "), (rc, err)
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def listing(out: Path) -> list[str]:
    """Everything in ``out``, hidden files and directories included."""
    return sorted(str(p.relative_to(out)) for p in out.rglob("*")) if out.exists() else []


#: a scenario whose plant fails at its first step (the FMU's event search budget: docs/spec.md §4)
FAILING = {"plant": {"w_amplitude": 5, "w_omega": 1e5}, "step": 10, "stop_time": 20}


def test_a_failed_run_of_several_commits_none_of_them(tmp_path: Path) -> None:
    """paper-spring completes, then the second run fails: the first one's rows, figure and CAN
    log are not committed either, and no summary.json is written."""
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(FAILING))
    out = tmp_path / "out"
    out.mkdir()
    how = FileRuns(out=out, transport="virtual", stop_time=None, progress=False)
    with pytest.raises(UserError, match="plant \\(FMU\\) error"):
        run_to_files(["paper-spring", str(bad)], how)
    assert listing(out) == []
    # and the same command with a good second run commits all of it at once
    run_to_files(["paper-spring", "paper-throttle"], how)
    runs = [
        f"{n}{x}" for n in ("paper-spring", "paper-throttle") for x in (".csv", ".png", ".can.log")
    ]
    assert listing(out) == [*sorted(runs), "summary.json"]
    assert [s["scenario"] for s in json.loads((out / "summary.json").read_text())] == [
        "paper-spring",
        "paper-throttle",
    ]


def test_a_directory_in_the_way_is_named_before_the_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def refuse(*_a: object, **_k: object) -> None:
        raise AssertionError("the run started")

    monkeypatch.setattr("unstick.cosim.session.RunSession.run", refuse)
    out = tmp_path / "out"
    (out / "paper-spring.can.log").mkdir(parents=True)
    rc, _o, err = run_main(["run", "paper-spring", "--transport", "virtual", "--out", str(out)])
    one_line(rc, err, str(out / "paper-spring.can.log"), "a directory of that name is in the way")
    assert listing(out) == ["paper-spring.can.log"]


def test_a_killed_runs_staging_directory_is_removed_by_the_next_run(tmp_path: Path) -> None:
    """SIGKILL leaves the staging directory behind; the next run that locks the directory (no
    other run can be writing there) removes it."""
    out = tmp_path / "out"
    stale = out / ".unstick-stage-dead0000"
    stale.mkdir(parents=True)
    (stale / "paper-spring.csv").write_text("half")
    rc, _o, err = run_main(["run", "paper-spring", "--transport", "sil", "--out", str(out),
                            "--no-plot", "--stop-time", "1"])  # fmt: skip
    assert rc == 0, err
    assert listing(out) == ["paper-spring.csv", "summary.json"]


def test_a_live_api_writes_staging_directory_survives_a_run_in_the_same_directory(
    tmp_path: Path,
) -> None:
    """The API's writes (RunResult.write, unstick.run(can_log=...), export) stage without the
    directory's lock: a CLI run that locks the directory meanwhile must not take their staging
    directory for a killed run's. A killed run's (its lock file there, no one holding it) is
    still removed."""
    out = tmp_path / "out"
    dead = out / ".unstick-stage-dead0001"
    dead.mkdir(parents=True)
    (dead / ".lock").write_text("")  # its owner is gone: no flock on it
    with Staging(out) as live:
        (live.dir / "mine.txt").write_text("staged by the API")
        rc, _o, err = run_main(["run", "paper-spring", "--transport", "sil", "--out", str(out),
                                "--no-plot", "--stop-time", "1"])  # fmt: skip
        assert rc == 0, err
        assert live.dir.is_dir() and not dead.exists()
    assert listing(out) == ["mine.txt", "paper-spring.csv", "summary.json"]


# ---- a full disk -----------------------------------------------------------------------------
@pytest.fixture
def full_disk(tmp_path: Path) -> Iterator[Path]:
    """A 1 MiB tmpfs: a run of 2·10^5 steps does not fit on it."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mnt)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 0, f"these tests mount a tmpfs (root, as in CI): {r.stderr.strip()}"
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_a_full_disk_is_one_line_naming_the_file(full_disk: Path, fmt: str) -> None:
    out = full_disk / "out"
    args = ["run", "paper-spring", "--transport", "sil", "--out", str(out), "--format", fmt]
    rc, stdout, err = run_main([*args, "--stop-time", "2000", "--no-plot", "--no-progress"])
    one_line(rc, err, f"{out / 'paper-spring'}.{fmt}: cannot write it (No space left on device)")
    assert stdout == "" and listing(out) == []
    assert os.statvfs(full_disk).f_bfree == os.statvfs(full_disk).f_blocks  # all space back


def test_a_full_disk_in_the_python_api(full_disk: Path) -> None:
    res = unstick.run("paper-spring", stop_time=2000)
    with pytest.raises(UserError, match=r"paper-spring\.csv: cannot write it \(No space left"):
        res.write(full_disk / "api", plot=False)
    assert listing(full_disk / "api") == []


# ---- the Python API raises UnstickError -------------------------------------------------------
@pytest.mark.parametrize("bad", [None, 42, 2.5, b"paper-spring", ["paper-spring"]])
def test_run_refuses_what_is_not_a_scenario(bad: object) -> None:
    with pytest.raises(UserError, match="scenario must be a shipped scenario name"):
        unstick.run(bad)  # type: ignore[arg-type]


def test_run_refuses_bad_transport_and_names() -> None:
    with pytest.raises(UserError, match="transport must be a string"):
        unstick.run("paper-spring", 5)  # type: ignore[arg-type]
    with pytest.raises(UserError, match="unknown scenario"):
        unstick.run("no\0such")
    with pytest.raises(UserError, match="unknown scenario"):
        unstick.run("")


def test_a_can_log_with_a_suffix_python_can_cannot_write(tmp_path: Path) -> None:
    with pytest.raises(UserError, match=r"cannot write the CAN log 'x\.xyz'.*\.xyz"):
        unstick.run("paper-spring", "virtual", can_log=tmp_path / "x.xyz", stop_time=1)
    assert listing(tmp_path) == []


def test_a_can_log_that_is_a_directory(tmp_path: Path) -> None:
    (tmp_path / "log.log").mkdir()
    with pytest.raises(UserError, match=r"log\.log: cannot write it \(a directory"):
        unstick.run("paper-spring", "virtual", can_log=tmp_path / "log.log", stop_time=1)
    assert listing(tmp_path) == ["log.log"]


def test_a_can_log_is_written_only_by_a_completed_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    log = tmp_path / "run.log"
    res = unstick.run("paper-spring", "virtual", can_log=log, stop_time=1)
    lines = log.read_text().splitlines()
    assert len(lines) >= 3 * res.steps  # SimTime, PlantState, ImpulseCmd per step at least
    assert listing(tmp_path) == ["run.log"]
    log.unlink()

    def fail(*_a: object, **_k: object) -> None:  # at the impulse, t = 3.15 s: mid-run
        raise UserError("the plant failed mid-run")

    monkeypatch.setattr("unstick.cosim.recorder.Recorder.add_impulse", fail)
    with pytest.raises(UserError, match="mid-run"):
        unstick.run("paper-spring", "virtual", can_log=log, stop_time=5)
    assert listing(tmp_path) == []


@pytest.mark.parametrize("kind", ["a-file", "under-a-file", "read-only", "not-a-path"])
def test_write_to_a_bad_path_is_an_unstick_error(tmp_path: Path, kind: str) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    target: object = {
        "a-file": blocker,
        "under-a-file": blocker / "sub",
        "read-only": Path("/sys/kernel/unstick"),
        "not-a-path": 42,
    }[kind]
    res = unstick.run("paper-spring", stop_time=1)
    with pytest.raises(UnstickError) as exc:
        res.write(target, plot=False)  # type: ignore[arg-type]
    assert isinstance(exc.value, UserError)
    assert str(target) in str(exc.value)
    assert blocker.read_text() == "x"


def test_a_scenario_named_twice_is_refused_before_any_file(tmp_path: Path) -> None:
    """Two runs of one name would write the same files in the staging directory: the second
    would replace the first's rows and figure in silence."""
    out = tmp_path / "out"
    how = FileRuns(out=out, transport="sil", stop_time=1.0, progress=False, plot=False)
    with pytest.raises(UserError, match="'paper-spring' named twice"):
        run_to_files(["paper-spring", "paper-spring"], how)
    assert listing(out) == []


def test_staging_refuses_two_files_of_one_name_before_any_file(tmp_path: Path) -> None:
    """The guarantee behind the scenario check above, for every command that stages files."""
    out = tmp_path / "out"
    taken_twice = "two files of this command would take this name"
    with pytest.raises(UnstickError, match=taken_twice), Staging(out) as stage:
        stage.check(["a.csv", "summary.json", "a.csv"])
    assert listing(out) == []
