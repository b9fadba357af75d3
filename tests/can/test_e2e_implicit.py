"""E2E implicit data (docs/spec.md §5): a PlantState's CRC covers, after the Data ID bytes, the
40-bit TimeUs (5 bytes, little-endian) of the SimTime sent before it. The C (can_e2e.c through
unstick._ecu_node) and the Python (unstick.can.e2e) CRCs are checked against an independent
computation -- crccheck's CRC-16/CCITT-FALSE over bytes 2..7 + Data ID (lo, hi) + the time
bytes; without implicit data both stay autosar-e2e's Profile 5 (test_e2e_p05.py, test_e2e_c.py).
"""

from __future__ import annotations

from types import ModuleType

import e2e as autosar_e2e
import pytest
from crccheck.crc import Crc16CcittFalse
from hypothesis import given, settings
from hypothesis import strategies as st
from unstick.can import e2e

frames = st.binary(min_size=8, max_size=8)
ids = st.sampled_from([0x100, 0x108, 0x110, 0x120, 0x130]) | st.integers(0, 0x7FF)
times = st.integers(0, 2**40 - 1)
S = e2e.E2eStatus

# GF(2) multiple of the CRC polynomial x^16 + x^12 + x^5 + 1 (0x11021), written as 5 bytes in
# transmission order 00 00 01 10 21: two implicit strings differing by it give the same CRC
BLIND_XOR = int.from_bytes(bytes([0x00, 0x00, 0x01, 0x10, 0x21]), "little")


def independent_crc(data_id: int, frame: bytes, time_us: int | None) -> int:
    """crccheck over frame[2:8] + Data ID lo, hi + (TimeUs as 5 bytes LE, when given)."""
    tail = b"" if time_us is None else time_us.to_bytes(5, "little")
    return int(Crc16CcittFalse.calc(frame[2:8] + bytes([data_id & 0xFF, data_id >> 8]) + tail))


def c_protect(mod: ModuleType, data_id: int, frame: bytes, counter: int, time_us: int) -> bytes:
    ffi, lib = mod.ffi, mod.lib
    imp = ffi.new("uint8_t[5]")
    assert lib.unstick_e2e_time_implicit(time_us, imp) == lib.UNSTICK_E2E_OK
    buf = ffi.new("uint8_t[8]", frame)
    rc = lib.unstick_e2e_protect(data_id, buf, counter, imp, lib.UNSTICK_E2E_TIME_IMPLICIT_LEN)
    assert rc == lib.UNSTICK_E2E_OK
    return bytes(ffi.buffer(buf))


def c_verify(mod: ModuleType, data_id: int, frame: bytes, time_us: int | None) -> int:
    ffi, lib = mod.ffi, mod.lib
    if time_us is None:
        return int(lib.unstick_e2e_verify(data_id, frame, len(frame), ffi.NULL, 0))
    imp = ffi.new("uint8_t[5]", time_us.to_bytes(5, "little"))
    return int(lib.unstick_e2e_verify(data_id, frame, len(frame), imp, 5))


def test_time_implicit_is_five_bytes_little_endian(ecu_node: ModuleType) -> None:
    ffi, lib = ecu_node.ffi, ecu_node.lib
    assert lib.UNSTICK_E2E_TIME_IMPLICIT_LEN == e2e.TIME_IMPLICIT_LEN == 5
    for t in (0, 1, 0x0102030405, 10_000, 2**40 - 1):
        buf = ffi.new("uint8_t[5]")
        assert lib.unstick_e2e_time_implicit(t, buf) == lib.UNSTICK_E2E_OK
        assert bytes(buf) == e2e.time_implicit(t) == bytes((t >> (8 * i)) & 0xFF for i in range(5))
    buf = ffi.new("uint8_t[5]")
    lib.unstick_e2e_time_implicit(2**40 + 7, buf)  # C: only the 40 bits the bus carries
    assert bytes(buf) == bytes([7, 0, 0, 0, 0])
    assert lib.unstick_e2e_time_implicit(5, ffi.NULL) == lib.UNSTICK_E2E_ERR_NULL
    for bad in (-1, 2**40):
        with pytest.raises(ValueError):
            e2e.time_implicit(bad)


@settings(max_examples=400, deadline=None)
@given(ids, frames, st.integers(0, 255), times)
def test_c_and_python_crc_with_implicit_time_equal_crccheck(
    ecu_node: ModuleType, data_id: int, frame: bytes, counter: int, time_us: int
) -> None:
    ffi, lib = ecu_node.ffi, ecu_node.lib
    imp = e2e.time_implicit(time_us)
    py = e2e.protect(data_id, frame, counter, implicit=imp)
    c = c_protect(ecu_node, data_id, frame, counter, time_us)
    assert py == c and py[2] == counter and py[3:] == frame[3:]
    want = independent_crc(data_id, py, time_us)
    assert int.from_bytes(py[:2], "little") == want == e2e.frame_crc(data_id, py, implicit=imp)
    assert lib.unstick_e2e_frame_crc(data_id, ffi.new("uint8_t[8]", py), imp, 5) == want
    # the implicit data is not on the bus: without it (or with another time) the CRC fails
    # exactly when the independent computation says the CRCs differ
    assert c_verify(ecu_node, data_id, py, time_us) == lib.UNSTICK_E2E_OK
    other = time_us ^ 1
    differ = independent_crc(data_id, py, other) != want
    assert differ  # one flipped bit is always seen by a CRC
    assert c_verify(ecu_node, data_id, py, other) == lib.UNSTICK_E2E_ERR_CRC
    rx = e2e.E2eReceiver(data_id)
    assert rx.check(py, implicit=e2e.time_implicit(other)) is S.BAD_CRC and rx.last is None
    assert rx.check(py, implicit=imp) is S.OK
    no_imp_ok = independent_crc(data_id, py, None) == want
    assert (c_verify(ecu_node, data_id, py, None) == lib.UNSTICK_E2E_OK) == no_imp_ok
    assert autosar_e2e.p05.e2e_p05_check(bytearray(py), data_id) == no_imp_ok


@settings(max_examples=200, deadline=None)
@given(ids, frames, st.integers(0, 255))
def test_empty_implicit_is_profile_5(ecu_node: ModuleType, data_id: int, frame: bytes, c: int):
    """implicit=b"" / (NULL, 0) is autosar-e2e's Profile 5 bit for bit, in both languages."""
    ffi, lib = ecu_node.ffi, ecu_node.lib
    theirs = bytearray(frame)
    theirs[2] = c
    autosar_e2e.p05.e2e_p05_protect(theirs, data_id, offset=0, increment_counter=False)
    buf = ffi.new("uint8_t[8]", frame)
    empty = ffi.new("uint8_t[1]")  # a non-NULL pointer with length 0 reads nothing
    assert lib.unstick_e2e_protect(data_id, buf, c, empty, 0) == lib.UNSTICK_E2E_OK
    assert bytes(buf) == bytes(theirs) == e2e.protect(data_id, frame, c, implicit=b"")
    assert independent_crc(data_id, bytes(theirs), None) == int.from_bytes(theirs[:2], "little")


def test_null_implicit_with_a_length_is_refused(ecu_node: ModuleType) -> None:
    ffi, lib = ecu_node.ffi, ecu_node.lib
    null = lib.UNSTICK_E2E_ERR_NULL
    buf = ffi.new("uint8_t[8]", bytes(range(8)))
    assert lib.unstick_e2e_protect(0x110, buf, 9, ffi.NULL, 5) == null
    assert bytes(buf) == bytes(range(8))  # nothing written
    assert lib.unstick_e2e_frame_crc(0x110, buf, ffi.NULL, 5) == 0
    assert lib.unstick_e2e_verify(0x110, buf, 8, ffi.NULL, 5) == null
    rx = ffi.new("unstick_e2e_rx_t *")
    lib.unstick_e2e_rx_init(rx)
    assert lib.unstick_e2e_check(rx, 0x110, buf, 8, ffi.NULL, 5) == null
    tx = ffi.new("unstick_e2e_tx_t *")
    lib.unstick_e2e_tx_init(tx)
    assert lib.unstick_e2e_protect_next(tx, 0x110, buf, ffi.NULL, 5) == null
    assert tx.counter == 0  # the sender did not advance
    assert lib.unstick_e2e_protect_next(tx, 0x110, buf, ffi.NULL, 0) == lib.UNSTICK_E2E_OK
    assert tx.counter == 1


def test_sender_and_receiver_carry_the_implicit_data() -> None:
    tx = e2e.E2eSender(0x110, counter=7)
    imp = e2e.time_implicit(20_000)
    f = tx.protect(bytes(8), implicit=imp)
    assert f == e2e.protect(0x110, bytes(8), 7, implicit=imp) and tx.counter == 8
    rx = e2e.E2eReceiver(0x110)
    assert rx.check(f) is S.BAD_CRC  # the receiver expecting no implicit data
    assert rx.check(f, implicit=e2e.time_implicit(10_000)) is S.BAD_CRC
    assert rx.check(f, implicit=imp) is S.OK and rx.last == 7


def test_the_residual_2_to_the_minus_16(ecu_node: ModuleType) -> None:
    """What the profile cannot detect, shown: two TimeUs whose 5-byte strings differ by a
    multiple of the CRC polynomial give the same CRC (independent computation), so a PlantState
    recorded at one would pass at the other -- the 2^-16 of docs/spec.md §5. Any difference in
    a single bit, or confined to 16 consecutive bits, is always seen (a CRC-16 property)."""
    frame = e2e.protect(0x110, bytes([0, 0, 0, 0, 0, 0x80, 0xBF, 0x01]), 42)
    t_old = 1_230_000
    t_new = t_old ^ BLIND_XOR
    assert independent_crc(0x110, frame, t_old) == independent_crc(0x110, frame, t_new)
    stale = e2e.protect(0x110, frame, 42, implicit=e2e.time_implicit(t_old))
    assert c_verify(ecu_node, 0x110, stale, t_new) == ecu_node.lib.UNSTICK_E2E_OK
    seen = {independent_crc(0x110, frame, t_old ^ (1 << b)) for b in range(40)}
    assert independent_crc(0x110, frame, t_old) not in seen
    for shift in range(0, 40 - 16 + 1, 4):  # bursts of up to 16 bits: a sample of patterns
        for pattern in (0x8001, 0xFFFF, 0xA5A5, 0x1021):
            d = pattern << shift
            assert independent_crc(0x110, stale, t_old ^ d) != independent_crc(0x110, stale, t_old)
            assert c_verify(ecu_node, 0x110, stale, t_old ^ d) == ecu_node.lib.UNSTICK_E2E_ERR_CRC
