"""Shared pytest configuration.

The `vcan` marker guards the HIL tests that need a SocketCAN ``vcan0`` interface. Locally they
skip when no ``vcan0`` exists; with ``--require-vcan`` (or ``UNSTICK_REQUIRE_VCAN=1``), which CI
uses inside the VM, a skipped ``vcan`` test is reported as a failure so CI cannot go green
without the HIL layer having run.

A few other tests skip when a tool they drive is missing (a C compiler, candump). With
``--fail-on-skip`` (or ``UNSTICK_FAIL_ON_SKIP=1``), which ``scripts/test`` passes, *every* skip is
a failure: the README's test command cannot pass with any part of the suite left out.
``--require-layer NAME`` (repeatable; ``scripts/test`` names every layer) fails the session
unless at least one test under ``tests/NAME`` ran and passed or failed — a layer that collects
nothing (moved, deselected, renamed) cannot go unnoticed either.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Generator
from pathlib import Path

import pytest

VCAN_CHANNEL = os.environ.get("UNSTICK_VCAN_CHANNEL", "vcan0")


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--require-vcan",
        action="store_true",
        default=os.environ.get("UNSTICK_REQUIRE_VCAN") == "1",
        help="turn a skipped `vcan` test into a failure (used by CI)",
    )
    parser.addoption(
        "--fail-on-skip",
        action="store_true",
        default=os.environ.get("UNSTICK_FAIL_ON_SKIP") == "1",
        help="turn every skipped test into a failure (used by scripts/test)",
    )
    parser.addoption(
        "--require-layer",
        action="append",
        default=[],
        metavar="NAME",
        help="fail unless tests under tests/NAME ran (repeatable; used by scripts/test)",
    )


_TESTS_DIR = Path(__file__).resolve().parent
_RAN: dict[str, int] = {}


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    if report.when == "call":
        layer = Path(report.fspath).resolve().relative_to(_TESTS_DIR).parts[0]
        _RAN[layer] = _RAN.get(layer, 0) + 1


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    missing = [n for n in session.config.getoption("--require-layer") if not _RAN.get(n)]
    if missing:
        print(f"\nrequired test layer(s) ran no test: {', '.join(missing)}")
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(
    item: pytest.Item, call: pytest.CallInfo[None]
) -> Generator[None, pytest.TestReport, None]:
    outcome = yield
    report: pytest.TestReport = outcome.get_result()  # type: ignore[attr-defined]
    if not report.skipped or hasattr(report, "wasxfail"):
        return
    if item.config.getoption("--fail-on-skip"):
        report.outcome = "failed"
        report.longrepr = f"test skipped although --fail-on-skip is set: {report.longrepr}"
    elif item.get_closest_marker("vcan") is not None and item.config.getoption("--require-vcan"):
        report.outcome = "failed"
        report.longrepr = f"vcan test skipped although --require-vcan is set: {report.longrepr}"


@pytest.fixture
def vcan_channel() -> str:
    """Name of an up SocketCAN interface; skips (or fails under --require-vcan) without one."""
    if not Path(f"/sys/class/net/{VCAN_CHANNEL}").exists():
        pytest.skip(f"no SocketCAN interface {VCAN_CHANNEL} (run under scripts/with-vcan)")
    return VCAN_CHANNEL


@pytest.fixture(scope="session")
def faulty_fmu(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., Path]:
    """``faulty_fmu(fault, start=2.0)``: the misbehaving FMI 3.0 test FMU of tests/faulty_fmu.py
    (the plant's own sources, its fmi3DoStep wrapped to misbehave as ``fault`` from the
    communication point ``start`` on), built once per session."""
    from faulty_fmu import build_faulty_fmu

    root = tmp_path_factory.mktemp("faulty-fmu")
    built: dict[tuple[str, float], Path] = {}

    def get(fault: str, start: float = 2.0) -> Path:
        if (fault, start) not in built:
            built[fault, start] = build_faulty_fmu(fault, root, start)
        return built[fault, start]

    return get
