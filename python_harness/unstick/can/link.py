"""The plant side of the lock-step CAN link (docs/spec.md §5).

:class:`PlantLink` sends SimTime and PlantState frames and waits for the matching ImpulseCmd.
It only takes a command that passes E2E, answers the Seq just sent (AckSeq == Seq), and, when
it fires, is within the actuator's own impulse limit -- independent of the ECU. Each wait ends
in a :class:`CommandResult` that says what happened. A PlantState's E2E CRC covers, as implicit
data, the TimeUs of the last SimTime this link sent (none before the first: real time), so a
PlantState recorded at another step fails the ECU's CRC check (docs/spec.md §5).
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass
from typing import NamedTuple

import can

from unstick.can import codec
from unstick.can.codec import EcuStatus, ImpulseCommand
from unstick.can.wire import PlantWire

_CMD_ID = codec.IMPULSE_CMD_ID
_STATUS_ID = codec.ECU_STATUS_ID


class Outcome(enum.Enum):
    """How one lock-step wait ended."""

    OK = "ok"  # a valid command answering the Seq (firing or not)
    MISSED = "missed"  # no valid answer before the deadline
    REFUSED = "refused"  # a valid answer firing above the actuator limit (or not finite)


class CommandResult(NamedTuple):
    """One lock-step wait: its outcome and, unless MISSED, the command received (immutable; a
    named tuple because one is built per lock-step step)."""

    outcome: Outcome
    command: ImpulseCommand | None = None

    @property
    def impulse(self) -> float:
        """N·s to deliver: the command's impulse when it is OK and fires, else 0.0."""
        cmd = self.command
        if self.outcome is Outcome.OK and cmd is not None and cmd.fire:
            return cmd.impulse
        return 0.0


_MISSED = CommandResult(Outcome.MISSED)


@dataclass
class LinkCounters:
    """What the plant side refused, dropped or missed."""

    dropped: int = 0  # ECU frames failing length/E2E, or commands answering another Seq
    missed: int = 0  # waits without a valid answer before the deadline
    refused: int = 0  # commands above the actuator limit (or not finite)

    def as_dict(self) -> dict[str, int]:
        return {"dropped": self.dropped, "missed": self.missed, "refused": self.refused}


class PlantLink:
    """Plant-side endpoint on ``bus``; ``max_impulse`` (N·s) is the actuator's own limit.

    Frames are packed, unpacked and E2E-protected in C (:class:`unstick.can.wire.PlantWire`,
    the codec generated from the DBC and ``can_e2e.c``; tests/can/test_wire.py holds them to
    cantools and :mod:`unstick.can.e2e`), sent as two reused python-can messages."""

    def __init__(self, bus: can.BusABC, max_impulse: float = math.inf) -> None:
        if not max_impulse > 0:
            raise ValueError(f"max_impulse must be > 0, got {max_impulse!r}")
        self.bus = bus
        self.max_impulse = float(max_impulse)
        self.counters = LinkCounters()
        self.last_status: EcuStatus | None = None
        self._wire = PlantWire()
        self._send = bus.send

    def send_sim_time(self, time_us: int) -> None:
        """Send SimTime(TimeUs = time_us): the ECU's clock in lock-step (before PlantState); the
        following PlantStates carry it as implicit E2E data."""
        self._send(self._wire.pack_sim_time(time_us))

    def send_state(self, seq: int, position: float, stuck: bool) -> None:
        """Send PlantState(Seq = seq mod 128); position travels as float32; its CRC covers the
        TimeUs of the last :meth:`send_sim_time` (nothing before the first)."""
        self._send(self._wire.pack_state(seq, float(position), bool(stuck)))

    def handle(self, msg: can.Message, want: int) -> CommandResult | None:
        """Process one received frame; the result when it answers Seq ``want``, else None."""
        if msg.is_extended_id or msg.is_remote_frame or msg.is_error_frame:
            return None
        can_id = msg.arbitration_id
        if can_id == _CMD_ID:
            got = self._wire.command(bytes(msg.data))
            if got is None:
                self.counters.dropped += 1
                return None
            impulse, ack_seq, fire = got
            if ack_seq != want:
                self.counters.dropped += 1  # a late answer to an earlier step
                return None
            cmd = ImpulseCommand(impulse, ack_seq, fire)
            if fire and not (math.isfinite(impulse) and abs(impulse) <= self.max_impulse):
                self.counters.refused += 1
                return CommandResult(Outcome.REFUSED, cmd)
            return CommandResult(Outcome.OK, cmd)
        if can_id == _STATUS_ID:
            data = bytes(msg.data)
            if self._wire.check_status(data):
                self.last_status = self._wire.unpack_status(data)
            else:
                self.counters.dropped += 1
        return None

    def receive_command(self, seq: int, timeout_s: float) -> CommandResult:
        """Wait up to ``timeout_s`` for the command answering ``seq`` (mod 128)."""
        want = seq % codec.SEQ_MOD
        recv, handle, clock = self.bus.recv, self.handle, time.monotonic
        deadline = clock() + timeout_s
        while (left := deadline - clock()) > 0:
            msg = recv(timeout=left)
            if msg is None:
                break
            result = handle(msg, want)
            if result is not None:
                return result
        self.counters.missed += 1
        return _MISSED

    def poll_status(self, timeout_s: float) -> EcuStatus | None:
        """Wait up to ``timeout_s`` for the next valid EcuStatus (other frames are discarded)."""
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            msg = self.bus.recv(timeout=left)
            if msg is None:
                break
            if msg.arbitration_id == codec.ECU_STATUS_ID and not msg.is_extended_id:
                before = self.last_status
                self.handle(msg, -1)
                if self.last_status is not before:
                    return self.last_status
        return None
