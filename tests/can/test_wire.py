"""The link's C hot path (unstick.can.wire: the generated C codec and can_e2e.c through cffi)
against the independent reference: cantools on the DBC (unstick.can.codec) and the Python E2E
(unstick.can.e2e), bit for bit; and BusFrame's copy against python-can's own deep copy."""

from __future__ import annotations

import copy
import math
import random
import struct
import uuid

import can
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from unstick.can import PlantLink, codec, e2e, open_bus
from unstick.can.wire import BusFrame, PlantWire

F32_MAX = struct.unpack("<f", b"\xff\xff\x7f\x7f")[0]
F32_TO_INF = 2.0**128 - 2.0**103  # FLT_MAX + half an ulp: IEEE rounds it (to even) to inf


def ref_f32_bits(x: float) -> bytes:
    """IEEE float32 of a double, rounding to nearest: struct where it can, inf beyond."""
    try:
        return struct.pack("<f", x)
    except OverflowError:
        return struct.pack("<f", math.copysign(math.inf, x))


def test_float32_reference_is_ieee() -> None:
    """The reference itself at the edge of float32's range (by hand)."""
    assert ref_f32_bits(F32_MAX) == b"\xff\xff\x7f\x7f"
    below = math.nextafter(F32_TO_INF, 0.0)  # rounds down to FLT_MAX
    assert ref_f32_bits(below) == b"\xff\xff\x7f\x7f"
    assert ref_f32_bits(F32_TO_INF) == b"\x00\x00\x80\x7f"  # +inf
    assert ref_f32_bits(-1e300) == b"\x00\x00\x80\xff"


EDGE_POSITIONS = [
    0.0,
    -0.0,
    1.0,
    -0.5,
    2.5,
    1e-45,  # rounds to the least float32 subnormal
    1e-46,  # rounds to zero
    5e-324,
    F32_MAX,
    -F32_MAX,
    math.nextafter(F32_TO_INF, 0.0),
    F32_TO_INF,
    -F32_TO_INF,
    1e39,
    -1e300,
    math.inf,
    -math.inf,
    math.nan,
    1e6,
    1e6 + 0.1,
    1.0000000596046448,  # a float32 tie: rounds to even
]


def reference_stream(steps: list[tuple[int | None, int, float, bool]]) -> list[bytes]:
    """The frames of a sequence of (SimTime or None, seq, x, stuck) with cantools and e2e.py."""
    tx_time = e2e.E2eSender(codec.SIM_TIME_ID)
    tx_state = e2e.E2eSender(codec.PLANT_STATE_ID)
    implicit = b""
    out = []
    for time_us, seq, x, stuck in steps:
        if time_us is not None:
            out.append(codec.encode_sim_time(codec.SimTime(time_us), tx_time))
            implicit = e2e.time_implicit(time_us)
        data = bytearray(
            codec.database().encode_message(
                codec.PLANT_STATE_ID,
                {
                    "Position": 0.0,
                    "Stuck": int(stuck),
                    "Seq": seq % codec.SEQ_MOD,
                    "Counter": 0,
                    "CRC": 0,
                },
                scaling=True,
                strict=False,
            )
        )
        data[3:7] = ref_f32_bits(x)  # cantools packs with struct; beyond float32 it raises
        out.append(tx_state.protect(bytes(data), implicit))
        if not (math.isfinite(x) and abs(x) >= F32_TO_INF):  # cantools packs it: the reference
            ps = codec.PlantState(x, stuck, seq % codec.SEQ_MOD)
            assert out[-1] == codec.encode_plant_state(
                ps, e2e.E2eSender(codec.PLANT_STATE_ID, (tx_state.counter - 1) % 256), implicit
            )
    return out


def wire_stream(steps: list[tuple[int | None, int, float, bool]]) -> list[bytes]:
    wire = PlantWire()
    out = []
    for time_us, seq, x, stuck in steps:
        if time_us is not None:
            out.append(bytes(wire.pack_sim_time(time_us).data))
        out.append(bytes(wire.pack_state(seq, x, stuck).data))
    return out


def test_plant_frames_are_cantools_and_e2e_py_bit_for_bit() -> None:
    """A seeded stream over 600 steps (the counters wrap twice): real-time PlantStates (no
    implicit data) first, then lock-step with SimTime, edge and random positions."""
    rng = random.Random(20261216)
    steps: list[tuple[int | None, int, float, bool]] = []
    for seq in range(600):
        if seq < 20:
            time_us = None
        elif seq % 7 == 3:
            time_us = None  # a PlantState without a SimTime before it keeps the last TimeUs
        else:
            time_us = rng.choice([seq * 10_000, rng.randrange(codec.TIME_US_MAX + 1)])
        if seq < len(EDGE_POSITIONS):
            x = EDGE_POSITIONS[seq]
        elif seq % 3:
            x = rng.uniform(-3.0, 3.0)
        else:
            x = struct.unpack("<d", rng.randbytes(8))[0]  # any double, NaNs and subnormals too
        steps.append((time_us, seq, x, rng.random() < 0.5))
    steps.append((codec.TIME_US_MAX, 127, 1.0, True))
    steps.append((0, 128, 1.0, False))
    assert wire_stream(steps) == reference_stream(steps)


@settings(deadline=None, max_examples=300)
@given(
    st.lists(
        st.tuples(
            st.one_of(st.none(), st.integers(0, codec.TIME_US_MAX)),
            st.integers(0, 10**9),
            st.floats(allow_nan=True, allow_infinity=True),
            st.booleans(),
        ),
        min_size=1,
        max_size=12,
    )
)
def test_plant_frames_agree_on_any_input(steps) -> None:
    assert wire_stream(steps) == reference_stream(steps)


def test_sim_time_out_of_range_is_refused_like_cantools() -> None:
    wire = PlantWire()
    for bad in (-1, codec.TIME_US_MAX + 1):
        with pytest.raises(ValueError, match="out of"):
            wire.pack_sim_time(bad)
        with pytest.raises(ValueError, match="out of"):
            codec.encode_sim_time(codec.SimTime(bad), e2e.E2eSender(codec.SIM_TIME_ID))
    assert wire.sim_time.counter == 0  # nothing sent, the counter did not move


def command_frames(seed: int, n: int) -> list[bytes]:
    """A stream a receiver might see: genuine commands with losses, repeats, replays from far
    back, corrupted bytes, wrong lengths, and runs of 4 that force a resync."""
    rng = random.Random(seed)
    tx = e2e.E2eSender(codec.IMPULSE_CMD_ID)
    sent: list[bytes] = []
    out: list[bytes] = []
    for _ in range(n):
        r = rng.random()
        if r < 0.55 or not sent:
            impulse = rng.choice([0.0, rng.uniform(-20, 20), math.inf, math.nan, -0.0])
            cmd = codec.ImpulseCommand(impulse, rng.randrange(128), rng.random() < 0.5)
            frame = codec.encode_impulse_cmd(cmd, tx)
            sent.append(frame)
            out.append(frame)
        elif r < 0.65:
            tx.counter = (tx.counter + rng.randrange(1, 6)) % 256  # lost frames
        elif r < 0.75:
            out.append(sent[-1])  # repeated
        elif r < 0.85:
            out.append(rng.choice(sent))  # replayed from anywhere
        elif r < 0.95:
            bad = bytearray(rng.choice(sent))
            bad[rng.randrange(8)] ^= 1 << rng.randrange(8)
            out.append(bytes(bad))
        else:
            out.append(rng.randbytes(rng.choice([0, 7, 8, 9])))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_command_check_and_unpack_match_the_reference(seed: int) -> None:
    wire = PlantWire()
    ref = e2e.E2eReceiver(codec.IMPULSE_CMD_ID)
    accepted = 0
    seen = set()
    for data in command_frames(seed, 3000):
        status = ref.check(data)
        seen.add(status)
        ok = status is e2e.E2eStatus.OK
        got = wire.command(data)
        assert (got is not None) == ok
        if got is not None:
            accepted += 1
            cmd = codec.decode_impulse_cmd(data)
            impulse, ack_seq, fire = got
            assert (ack_seq, fire) == (cmd.ack_seq, cmd.fire)
            assert struct.pack("<d", impulse) == struct.pack("<d", cmd.impulse) or (
                math.isnan(impulse) and math.isnan(cmd.impulse)
            )
    assert accepted > 500 and seen == set(e2e.E2eStatus)  # every outcome was exercised


@settings(deadline=None)
@given(
    st.integers(0, 7),
    st.integers(0, 15),
    st.integers(0, 63),
    st.integers(0, 7),
    st.integers(0, 4095),
    st.integers(0, 4095),
)
def test_status_decodes_totally_as_cantools(mode, reason, err, version, count, dropped) -> None:
    tx = e2e.E2eSender(codec.ECU_STATUS_ID)
    status = codec.EcuStatus(
        mode=codec.decode_choice("EcuStatus", "Mode", mode),
        drop_reason=codec.drop_reason(reason),
        last_error=codec.decode_choice("EcuStatus", "LastError", err),
        protocol_version=version,
        impulse_count=count,
        rx_dropped=dropped,
    )
    data = codec.encode_ecu_status(status, tx)
    wire = PlantWire()
    assert wire.check_status(data)
    assert wire.unpack_status(data) == codec.decode_ecu_status(data) == status
    assert not wire.check_status(data)  # the same counter again: repeated


def test_status_check_follows_the_receiver_rule() -> None:
    wire = PlantWire()
    ref = e2e.E2eReceiver(codec.ECU_STATUS_ID)
    tx = e2e.E2eSender(codec.ECU_STATUS_ID)
    status = codec.decode_ecu_status(codec.encode_ecu_status(_any_status(), tx))
    rng = random.Random(7)
    for _ in range(2000):
        tx.counter = (tx.counter + rng.choice([0, 1, 1, 1, 2, 4, 100])) % 256
        data = bytearray(codec.encode_ecu_status(status, tx))
        if rng.random() < 0.1:
            data[rng.randrange(8)] ^= 0x40
        assert wire.check_status(bytes(data)) == (ref.check(bytes(data)) is e2e.E2eStatus.OK)


def _any_status() -> codec.EcuStatus:
    return codec.EcuStatus(
        mode=codec.decode_choice("EcuStatus", "Mode", 1),
        drop_reason=codec.drop_reason(8),
        last_error=codec.decode_choice("EcuStatus", "LastError", 0),
        protocol_version=2,
        impulse_count=17,
        rx_dropped=3,
    )


def slots(msg: can.Message) -> dict[str, object]:
    return {s: getattr(msg, s) for s in can.Message.__slots__ if s != "__weakref__"}


@pytest.mark.parametrize(
    "fields",
    [
        {"arbitration_id": 0x110, "is_extended_id": False, "data": b"\x01" * 8},
        {
            "timestamp": 12.5,
            "arbitration_id": 0x1ABCDE,
            "is_extended_id": True,
            "is_rx": False,
            "channel": "vcan0",
            "dlc": 3,
            "data": b"\xaa\xbb\xcc",
        },
        {"arbitration_id": 0x7FF, "is_remote_frame": True, "is_extended_id": False, "dlc": 4},
        {"is_error_frame": True, "channel": 2},
        {"is_fd": True, "bitrate_switch": True, "error_state_indicator": True, "data": b"x" * 64},
    ],
)
def test_busframe_copies_as_python_can_does(fields: dict[str, object]) -> None:
    frame = BusFrame(**fields)  # type: ignore[arg-type]
    ours = copy.deepcopy(frame)
    theirs = copy.deepcopy(can.Message(**fields))  # type: ignore[arg-type]
    assert type(ours) is can.Message
    assert slots(ours) == slots(theirs) == slots(frame)
    assert ours.data is not frame.data
    frame.data[:1] = b"\x00" if frame.data else b""
    assert slots(ours) == slots(theirs)  # the copy does not follow the original


def test_link_frames_on_the_bus_decode_with_the_reference() -> None:
    """What PlantLink puts on python-can's virtual bus (through a logger's bus of its own) is
    accepted by the Python E2E receivers with the right implicit data and decodes with cantools
    to what was sent -- every frame a plain python-can Message."""
    spec = f"virtual:test-{uuid.uuid4().hex[:8]}"
    with open_bus(spec) as bus, open_bus(spec) as tap:
        link = PlantLink(bus)
        sent = [(10_000 * (n + 1), n, 0.25 * n - 1.0, n % 3 == 0) for n in range(300)]
        rx_time = e2e.E2eReceiver(codec.SIM_TIME_ID)
        rx_state = e2e.E2eReceiver(codec.PLANT_STATE_ID)
        for time_us, seq, x, stuck in sent:
            link.send_sim_time(time_us)
            link.send_state(seq, x, stuck)
            m1, m2 = tap.recv(timeout=1.0), tap.recv(timeout=1.0)
            assert type(m1) is can.Message and type(m2) is can.Message
            assert (m1.arbitration_id, m2.arbitration_id) == (
                codec.SIM_TIME_ID,
                codec.PLANT_STATE_ID,
            )
            assert rx_time.check(m1.data) is e2e.E2eStatus.OK
            assert codec.decode_sim_time(m1.data).time_us == time_us
            implicit = e2e.time_implicit(time_us)
            assert rx_state.check(m2.data, implicit) is e2e.E2eStatus.OK
            state = codec.decode_plant_state(m2.data)
            assert (state.seq, state.stuck, state.position) == (seq % 128, stuck, x)
        assert tap.recv(timeout=0.0) is None
