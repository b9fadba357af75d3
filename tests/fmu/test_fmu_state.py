"""FMU state: get/set and serialization give bit-identical continuations, also in a new
instance; a foreign blob is rejected with fmi2Error."""

from __future__ import annotations

import math
import shutil
import struct
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from fmpy.fmi1 import FMICallException
from fmu_stepping import step_to
from unstick.fmi import fmu_path
from unstick.plant import Plant, PlantError

ROOT = Path(__file__).resolve().parents[2]

PARAMS = {"x_start": 2.0, "w_amplitude": 1.6, "w_omega": 1.7, "b": 0.05}


def _continue(plant, t_end: float) -> tuple[float, ...]:
    plant.set_inputs(u=0.1)
    step_to(plant, t_end, 0.05)
    o = plant.outputs()
    return (o.x, o.v, o.mode, o.friction, o.energy, o.stick_events, o.impulses_applied)


def test_saved_state_continues_bit_identically(make_plant) -> None:
    plant = make_plant(**PARAMS)
    step_to(plant, 1.5, 0.1)
    plant.apply_impulse(0.3)
    plant.do_step(plant.time, 0.1)
    blob = plant.save_state()
    t_saved = plant.time
    first = _continue(plant, 9.0)
    plant.restore_state(blob)
    assert plant.time == t_saved
    second = _continue(plant, 9.0)
    other = make_plant()  # a fresh instance with default parameters
    other.restore_state(blob)
    third = _continue(other, 9.0)
    assert first == second == third  # bit-identical
    assert first[6] == 1


def test_foreign_state_rejected(make_plant, fmu_file) -> None:
    log: list[tuple[str, str, str]] = []
    plant = make_plant(log=log, **PARAMS)
    blob = bytearray(plant.save_state())
    before = plant.outputs()
    bad = bytes(blob[:24]) + b"\0" * 4 + bytes(blob[28:])  # clobber the FMU magic
    with pytest.raises(PlantError) as err:
        plant.restore_state(bad)
    assert "not a FrictionOscillator state" in str(err.value)
    with pytest.raises(PlantError):
        plant.restore_state(bytes(blob[:-8]))  # truncated
    assert plant.outputs() == before
    # the raw FMI call through fmpy reports fmi2Error as well
    fmu = plant.slave
    with pytest.raises(FMICallException):
        fmu.deSerializeFMUstate(b"definitely not a state")


def _tamper(blob: bytes, offset: int, fmt: str, value: float | int) -> bytes:
    out = bytearray(blob)
    struct.pack_into(fmt, out, offset, value)
    return bytes(out)


# Serialized FMU state (fmu_src/fmi2/fmi2_cs.c): four uint32 (magic, version, size, FMI state
# machine state: one bit of 1 instantiated, 2 initialization mode, 4 step complete, 8 step failed,
# 16 terminated), then the model's plain data, which begins with the parameter m (double).
# Version 4 (MODEL_STATE_VERSION, fmu_src/FrictionOscillator/model.h): the solver state with the
# Zeno tail and the segment cache.
FOREIGN = [
    ("machine state: every bit", 12, "<I", 0xFFFFFFFF),
    ("machine state: two states at once", 12, "<I", 1 | 4),
    ("machine state: instantiated, model initialized", 12, "<I", 1),
    ("mass m = -1", 16, "<d", -1.0),
    ("mass m = NaN", 16, "<d", math.nan),
]


@pytest.mark.parametrize(("what", "offset", "fmt", "value"), FOREIGN, ids=[f[0] for f in FOREIGN])
def test_corrupted_state_rejected(make_plant, what: str, offset: int, fmt: str, value) -> None:
    plant = make_plant(**PARAMS)
    step_to(plant, 1.0, 0.1)
    fmu = plant.slave
    state = fmu.getFMUstate()
    blob = bytes(fmu.serializeFMUstate(state))
    fmu.freeFMUstate(state)
    assert struct.unpack_from("<3I", blob) == (0x46524F53, 4, len(blob) - 16)  # layout above
    before = plant.outputs()
    bad = _tamper(blob, offset, fmt, value)
    with pytest.raises(FMICallException):
        restored = fmu.deSerializeFMUstate(bad)
        try:
            fmu.setFMUstate(restored)
        finally:
            fmu.freeFMUstate(restored)
    assert plant.outputs() == before  # nothing restored
    with pytest.raises(FMICallException):
        fmu.enterInitializationMode()  # still stepping: the state machine was not corrupted
    plant.do_step(plant.time, 0.1)  # and usable


def test_state_with_an_overflowing_output_rejected(make_plant, layout: dict[str, int]) -> None:
    """Every state the FMU produces has finite outputs (initialization and each step check them), so
    a step in which a stuck mass holds need not check them again; a foreign state that breaks this
    is rejected when it is set. Here the mass slides at |x| > 1 (x_start = 0, v_start = 3: x(1) =
    -1 + cos 1 + 3 sin 1 = 2.06) and k, each derived check passing at x_start = x0, is made
    1.7e308: the energy 0.5 k x^2 overflows (the caches, which k contradicts, dropped)."""
    log: list[tuple[str, str, str]] = []
    plant = make_plant(log=log, x_start=0.0, v_start=3.0)
    step_to(plant, 1.0, 0.1)
    x = plant.outputs().x
    assert x == pytest.approx(-1.0 + math.cos(1.0) + 3.0 * math.sin(1.0), rel=1e-12)
    assert 0.5 * 1.7e308 * x * x == math.inf
    fmu = plant.slave
    state = fmu.getFMUstate()
    blob = bytes(fmu.serializeFMUstate(state))
    fmu.freeFMUstate(state)
    before = plant.outputs()
    assert len(blob) == layout["size"]
    bad = _tamper(blob, layout["par.k"], "<d", 1.7e308)
    # and the segment and event caches (built with the old k) out of use: a state without them
    # is valid
    bad = _tamper(bad, layout["seg_valid"], "<i", 0)
    bad = _tamper(bad, layout["ev.valid"], "<i", 0)
    with pytest.raises(FMICallException):
        restored = fmu.deSerializeFMUstate(bad)
        try:
            fmu.setFMUstate(restored)
        finally:
            fmu.freeFMUstate(restored)
    assert any("FMU state rejected: the energy output overflows" in line[-1] for line in log), log
    assert plant.outputs() == before
    plant.do_step(plant.time, 0.1)


#: Members of the serialized state (fmu_glue.h: FmuSavedState, the header and then the Model)
#: whose byte offsets the tests below take from the C layout itself.
MEMBERS = {
    "seg_valid": "model.ss.seg_valid",
    "seg.t0": "model.ss.seg.t0",
    "seg.Fs": "model.ss.seg.Fs",
    "ev.valid": "model.ss.ev.valid",
    "ev.g": "model.ss.ev.g",
    "ev.dg": "model.ss.ev.dg",
    "ev.dx": "model.ss.ev.dx",
    "ev.v": "model.ss.ev.v",
    "inputs_dirty": "model.inputs_dirty",
    "in.u.value": "model.in.u.value",
    "par.k": "model.par.k",
}


@pytest.fixture(scope="session")
def layout(tmp_path_factory: pytest.TempPathFactory) -> dict[str, int]:
    """Byte offsets of MEMBERS and the size of a serialized state (key "size"): offsetof and
    sizeof on FmuSavedState, compiled from the FMU's own headers by the host C compiler (the
    ABI the native FMU is built for)."""
    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc, "a host C compiler is required"
    work = tmp_path_factory.mktemp("state-layout")
    prints = "".join(
        f'    printf("{name} %lu\\n", (unsigned long)offsetof(FmuSavedState, {member}));\n'
        for name, member in MEMBERS.items()
    )
    (work / "layout.c").write_text(
        '#include <stdio.h>\n#include "fmu_glue.h"\nint main(void)\n{\n'
        '    printf("size %lu\\n", (unsigned long)sizeof(FmuSavedState));\n'
        f"{prints}    return 0;\n}}\n"
    )
    exe = work / "layout"
    subprocess.run(
        [cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
        + [f"-I{ROOT / 'fmu_src' / d}" for d in ("common", "FrictionOscillator")]
        + [str(work / "layout.c"), "-o", str(exe)],
        check=True,
    )
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    return {name: int(offset) for name, offset in (line.split() for line in out.splitlines())}


def _flip_lowest_bit(blob: bytes, offset: int) -> bytes:
    """The double at offset one ulp off (its lowest mantissa bit flipped)."""
    out = bytearray(blob)
    out[offset] ^= 1  # little-endian: the first byte holds the lowest bits
    return bytes(out)


#: The FMU state of each standard: its name for fmiXDeserializeFMUState (which checks the state,
#: as fmiXSetFMUState does) and fmpy's for the calls.
VERSIONS = {
    2: (
        "fmi2DeSerializeFMUstate",
        "getFMUstate",
        "setFMUstate",
        "freeFMUstate",
        "serializeFMUstate",
        "deSerializeFMUstate",
    ),
    3: (
        "fmi3DeserializeFMUState",
        "getFMUState",
        "setFMUState",
        "freeFMUState",
        "serializeFMUState",
        "deserializeFMUState",
    ),
}

# A state that the rest of it contradicts: (what, member, tamper, the reason logged). The state is
# the one of test_corrupted_state_rejected at t = 1: the mass stuck (mode 0), its segment cache
# built (seg_valid = 1), the inputs used by the last step (inputs_dirty = 0). Stuck, the friction
# output is computed from the cache: a NaN there must be reported as the cache it is, not as an
# overflowing friction output.
CACHE = "a segment cache that contradicts the state saved with it"
EVENTS = "an event cache that contradicts the state saved with it"
INCONSISTENT = [
    ("event cache g one ulp off", "ev.g", _flip_lowest_bit, EVENTS),
    ("event cache dg one ulp off", "ev.dg", _flip_lowest_bit, EVENTS),
    ("event cache v = 5e-324 (stuck: 0)", "ev.v", _flip_lowest_bit, EVENTS),
    ("seg_valid = 2", "seg_valid", lambda b, o: _tamper(b, o, "<i", 2), CACHE),
    ("cached t0 one ulp off", "seg.t0", _flip_lowest_bit, CACHE),
    ("cached Fs one ulp off", "seg.Fs", _flip_lowest_bit, CACHE),
    (
        "cached Fs = NaN (the stuck friction's)",
        "seg.Fs",
        lambda b, o: _tamper(b, o, "<d", math.nan),
        CACHE,
    ),
    (
        "u = NaN with inputs_dirty = 0",
        "in.u.value",
        lambda b, o: _tamper(b, o, "<d", math.nan),
        "non-finite inputs marked as used by a step",
    ),
]


@pytest.fixture(params=sorted(VERSIONS), ids=lambda v: f"fmi{v}")
def stuck_plant(
    request: pytest.FixtureRequest,
) -> Iterator[tuple[Plant, list[str], tuple[str, ...]]]:
    log: list[str] = []
    plant = Plant(
        fmu_path(request.param), parameters=PARAMS, logger=lambda *line: log.append(line[-1])
    )
    try:
        yield plant, log, VERSIONS[request.param]
    finally:
        plant.close()


@pytest.mark.parametrize(
    ("what", "member", "tamper", "why"), INCONSISTENT, ids=[row[0] for row in INCONSISTENT]
)
def test_inconsistent_state_rejected(
    stuck_plant: tuple[Plant, list[str], tuple[str, ...]],
    layout: dict[str, int],
    what: str,
    member: str,
    tamper: Callable[[bytes, int], bytes],
    why: str,
) -> None:
    plant, log, (fn, get, set_, free, serialize, deserialize) = stuck_plant
    step_to(plant, 1.0, 0.1)
    before = plant.outputs()
    assert before.mode == 0  # stuck
    fmu = plant.slave
    state = getattr(fmu, get)()
    blob = bytes(getattr(fmu, serialize)(state))
    getattr(fmu, free)(state)
    assert len(blob) == layout["size"]  # the layout compiled above is the FMU's
    assert struct.unpack_from("<i", blob, layout["seg_valid"]) == (1,)  # the cache in use
    assert struct.unpack_from("<i", blob, layout["inputs_dirty"]) == (0,)
    assert struct.unpack_from("<i", blob, layout["ev.valid"]) == (1,)  # the breakaway search's
    bad = tamper(blob, layout[member])
    assert bad != blob
    log.clear()
    with pytest.raises(FMICallException) as err:
        restored = getattr(fmu, deserialize)(bad)
        try:
            getattr(fmu, set_)(restored)
        finally:
            getattr(fmu, free)(restored)
    assert err.value.status == 3  # fmi2Error / fmi3Error
    assert f"{fn}: FMU state rejected: {why}" in log, log
    assert plant.outputs() == before  # nothing restored
    # the untampered state is accepted, and the instance steps on as before
    restored = getattr(fmu, deserialize)(blob)
    getattr(fmu, set_)(restored)
    getattr(fmu, free)(restored)
    plant.do_step(plant.time, 0.1)


@pytest.mark.parametrize("member", ["ev.dx", "ev.v", "ev.g"])
@pytest.mark.parametrize("version", sorted(VERSIONS), ids=lambda v: f"fmi{v}")
def test_a_slipping_states_event_cache_is_checked(
    layout: dict[str, int], version: int, member: str
) -> None:
    """The paper slide x = 1 + 1.5 cos t at t = 1: the stop search's cache holds x - x_seg and
    v at t = 1. One ulp off, the state is refused; as saved, it goes on to the closed form."""
    log: list[str] = []
    fn, get, set_, free, serialize, deserialize = VERSIONS[version]
    plant = Plant(
        fmu_path(version), parameters={"x_start": 2.5}, logger=lambda *ln: log.append(ln[-1])
    )
    try:
        step_to(plant, 1.0, 0.1)
        fmu = plant.slave
        state = getattr(fmu, get)()
        blob = bytes(getattr(fmu, serialize)(state))
        getattr(fmu, free)(state)
        assert struct.unpack_from("<i", blob, layout["ev.valid"]) == (1,)
        dx, v = (
            struct.unpack_from("<d", blob, layout["ev.dx"])[0],
            struct.unpack_from("<d", blob, layout["ev.v"])[0],
        )
        assert 2.5 + dx == pytest.approx(1.0 + 1.5 * math.cos(1.0), rel=1e-15, abs=0)
        assert v == pytest.approx(-1.5 * math.sin(1.0), rel=1e-15, abs=0)
        with pytest.raises(FMICallException):
            restored = getattr(fmu, deserialize)(_flip_lowest_bit(blob, layout[member]))
            try:
                getattr(fmu, set_)(restored)
            finally:
                getattr(fmu, free)(restored)
        assert f"{fn}: FMU state rejected: {EVENTS}" in log, log
        restored = getattr(fmu, deserialize)(blob)
        getattr(fmu, set_)(restored)
        getattr(fmu, free)(restored)
        step_to(plant, 2.0, 0.1)
        assert plant.outputs().x == pytest.approx(1.0 + 1.5 * math.cos(2.0), rel=1e-14, abs=0)
    finally:
        plant.close()
