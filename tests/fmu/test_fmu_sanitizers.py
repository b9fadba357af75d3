"""The C drivers of the FMU sources, built by CMake (fmu_src as its own project) under ASan +
UBSan with -Werror, and run: fmu_driver.c through the FMI 2.0 functions, model_driver.c on the
model alone (its event hook against closed forms), quiet_driver.c (the quiet step against the
full step, in lock step, on random runs)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def sanitized_build(tmp_path_factory: pytest.TempPathFactory) -> Path:
    cmake = shutil.which("cmake")
    assert cmake is not None, "cmake is required to build the FMU's C drivers"
    build = tmp_path_factory.mktemp("fmu-sanitize")
    configure = [
        cmake,
        "-S",
        str(ROOT / "fmu_src"),
        "-B",
        str(build),
        "-DUNSTICK_SANITIZE=ON",
        "-DCMAKE_BUILD_TYPE=Debug",
        f"-DPython3_EXECUTABLE={sys.executable}",
    ]
    subprocess.run(configure, check=True, capture_output=True, text=True)
    targets = ["--target", "fmu_driver", "fmu_model_driver", "fmu_quiet_driver"]
    subprocess.run(
        [cmake, "--build", str(build), "-j2", *targets], check=True, capture_output=True, text=True
    )
    return build


def _run(exe: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1", UBSAN_OPTIONS="print_stacktrace=1")
    run = subprocess.run([str(exe)], capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert "OK: 0 failure(s)" in run.stdout
    return run


def test_fmu_sources_clean_under_sanitizers(sanitized_build: Path) -> None:
    run = _run(sanitized_build / "fmu_driver")
    assert "stuck at x=-0.5" in run.stdout  # logEvents reached the logger


def test_model_event_hook_under_sanitizers(sanitized_build: Path) -> None:
    run = _run(sanitized_build / "fmu_model_driver")
    assert "breakaway" in run.stdout  # the model relays solver events to fmu_log


def test_the_quiet_step_is_the_full_step_under_sanitizers(sanitized_build: Path) -> None:
    run = _run(sanitized_build / "fmu_quiet_driver")
    steps, quiet, declined = (int(w.strip(",")) for w in run.stdout.split()[1:6:2])
    assert steps == quiet + declined and quiet > steps // 4 and declined > steps // 20, run.stdout
