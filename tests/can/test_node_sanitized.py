"""The C ECU node under AddressSanitizer + UBSan: the CMake target unstick_fuzz_node
(UNSTICK_SANITIZE=ON; tests/can/fuzz_node.c states the invariants it checks), fixed seeds."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def fuzz_exe(tmp_path_factory: pytest.TempPathFactory) -> Path:
    assert shutil.which("cmake") or Path(sys.executable).with_name("cmake").exists()
    cmake = shutil.which("cmake") or str(Path(sys.executable).with_name("cmake"))
    build = tmp_path_factory.mktemp("sanitize")
    subprocess.run(
        [cmake, "-S", str(ROOT), "-B", str(build), "-DUNSTICK_SANITIZE=ON"],
        check=True,
        capture_output=True,
    )
    subprocess.run(
        [cmake, "--build", str(build), "-j2", "--target", "unstick_fuzz_node"],
        check=True,
        capture_output=True,
    )
    exe = build / "c_controller" / "can" / "unstick_fuzz_node"
    nm = subprocess.run(["nm", str(exe)], capture_output=True, text=True, check=True).stdout
    assert "__asan_init" in nm and "__ubsan_handle" in nm  # really the sanitized build
    return exe


def _run(exe: Path, *args: str) -> list[str]:
    res = subprocess.run(
        [str(exe), *args], capture_output=True, text=True, timeout=120, check=False
    )
    assert res.returncode == 0, res.stdout + res.stderr
    return res.stdout.split()


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_frames_keep_the_invariants(fuzz_exe: Path, seed: int) -> None:
    ok, answers, fires = _run(fuzz_exe, "mixed", str(seed), "100000")
    assert ok == "ok"
    assert int(answers) > 1000 and int(fires) > 0  # the valid path was exercised too


def test_a_million_random_frames_fire_nothing_and_are_all_counted(fuzz_exe: Path) -> None:
    ok, frames, accepted, dropped, ignored, impulses, bad_crc = _run(
        fuzz_exe, "flood", "20261216", "1000000"
    )
    assert ok == "ok" and int(impulses) == 0
    assert int(frames) == 1_000_007 == int(accepted) + int(dropped) + int(ignored)
    # the flood reached the CRC check about 500 000 times (half the frames are 8 bytes at a
    # read id): 2^-16 per frame lets some 8 through, and none of them fired
    assert int(bad_crc) > 400_000


def test_replayed_windows_of_a_lock_step_run_never_fire(fuzz_exe: Path) -> None:
    """2 000 recorded genuine frames (1 000 steps of SimTime + PlantState); at each of the 1 000
    later steps every window of 1..3 of them, between two steps: never answered, the genuine
    step's answer and the ImpulseCount unchanged (fuzz_node.c, mode replay)."""
    ok, steps, windows, impulses = _run(fuzz_exe, "replay", "0", "2000")
    assert ok == "ok" and int(steps) == 1000
    assert int(windows) == 1000 * (2000 + 1999 + 1998)
    assert int(impulses) > 100  # the run fires: replays had impulses worth copying


def test_recorded_plant_states_injected_mid_step_never_fire(fuzz_exe: Path) -> None:
    """2 048 lock-step steps; at every step, between its SimTime and its PlantState, every window
    of 1..3 recorded PlantStates starting k·256 + j steps earlier (j = 0..2: counter 1..3 ahead,
    Seq repeating), and as many interleaved recorded frames: never answered, the genuine step's
    answer and the ImpulseCount unchanged (fuzz_node.c, mode midstep). The count of windows is
    derived by hand: sum over n of 3·k_n PlantState starts (k_n = n // 256 offsets, j = 0..2),
    each with 3 lengths, and as many stream windows."""
    ok, steps, windows, stuck, impulses = _run(fuzz_exe, "midstep", "0", "2048")
    assert ok == "ok" and int(steps) == 2048
    offsets = sum(n // 256 for n in range(2048))  # (n, k) pairs with n - 256 k >= 0
    assert int(windows) == offsets * 3 * 3 * 2
    assert int(stuck) > int(windows) // 8  # stuck samples were among those replayed
    assert int(impulses) > 100  # the run fires: replays had impulses worth copying
