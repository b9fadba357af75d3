"""The Python E2E receiver (unstick.can.e2e) and the C one (c_controller/can/src/can_e2e.c, built
here through cffi with UBSan) give the same verdict on every frame of random streams: genuine
sequences with losses, repeats, replays, restarts and corrupted frames, all mixed."""

from __future__ import annotations

import importlib.util
import random
import sys
from pathlib import Path
from types import ModuleType

import cffi
import pytest
from unstick.can import e2e

ROOT = Path(__file__).resolve().parents[2]
CAN = ROOT / "c_controller" / "can"

CDEF = """
typedef struct { uint8_t last; uint8_t candidate; uint8_t run; uint8_t flags; } unstick_e2e_rx_t;
int unstick_e2e_rx_init(unstick_e2e_rx_t *rx);
int unstick_e2e_check(unstick_e2e_rx_t *rx, uint16_t data_id, const uint8_t *frame, size_t len,
                      const uint8_t *implicit, size_t implicit_len);
int unstick_e2e_protect(uint16_t data_id, uint8_t frame[8], uint8_t counter,
                        const uint8_t *implicit, size_t implicit_len);
#define UNSTICK_E2E_OK 0
#define UNSTICK_E2E_ERR_LENGTH ...
#define UNSTICK_E2E_ERR_CRC ...
#define UNSTICK_E2E_ERR_REPEATED ...
#define UNSTICK_E2E_ERR_WINDOW ...
"""


@pytest.fixture(scope="module")
def c_e2e(tmp_path_factory: pytest.TempPathFactory) -> ModuleType:
    ffi = cffi.FFI()
    ffi.cdef(CDEF)
    san = ["-fsanitize=undefined", "-fno-sanitize-recover=all"]
    ffi.set_source(
        "_unstick_e2e_xcheck",
        '#include "unstick/can_e2e.h"\n',
        sources=[str(CAN / "src" / "can_e2e.c")],
        include_dirs=[str(CAN / "include")],
        extra_compile_args=["-std=c99", "-O1", *san],
        extra_link_args=san,
    )
    so = ffi.compile(tmpdir=str(tmp_path_factory.mktemp("e2e_xcheck")), verbose=False)
    spec = importlib.util.spec_from_file_location("_unstick_e2e_xcheck", so)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["_unstick_e2e_xcheck"] = mod
    spec.loader.exec_module(mod)
    return mod


def stream(rng: random.Random, data_id: int, n: int) -> list[bytes]:
    """Genuine frames with every kind of trouble mixed in."""
    out: list[bytes] = []
    history: list[bytes] = []
    c = rng.randrange(256)
    while len(out) < n:
        r = rng.random()
        if r < 0.55:  # next in sequence, maybe after losses
            c = (c + 1 + (rng.randrange(6) if rng.random() < 0.2 else 0)) % 256
            f = e2e.protect(data_id, rng.randbytes(8), c)
            history.append(f)
            out.append(f)
        elif r < 0.65 and history:  # replay of 1..3 recorded frames
            i = rng.randrange(len(history))
            out.extend(history[i : i + rng.randint(1, 3)])
        elif r < 0.72:  # restart: counter from 0, or a random place
            c = 0 if rng.random() < 0.5 else rng.randrange(256)
            f = e2e.protect(data_id, rng.randbytes(8), c)
            history.append(f)
            out.append(f)
        elif r < 0.8 and out:  # repeat the last frame
            out.append(out[-1])
        elif r < 0.9:  # corrupted genuine frame, or pure noise
            f = bytearray(e2e.protect(data_id, rng.randbytes(8), (c + 1) % 256))
            f[rng.randrange(8)] ^= 1 << rng.randrange(8)
            out.append(bytes(f) if rng.random() < 0.7 else rng.randbytes(8))
        elif r < 0.95:  # a run of 4-6 consecutive counters far away (resync candidates)
            base = (c + rng.randint(4, 252)) % 256
            for k in range(rng.randint(3, 6)):
                f = e2e.protect(data_id, rng.randbytes(8), (base + k) % 256)
                history.append(f)
                out.append(f)
        else:  # wrong length, or another data id's frame
            out.append(
                rng.randbytes(rng.choice([0, 3, 7, 9]))
                if rng.random() < 0.5
                else e2e.protect(data_id ^ 0x10, rng.randbytes(8), (c + 1) % 256)
            )
    return out


@pytest.mark.parametrize("seed", range(8))
def test_same_verdict_on_random_streams(c_e2e: ModuleType, seed: int) -> None:
    ffi, lib = c_e2e.ffi, c_e2e.lib
    verdict = {
        lib.UNSTICK_E2E_OK: e2e.E2eStatus.OK,
        lib.UNSTICK_E2E_ERR_LENGTH: e2e.E2eStatus.BAD_LENGTH,
        lib.UNSTICK_E2E_ERR_CRC: e2e.E2eStatus.BAD_CRC,
        lib.UNSTICK_E2E_ERR_REPEATED: e2e.E2eStatus.REPEATED,
        lib.UNSTICK_E2E_ERR_WINDOW: e2e.E2eStatus.OUT_OF_WINDOW,
    }
    rng = random.Random(seed)
    data_id = rng.choice([0x100, 0x108, 0x110, 0x120, 0x130])
    crx = ffi.new("unstick_e2e_rx_t *")
    assert lib.unstick_e2e_rx_init(crx) == 0
    prx = e2e.E2eReceiver(data_id)
    seen = set()
    for i, f in enumerate(stream(rng, data_id, 8_000)):
        got_c = verdict[lib.unstick_e2e_check(crx, data_id, f, len(f), ffi.NULL, 0)]
        got_py = prx.check(f)
        assert got_c is got_py, (seed, i, f.hex())
        seen.add(got_py)
    assert seen == set(e2e.E2eStatus)  # every verdict occurred


def test_c_protect_equals_python(c_e2e: ModuleType) -> None:
    ffi, lib = c_e2e.ffi, c_e2e.lib
    rng = random.Random(1)
    for _ in range(2000):
        data_id, counter, data = rng.randrange(0x800), rng.randrange(256), rng.randbytes(8)
        buf = ffi.new("uint8_t[8]", data)
        assert lib.unstick_e2e_protect(data_id, buf, counter, ffi.NULL, 0) == 0
        assert bytes(buf) == e2e.protect(data_id, data, counter)


@pytest.mark.parametrize("seed", range(3))
def test_same_verdict_with_implicit_time(c_e2e: ModuleType, seed: int) -> None:
    """PlantState-like streams protected with the TimeUs of a step, checked against the time the
    receiver expects (equal most of the time, another step's or none otherwise): C and Python
    agree on every frame, and a frame passes only with the time it was protected with."""
    ffi, lib = c_e2e.ffi, c_e2e.lib
    rng = random.Random(100 + seed)
    crx = ffi.new("unstick_e2e_rx_t *")
    assert lib.unstick_e2e_rx_init(crx) == 0
    prx = e2e.E2eReceiver(0x110)
    c, oks, bad = 0, 0, 0
    for n in range(3000):
        t = 10_000 * (n + 1)
        sent = t if rng.random() < 0.8 else rng.choice([None, t + 10_000 * 256, t + 1])
        want = t if rng.random() < 0.9 else None
        c = (c + 1) % 256
        imp = b"" if sent is None else e2e.time_implicit(sent)
        f = e2e.protect(0x110, rng.randbytes(8), c, implicit=imp)
        exp = b"" if want is None else e2e.time_implicit(want)
        cbuf = ffi.new("uint8_t[5]", exp) if exp else ffi.NULL
        got_c = lib.unstick_e2e_check(crx, 0x110, f, 8, cbuf, len(exp))
        got_py = prx.check(f, implicit=exp)
        assert (got_c == lib.UNSTICK_E2E_OK) == (got_py is e2e.E2eStatus.OK), (seed, n)
        assert (got_c == lib.UNSTICK_E2E_ERR_CRC) == (got_py is e2e.E2eStatus.BAD_CRC), (seed, n)
        if imp != exp:
            assert got_py is e2e.E2eStatus.BAD_CRC  # none of these pairs is blind to the CRC
            bad += 1
        else:
            oks += got_py is e2e.E2eStatus.OK
    assert oks > 1500 and bad > 300  # both paths exercised
