"""Every command docs/performance.md names exists and runs with ``--quick``.

The convention (stated at the top of docs/performance.md): a *command* is an inline code span, or
a line of a fenced code block, whose text starts with ``python bench/`` -- optionally after
``VAR=value`` assignments and a ``scripts/with-vcan`` prefix. Each is run here as written plus
``--quick`` (which wins over size options), from the repository root, with the interpreter
running the tests; an ``--out``/``--json`` file is redirected into a temporary directory so that
the committed bench/results/ are never overwritten; the ``scripts/with-vcan`` prefix is dropped
(the host part of the script runs: without vcan0 the CAN bench measures its in-process path).
A command that exits non-zero, or does not finish within ``TIMEOUT_S``, fails its test; so does a
``bench/...`` path the document names that does not exist, and a ``##`` section without any
command.

The commands run in a pool of two workers (the CI machine has two cores), once per session.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "performance.md"
TIMEOUT_S = 300.0
WORKERS = 2
OUTPUT_OPTIONS = ("--out", "--json")
_COMMAND = re.compile(
    r"^(?:[A-Z_][A-Z0-9_]*=\S*\s+)*(?:scripts/with-vcan\s+)?python bench/[\w.-]+\.py(?:\s|$)"
)
_INLINE = re.compile(r"(?<!`)`([^`]+)`(?!`)")
_BENCH_PATH = re.compile(r"(?<![\w/.])bench/[\w./-]*[\w]")


def commands_in(text: str) -> list[str]:
    """The commands of a performance document, in order, each once (module docstring)."""
    candidates: list[str] = []
    prose: list[str] = []

    def flush() -> None:  # code spans may wrap over lines, never over a paragraph
        for para in re.split(r"\n\s*\n", "\n".join(prose)):
            candidates.extend(_INLINE.findall(para))
        prose.clear()

    fenced = False
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            if not fenced:  # a code block starts: the prose before it ends
                flush()
            fenced = not fenced
        elif fenced:
            candidates.append(line.strip())
        else:
            prose.append(line)
    flush()
    found: list[str] = []
    for cand in candidates:
        cand = " ".join(cand.split())  # a code span may wrap over lines
        if _COMMAND.match(cand) and cand not in found:
            found.append(cand)
    return found


def sections_without_command(text: str) -> list[str]:
    """``##`` headings whose section (up to the next ``##``) names no command."""
    missing = []
    parts = re.split(r"^## ", text, flags=re.MULTILINE)[1:]
    for part in parts:
        heading, _, body = part.partition("\n")
        if not commands_in(body):
            missing.append(heading.strip())
    return missing


def bench_paths_in(text: str) -> list[str]:
    """Every ``bench/...`` path the document mentions (scripts, C sources, results)."""
    return sorted({m.rstrip(".") for m in _BENCH_PATH.findall(text)})


@dataclass(frozen=True)
class Invocation:
    argv: list[str]
    env: dict[str, str]
    script: Path


def invocation(command: str, tmp: Path) -> Invocation:
    """How the test runs ``command``: argv (with ``--quick``, outputs redirected) and env."""
    words = shlex.split(command)
    env: dict[str, str] = {}
    while words and re.fullmatch(r"[A-Z_][A-Z0-9_]*=.*", words[0]):
        key, _, value = words.pop(0).partition("=")
        env[key] = value
    if words[:1] == ["scripts/with-vcan"]:
        words.pop(0)
    assert words[0] == "python", command
    args = words[1:]
    for i, word in enumerate(args):
        opt, eq, _value = word.partition("=")
        if opt in OUTPUT_OPTIONS:
            name = Path(_value if eq else args[i + 1]).name
            if eq:
                args[i] = f"{opt}={tmp / name}"
            else:
                args[i + 1] = str(tmp / name)
    return Invocation([sys.executable, *args, "--quick"], env, ROOT / args[0])


def run_key(inv: Invocation) -> tuple[str, ...]:
    """What a run depends on: argv and env without the output files (so the index's bare
    ``python bench/x.py`` and the section's ``python bench/x.py --json F`` run once)."""
    argv, skip = [], False
    for word in inv.argv:
        if skip:
            skip = False
            continue
        opt, eq, _ = word.partition("=")
        if opt in OUTPUT_OPTIONS:
            skip = not eq
            continue
        argv.append(word)
    return (*argv, *sorted(f"{k}={v}" for k, v in inv.env.items()))


@dataclass(frozen=True)
class Outcome:
    returncode: int | None  # None: timed out
    seconds: float
    output: str


def _run(inv: Invocation) -> Outcome:
    env = {**os.environ, "MPLBACKEND": "Agg", **inv.env}
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            inv.argv,
            cwd=ROOT,
            env=env,
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=TIMEOUT_S,
        )
    except subprocess.TimeoutExpired as exc:
        out = (exc.stdout or b"") + (exc.stderr or b"")
        text = out.decode(errors="replace") if isinstance(out, bytes) else str(out)
        return Outcome(None, time.perf_counter() - t0, text)
    return Outcome(proc.returncode, time.perf_counter() - t0, proc.stdout + proc.stderr)


DOC_TEXT = DOC.read_text(encoding="utf-8")
COMMANDS = commands_in(DOC_TEXT)


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Outcome]]:
    """Every command of the document run once with --quick, two at a time."""
    keys: dict[str, tuple[str, ...]] = {}
    runnable: dict[tuple[str, ...], Invocation] = {}
    for i, cmd in enumerate(COMMANDS):
        inv = invocation(cmd, tmp_path_factory.mktemp(f"cmd{i}"))
        if inv.script.is_file():
            keys[cmd] = run_key(inv)
            runnable.setdefault(keys[cmd], inv)
    with ThreadPoolExecutor(max_workers=WORKERS) as pool:
        by_key = dict(zip(runnable, pool.map(_run, runnable.values()), strict=True))
    yield {cmd: by_key[key] for cmd, key in keys.items()}
    for key, res in sorted(by_key.items(), key=lambda kv: -kv[1].seconds):
        print(f"{res.seconds:6.1f} s  {' '.join(key[1:])}")


def test_the_document_names_commands() -> None:
    assert len(COMMANDS) >= 5, COMMANDS


def test_every_section_names_a_command() -> None:
    assert sections_without_command(DOC_TEXT) == []


@pytest.mark.parametrize("path", bench_paths_in(DOC_TEXT))
def test_named_bench_path_exists(path: str) -> None:
    assert (ROOT / path).exists(), f"docs/performance.md names {path}, which does not exist"


@pytest.mark.parametrize("command", COMMANDS)
def test_command_runs_quick(command: str, outcomes: dict[str, Outcome]) -> None:
    script = invocation(command, Path("/nonexistent")).script
    assert script.is_file(), f"docs/performance.md names {script.relative_to(ROOT)}: missing"
    res = outcomes[command]
    assert res.returncode is not None, (
        f"`{command} --quick` did not finish within {TIMEOUT_S:g} s:\n{res.output[-3000:]}"
    )
    assert res.returncode == 0, (
        f"`{command} --quick` exited {res.returncode}:\n{res.output[-3000:]}"
    )


# The convention itself, on a document made here (so that the test above cannot pass vacuously
# because the extraction stopped finding commands).
SAMPLE = """\
# Title
## A
Run `python bench/a.py --steps 5
--out bench/results/a.json` and `pytest -x` (not a command).
## B
```
python bench/b.py --json=bench/results/b.json
UNSTICK_X=1 scripts/with-vcan python bench/c.py
valgrind ./x
```
## C
Only prose, `unstick demo`, `python bench/<name>.py …` and bench/missing.c; a stray ` here

must not pair with a later one: `python bench/d.py`.
"""


def test_convention_extracts_inline_and_fenced_commands() -> None:
    assert commands_in(SAMPLE) == [
        "python bench/a.py --steps 5 --out bench/results/a.json",
        "python bench/b.py --json=bench/results/b.json",
        "UNSTICK_X=1 scripts/with-vcan python bench/c.py",
        "python bench/d.py",
    ]
    assert sections_without_command(SAMPLE.replace("`python bench/d.py`", "")) == ["C"]
    assert bench_paths_in(SAMPLE) == [
        "bench/a.py",
        "bench/b.py",
        "bench/c.py",
        "bench/d.py",
        "bench/missing.c",
        "bench/results/a.json",
        "bench/results/b.json",
    ]


def test_invocation_redirects_outputs_and_adds_quick(tmp_path: Path) -> None:
    a, b, c, _ = (invocation(cmd, tmp_path) for cmd in commands_in(SAMPLE))
    assert a.argv == [
        sys.executable, "bench/a.py", "--steps", "5", "--out", str(tmp_path / "a.json"), "--quick"
    ]  # fmt: skip
    assert b.argv[-2:] == [f"--json={tmp_path / 'b.json'}", "--quick"]
    assert c.env == {"UNSTICK_X": "1"} and c.argv[1] == "bench/c.py"
    assert c.script == ROOT / "bench" / "c.py"


def test_runs_differing_only_in_output_files_are_one_run(tmp_path: Path) -> None:
    bare = invocation("python bench/a.py --steps 5", tmp_path)
    out = invocation("python bench/a.py --steps 5 --out bench/results/a.json", tmp_path)
    eq = invocation("python bench/a.py --json=x.json --steps 5", tmp_path)
    assert run_key(bare) == run_key(out) == run_key(eq)
    assert run_key(bare) != run_key(invocation("python bench/a.py --steps 6", tmp_path))


def test_a_failing_or_missing_command_is_caught(tmp_path: Path) -> None:
    fails = tmp_path / "fails.py"
    fails.write_text("import sys\nsys.exit(3)\n")
    res = _run(Invocation([sys.executable, str(fails), "--quick"], {}, fails))
    assert res.returncode == 3
    gone = invocation("python bench/no_such_bench_here.py", tmp_path)
    assert not gone.script.exists()
