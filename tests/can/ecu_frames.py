"""Test helpers for the C ECU node (unstick._ecu_node): frames are built with cantools from the
DBC and protected with crccheck's CRC-16/CCITT-FALSE -- implementations independent of the C code
under test."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import cantools
from crccheck.crc import Crc16CcittFalse

DBC = Path(__file__).resolve().parents[2] / "c_controller" / "can" / "unstick.dbc"
DB = cantools.database.load_file(str(DBC))
Frame = tuple[int, bytes]


def protect(can_id: int, frame: bytes, counter: int, implicit: bytes = b"") -> bytes:
    """docs/spec.md §5 E2E: counter in byte 2, CRC over bytes 2..7 + id lo, hi + the implicit
    data (not sent) into bytes 0..1 (LE)."""
    body = bytes([counter & 0xFF]) + bytes(frame[3:8])
    crc = Crc16CcittFalse.calc(body + bytes([can_id & 0xFF, can_id >> 8]) + implicit)
    return crc.to_bytes(2, "little") + body


def time_bytes(time_us: int) -> bytes:
    """A PlantState's implicit data: the TimeUs of the SimTime before it, 5 bytes LE."""
    return time_us.to_bytes(5, "little")


def encode(
    name: str, signals: dict[str, Any], counter: int, implicit: bytes = b""
) -> tuple[int, bytes]:
    msg = DB.get_message_by_name(name)
    plain = [s.name for s in msg.signals if s.multiplexer_ids is None]
    raw = msg.encode({**dict.fromkeys(plain, 0), **signals}, strict=False)
    return msg.frame_id, protect(msg.frame_id, raw, counter, implicit)


def decode(frame: Frame) -> dict[str, Any]:
    return DB.get_message_by_frame_id(frame[0]).decode(frame[1], decode_choices=False)


@dataclass
class Sender:
    """One sender's counter per message, like the harness; a PlantState's implicit data is the
    TimeUs of the last SimTime this sender built (none before the first)."""

    counters: dict[str, int]
    time_us: int | None

    def __init__(self) -> None:
        self.counters = {}
        self.time_us = None

    def frame(self, name: str, **signals: Any) -> tuple[int, bytes]:
        c = self.counters.get(name, 0)
        self.counters[name] = (c + 1) % 256
        implicit = b""
        if name == "SimTime":
            self.time_us = int(signals["TimeUs"])
        elif name == "PlantState" and self.time_us is not None:
            implicit = time_bytes(self.time_us)
        return encode(name, signals, c, implicit)


class CNode:
    """One C node through cffi; params by name (unstick_param_id / unstick_param_assign)."""

    def __init__(self, mod: ModuleType, **params: float) -> None:
        self.ffi, self.lib = mod.ffi, mod.lib
        p = self.ffi.new("unstick_params_t *")
        assert self.lib.unstick_params_default(p) == self.lib.UNSTICK_OK
        for name, value in params.items():
            pid = self.lib.unstick_param_id(name.encode(), len(name))
            assert pid >= 0, name
            assert self.lib.unstick_param_assign(p, pid, float(value)) == self.lib.UNSTICK_OK
        self.node = self.ffi.new("unstick_ecu_node_t *")
        assert self.lib.unstick_ecu_node_init(self.node, p) == self.lib.UNSTICK_OK
        self._in = self.ffi.new("unstick_can_frame_t *")
        self._out = self.ffi.new("unstick_can_frame_t[2]")

    def rx(self, frame: Frame, t_us: int = 0) -> list[Frame]:
        can_id, data = frame
        self._in.id, self._in.len = can_id, len(data)
        self.ffi.memmove(self._in.data, data.ljust(8, b"\0"), 8)
        n = self.lib.unstick_ecu_node_rx(self.node, self._in, t_us % 2**32, self._out)
        assert 0 <= n <= 2
        return [(self._out[i].id, bytes(self._out[i].data)[: self._out[i].len]) for i in range(n)]

    def poll(self, now_us: int) -> list[Frame]:
        n = self.lib.unstick_ecu_node_poll(self.node, now_us % 2**32, self._out)
        return [(self._out[0].id, bytes(self._out[0].data))] if n == 1 else []

    def __getattr__(self, name: str) -> Any:
        """node.mode() etc.: the node's accessors unstick_ecu_node_<name>."""
        fn = getattr(self.lib, f"unstick_ecu_node_{name}")
        return lambda *args: fn(self.node, *args)
