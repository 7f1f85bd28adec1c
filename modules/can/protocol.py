"""The PC <-> joint-board CAN protocol and its hand-written codec.

The layout is written down in `joint_boards.dbc` (beside this file) for tools such as cantools;
this module encodes and decodes the same frames with precompiled `struct` formats because the
driver runs it every cycle and cantools costs ~20x more. A test decodes captured frames with
cantools against the DBC and compares them with this codec.

Frame identifiers (11-bit, CANopen-like: function code + node, lower id wins arbitration):

    0x000          COMMAND       PC -> boards  classic  command (ENABLE/DISABLE/RESET), node (0 all)
    0x080          HEARTBEAT     PC -> boards  classic  16-bit counter, once per driver cycle
    0x180 + node   STATE         board -> PC   CAN FD   one 8-byte slot per joint of the board
    0x200 + node   SETPOINT      PC -> board   CAN FD   one 8-byte slot per joint of the board
    0x700 + node   BOARD_STATUS  board -> PC   classic  state, error, faulty slot, uptime

Boards are nodes 1..16 with up to 8 joints each (slots 0..7). STATE and SETPOINT carry all
joints of a board in one CAN FD frame of `frame_length(joints)` bytes (8 per joint, rounded up
to a valid FD length); the DBC describes the full 8-slot, 64-byte layout. Why FD and per board:
a 23-joint cycle as classic per-joint frames is 47 frames (~6 Mbit/s at 1 kHz, six times what a
1 Mbit/s bus carries) and, on python-can's virtual bus, ~0.5 ms of frame handling alone; per
board it is 17 frames. Bus time at 1 Mbit/s arbitration, 5 Mbit/s data: ~80 us per 3-joint FD
frame, so one subsystem bus (an arm: 3 boards, 6 frames, ~0.5 ms) runs at 1 kHz, while all 23
joints on one bus would top out near 700 Hz.

SETPOINT slot: int32 position (1 urad), int16 velocity feed-forward (1 mrad/s), uint8 seq,
uint8 flags (bit 0 enable). STATE slot: int24 position (1 urad), int16 velocity (1 mrad/s),
int16 current (1 mA), status:4 | seq:4 (seq mod 16 of the answered SETPOINT).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from enum import IntEnum

from mcaframe.errors import MCAFrameError

COMMAND_ID = 0x000
HEARTBEAT_ID = 0x080
STATE_BASE = 0x180
SETPOINT_BASE = 0x200
BOARD_STATUS_BASE = 0x700

MAX_NODE = 16
MAX_SLOTS = 8
SLOT_BYTES = 8
FD_LENGTHS = (8, 12, 16, 20, 24, 32, 48, 64)

POSITION_SCALE = 1e-6  # rad per bit
VELOCITY_SCALE = 1e-3  # rad/s per bit
CURRENT_SCALE = 1e-3  # A per bit

_INT24 = (-(1 << 23), (1 << 23) - 1)
_INT32 = (-(1 << 31), (1 << 31) - 1)
_INT16 = (-(1 << 15), (1 << 15) - 1)
STATE_RAW_POSITION_RANGE = _INT24  # what a STATE slot's int24 position carries, in bits
RAW_INT16_RANGE = _INT16  # velocity, current and feed-forward fields, in bits

STATE_POSITION_RANGE = (_INT24[0] * POSITION_SCALE, _INT24[1] * POSITION_SCALE)
SETPOINT_POSITION_RANGE = (_INT32[0] * POSITION_SCALE, _INT32[1] * POSITION_SCALE)
VELOCITY_RANGE = (_INT16[0] * VELOCITY_SCALE, _INT16[1] * VELOCITY_SCALE)
CURRENT_RANGE = (_INT16[0] * CURRENT_SCALE, _INT16[1] * CURRENT_SCALE)

ENABLE_FLAG = 0x01


class ProtocolError(MCAFrameError):
    """A frame or a protocol value is invalid (wrong length, unknown code, bad node or slot)."""


class JointStatus(IntEnum):
    """Per-joint status in every STATE frame (4 bits): 0 ok, anything else says why not."""

    OK = 0
    DISABLED = 1  # brake engaged, not following setpoints, no fault latched
    POSITION_LIMIT = 2  # joint reached a position limit moving outwards: braked, latched
    OVERCURRENT = 3  # current above the continuous limit for too long: braked, latched
    HEARTBEAT_LOST = 4  # no PC heartbeat within the board's timeout: braked, latched


KNOWN_STATUS = frozenset(int(s) for s in JointStatus)
LATCHED_FAULTS = frozenset(
    {JointStatus.POSITION_LIMIT, JointStatus.OVERCURRENT, JointStatus.HEARTBEAT_LOST}
)


class Command(IntEnum):
    """COMMAND frame codes."""

    ENABLE = 1  # arm the board: clear latched faults, follow setpoints that carry the enable flag
    DISABLE = 2  # brake every joint of the board and disarm it
    RESET = 3  # reboot the board (silent while booting, then a BOOT status, then unarmed)


class BoardState(IntEnum):
    """BOARD_STATUS state codes."""

    BOOT = 0  # first message after power-up or reset
    READY = 1  # running, not armed
    ENABLED = 2  # armed
    FAULT = 3  # at least one joint has a latched fault


def setpoint_id(node: int) -> int:
    return SETPOINT_BASE + node


def state_id(node: int) -> int:
    return STATE_BASE + node


def board_status_id(node: int) -> int:
    return BOARD_STATUS_BASE + node


def check_node(node: int) -> None:
    if not 1 <= node <= MAX_NODE:
        raise ProtocolError(f"board node {node} outside 1..{MAX_NODE}")


def check_slot(slot: int) -> None:
    if not 0 <= slot < MAX_SLOTS:
        raise ProtocolError(f"joint slot {slot} outside 0..{MAX_SLOTS - 1}")


def frame_length(joints: int) -> int:
    """Bytes of a STATE/SETPOINT frame for a board with `joints` joints (valid FD length)."""
    if not 1 <= joints <= MAX_SLOTS:
        raise ProtocolError(f"a board serves 1..{MAX_SLOTS} joints, not {joints}")
    needed = joints * SLOT_BYTES
    return next(length for length in FD_LENGTHS if length >= needed)


def _clamp(value: int, bounds: tuple[int, int]) -> int:
    low, high = bounds
    return low if value < low else high if value > high else value


# ---- SETPOINT slot: int32 position, int16 velocity feed-forward, uint8 seq, uint8 flags ---------
_SETPOINT_FRAMES = {
    n: struct.Struct("<" + "ihBB" * n + "x" * (frame_length(n) - SLOT_BYTES * n))
    for n in range(1, MAX_SLOTS + 1)
}


def setpoint_raw(position: float, velocity: float, seq: int, enable: bool) -> tuple:
    """One slot as the integers on the wire; saturates what the frame cannot carry (a cycle
    must not fail on an absurd setpoint)."""
    return (
        _clamp(round(position / POSITION_SCALE), _INT32),
        _clamp(round(velocity / VELOCITY_SCALE), _INT16),
        seq & 0xFF,
        ENABLE_FLAG if enable else 0,
    )


def encode_setpoints(slots: list[tuple[float, float, int, bool]]) -> bytes:
    """A SETPOINT frame from (position, velocity, seq, enable) per slot, padded to FD length."""
    raw: list[int] = []
    for slot in slots:
        raw.extend(setpoint_raw(*slot))
    return pack_setpoints(len(slots), raw)


def setpoint_struct(joints: int) -> struct.Struct:
    """The precompiled SETPOINT layout for `joints` slots (4 raw integers per slot)."""
    return _SETPOINT_FRAMES[joints]


def pack_setpoints(joints: int, raw: list[int]) -> bytes:
    """The driver's fast path: `raw` holds 4 integers per slot (see setpoint_raw)."""
    return _SETPOINT_FRAMES[joints].pack(*raw)


def unpack_setpoints(data: bytes | bytearray, joints: int) -> tuple:
    """The boards' fast path: 4 raw integers per slot; `len(data)` must be checked first."""
    return _SETPOINT_FRAMES[joints].unpack(data)


def decode_setpoints(data: bytes | bytearray, joints: int) -> list[tuple]:
    """-> (position rad, velocity rad/s, seq, enable) for the first `joints` slots."""
    if len(data) != frame_length(joints):
        raise ProtocolError(f"SETPOINT frame has {len(data)} bytes, expected "
                            f"{frame_length(joints)} for {joints} joints")
    values = _SETPOINT_FRAMES[joints].unpack(data)
    return [
        (values[i] * POSITION_SCALE, values[i + 1] * VELOCITY_SCALE, values[i + 2],
         bool(values[i + 3] & ENABLE_FLAG))
        for i in range(0, 4 * joints, 4)
    ]


# ---- STATE slot: int24 position, int16 velocity, int16 current, status:4 | seq:4 ---------------
_STATE_FRAMES = {  # int24 position split into a low uint16 and a high int8
    n: struct.Struct("<" + "HbhhB" * n + "x" * (frame_length(n) - SLOT_BYTES * n))
    for n in range(1, MAX_SLOTS + 1)
}


def state_raw(position: float, velocity: float, current: float, status: int, seq: int) -> tuple:
    raw_q = _clamp(round(position / POSITION_SCALE), _INT24)
    return (
        raw_q & 0xFFFF,
        raw_q >> 16,
        _clamp(round(velocity / VELOCITY_SCALE), _INT16),
        _clamp(round(current / CURRENT_SCALE), _INT16),
        (status & 0x0F) | ((seq & 0x0F) << 4),
    )


def encode_states(slots: list[tuple[float, float, float, int, int]]) -> bytes:
    """A STATE frame from (position, velocity, current, status, seq) per slot."""
    raw: list[int] = []
    q_low, q_high = _INT24
    s_low, s_high = _INT16
    for position, velocity, current, status, seq in slots:  # inlined: boards do this a lot
        raw_q = round(position / POSITION_SCALE)
        raw_q = q_low if raw_q < q_low else q_high if raw_q > q_high else raw_q
        raw_v = round(velocity / VELOCITY_SCALE)
        raw_i = round(current / CURRENT_SCALE)
        raw += (
            raw_q & 0xFFFF,
            raw_q >> 16,
            s_low if raw_v < s_low else s_high if raw_v > s_high else raw_v,
            s_low if raw_i < s_low else s_high if raw_i > s_high else raw_i,
            (status & 0x0F) | ((seq & 0x0F) << 4),
        )
    return _STATE_FRAMES[len(slots)].pack(*raw)


def state_struct(joints: int) -> struct.Struct:
    """The precompiled STATE layout for `joints` slots (5 raw integers per slot)."""
    return _STATE_FRAMES[joints]


def unpack_states(data: bytes | bytearray, joints: int) -> tuple:
    """The driver's fast path: 5 raw integers per slot; `len(data)` must be checked first."""
    return _STATE_FRAMES[joints].unpack(data)


def decode_states(data: bytes | bytearray, joints: int) -> list[tuple]:
    """-> (position rad, velocity rad/s, current A, status code, seq mod 16) per slot."""
    if len(data) != frame_length(joints):
        raise ProtocolError(f"STATE frame has {len(data)} bytes, expected "
                            f"{frame_length(joints)} for {joints} joints")
    values = unpack_states(data, joints)
    return [
        (((values[i + 1] << 16) | values[i]) * POSITION_SCALE, values[i + 2] * VELOCITY_SCALE,
         values[i + 3] * CURRENT_SCALE, values[i + 4] & 0x0F, values[i + 4] >> 4)
        for i in range(0, 5 * joints, 5)
    ]


# ---- HEARTBEAT and COMMAND ----------------------------------------------------------------------
_HEARTBEAT = struct.Struct("<H")
_COMMAND = struct.Struct("<BB")


def encode_heartbeat(counter: int) -> bytes:
    return _HEARTBEAT.pack(counter & 0xFFFF)


def decode_heartbeat(data: bytes | bytearray) -> int:
    if len(data) != 2:
        raise ProtocolError(f"HEARTBEAT frame has {len(data)} bytes, expected 2")
    return _HEARTBEAT.unpack(data)[0]


def encode_command(command: Command, node: int = 0) -> bytes:
    """node 0 addresses every board on the bus."""
    return _COMMAND.pack(int(command), node)


def decode_command(data: bytes | bytearray) -> tuple[int, int]:
    """-> (command code, node); unknown codes are returned, the receiver decides."""
    if len(data) != 2:
        raise ProtocolError(f"COMMAND frame has {len(data)} bytes, expected 2")
    return _COMMAND.unpack(data)


# ---- BOARD_STATUS: state, error code, faulty slot + 1, counter, uptime ms -----------------------
_BOARD_STATUS = struct.Struct("<BBBBI")


@dataclass(frozen=True)
class BoardStatus:
    state: int
    error: int  # JointStatus code of the most recent latched fault, 0 none
    joint: int  # slot + 1 of the joint that faulted, 0 none
    counter: int
    uptime_ms: int


def encode_board_status(status: BoardStatus) -> bytes:
    return _BOARD_STATUS.pack(
        status.state, status.error, status.joint, status.counter & 0xFF,
        status.uptime_ms & 0xFFFFFFFF,
    )


def decode_board_status(data: bytes | bytearray) -> BoardStatus:
    if len(data) != 8:
        raise ProtocolError(f"BOARD_STATUS frame has {len(data)} bytes, expected 8")
    return BoardStatus(*_BOARD_STATUS.unpack(data))
