"""The PC <-> joint-board CAN protocol and its hand-written codec.

The layout is written down in `joint_boards.dbc` (beside this file) for tools such as cantools;
this module encodes and decodes the same frames with precompiled `struct` formats because the
driver does it 50 times per cycle and cantools costs ~20x more per frame. A test decodes captured
frames with cantools against the DBC and compares them with this codec.

Frame identifiers (11-bit, CANopen-like: function code | address, lower id wins arbitration):

    0x000             COMMAND       PC -> boards   command (ENABLE/DISABLE/RESET), node (0 = all)
    0x080             HEARTBEAT     PC -> boards   16-bit counter, sent every driver cycle
    0x180 + address   STATE         board -> PC    position, velocity, current, status, seq
    0x200 + address   SETPOINT      PC -> board    position, velocity feed-forward, seq, enable
    0x700 + node      BOARD_STATUS  board -> PC    board state, error, faulty joint, uptime

Joint addresses are 1..32 and board nodes 1..16 on one bus (one bus per subsystem, as on ARMAR).
Bus load: a joint costs two 8-byte frames per cycle (~250 bit), so a 1 Mbit/s bus carries about
4000 joint-cycles per second (7 joints at 500 Hz); the virtual bus has no such limit.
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

MAX_JOINT_ADDRESS = 32
MAX_NODE = 16

POSITION_SCALE = 1e-6  # rad per bit
VELOCITY_SCALE = 1e-3  # rad/s per bit
CURRENT_SCALE = 1e-3  # A per bit

_INT24 = (-(1 << 23), (1 << 23) - 1)
_INT32 = (-(1 << 31), (1 << 31) - 1)
_INT16 = (-(1 << 15), (1 << 15) - 1)

STATE_POSITION_RANGE = (_INT24[0] * POSITION_SCALE, _INT24[1] * POSITION_SCALE)
SETPOINT_POSITION_RANGE = (_INT32[0] * POSITION_SCALE, _INT32[1] * POSITION_SCALE)
VELOCITY_RANGE = (_INT16[0] * VELOCITY_SCALE, _INT16[1] * VELOCITY_SCALE)
CURRENT_RANGE = (_INT16[0] * CURRENT_SCALE, _INT16[1] * CURRENT_SCALE)

ENABLE_FLAG = 0x01


class ProtocolError(MCAFrameError):
    """A frame or a protocol value is invalid (wrong length, unknown code, bad address)."""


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


def setpoint_id(address: int) -> int:
    return SETPOINT_BASE + address


def state_id(address: int) -> int:
    return STATE_BASE + address


def board_status_id(node: int) -> int:
    return BOARD_STATUS_BASE + node


def check_address(address: int) -> None:
    if not 1 <= address <= MAX_JOINT_ADDRESS:
        raise ProtocolError(f"joint address {address} outside 1..{MAX_JOINT_ADDRESS}")


def check_node(node: int) -> None:
    if not 1 <= node <= MAX_NODE:
        raise ProtocolError(f"board node {node} outside 1..{MAX_NODE}")


def _clamp(value: int, bounds: tuple[int, int]) -> int:
    low, high = bounds
    return low if value < low else high if value > high else value


# ---- SETPOINT: int32 position, int16 velocity feed-forward, uint8 seq, uint8 flags -------------
_SETPOINT = struct.Struct("<ihBB")


def encode_setpoint(position: float, velocity: float, seq: int, enable: bool) -> bytes:
    """Saturates values the frame cannot carry instead of raising: a cycle must not fail."""
    return _SETPOINT.pack(
        _clamp(round(position / POSITION_SCALE), _INT32),
        _clamp(round(velocity / VELOCITY_SCALE), _INT16),
        seq & 0xFF,
        ENABLE_FLAG if enable else 0,
    )


def decode_setpoint(data: bytes | bytearray) -> tuple[float, float, int, bool]:
    """-> (position rad, velocity rad/s, seq, enable)."""
    if len(data) != 8:
        raise ProtocolError(f"SETPOINT frame has {len(data)} bytes, expected 8")
    raw_q, raw_v, seq, flags = _SETPOINT.unpack(data)
    return raw_q * POSITION_SCALE, raw_v * VELOCITY_SCALE, seq, bool(flags & ENABLE_FLAG)


# ---- STATE: int24 position, int16 velocity, int16 current, status:4 | seq:4 ---------------------
_STATE = struct.Struct("<HbhhB")  # int24 split into low uint16 + high int8


def encode_state(position: float, velocity: float, current: float, status: int, seq: int) -> bytes:
    raw_q = _clamp(round(position / POSITION_SCALE), _INT24)
    return _STATE.pack(
        raw_q & 0xFFFF,
        raw_q >> 16,
        _clamp(round(velocity / VELOCITY_SCALE), _INT16),
        _clamp(round(current / CURRENT_SCALE), _INT16),
        (status & 0x0F) | ((seq & 0x0F) << 4),
    )


def decode_state(data: bytes | bytearray) -> tuple[float, float, float, int, int]:
    """-> (position rad, velocity rad/s, current A, status code, seq mod 16)."""
    if len(data) != 8:
        raise ProtocolError(f"STATE frame has {len(data)} bytes, expected 8")
    low, high, raw_v, raw_i, last = _STATE.unpack(data)
    return (
        ((high << 16) | low) * POSITION_SCALE,
        raw_v * VELOCITY_SCALE,
        raw_i * CURRENT_SCALE,
        last & 0x0F,
        last >> 4,
    )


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


# ---- BOARD_STATUS: state, error code, faulty joint address, counter, uptime ms -----------------
_BOARD_STATUS = struct.Struct("<BBBBI")


@dataclass(frozen=True)
class BoardStatus:
    state: int
    error: int  # JointStatus code of the most recent latched fault, 0 none
    joint: int  # address of the joint that faulted, 0 none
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
