"""JointDriver: the execution-level module that talks CAN to the joint controller boards.

One driver per subsystem bus (head, arm, torso, ...), as MCA2's CAN modules on ARMAR's embedded
PCs. Each cycle the control pass sends one SETPOINT frame per board; the next sense pass takes
whatever replies have arrived (never waiting longer than `reply_wait`) and sends the HEARTBEAT,
so a missing board costs nothing but stale flags. Problems are judged per joint and per board
and surface three ways: per-joint `status_*`/`stale_*` elements, the driver-level `fault*`
elements a coordination net reads as events, and `FaultEvent`s (`driver.events`,
`fault_listeners`).
"""

from __future__ import annotations

import itertools
import math
import struct
import time as _time
from collections import deque
from collections.abc import Callable, Sequence

import can

from mcaframe import Module, Parameter

from . import protocol as p
from .board import SimulatedBoards
from .faults import CanDriverError, FaultEvent, FaultKind
from .frames import FrameCallback, RecorderFrames, as_callback, new_frame
from .spec import JointSpec, board_joints, check_layout
from .virtual_link import poller, sender

_KIND_OF_STATUS = {
    p.JointStatus.POSITION_LIMIT: FaultKind.POSITION_LIMIT,
    p.JointStatus.OVERCURRENT: FaultKind.OVERCURRENT,
    p.JointStatus.HEARTBEAT_LOST: FaultKind.HEARTBEAT_LOST,
}
_channel_numbers = itertools.count(1)
_HIGHEST_STATUS = max(p.KNOWN_STATUS)
_DISABLED = int(p.JointStatus.DISABLED)
_STALE = FaultKind.STALE
_POSITION_SCALE = p.POSITION_SCALE
_VELOCITY_SCALE = p.VELOCITY_SCALE
_CURRENT_SCALE = p.CURRENT_SCALE
_INT32_MIN, _INT32_MAX = -(1 << 31), (1 << 31) - 1
_isfinite = math.isfinite


class DriverCounters:
    """Running totals since start(); what a user looks at after a run on a flaky bus."""

    __slots__ = ("tx", "rx", "tx_errors", "rx_errors", "error_frames", "missing", "late",
                 "corrupt", "ignored", "host_stalls")

    def __init__(self) -> None:
        for name in self.__slots__:
            setattr(self, name, 0)

    def as_dict(self) -> dict[str, int]:
        return {name: getattr(self, name) for name in self.__slots__}


class JointDriver(Module):
    """Joint setpoints down to CAN joint controller boards, measured joint state back up.

    Elements (n joints, in `joints` order; the robot groups rely on these names):
      controller inputs  `q_<joint>` position setpoint (rad) per joint, then `enable`
                         (> 0.5: arm the boards and follow setpoints; a rising edge also
                         acknowledges a latched driver fault and clears the boards' faults)
      sensor outputs     `q_<joint>` (rad), `dq_<joint>` (rad/s), `i_<joint>` (A) per joint, then
                         `status_<joint>` (0 ok, else the board's JointStatus code: 1 disabled,
                         2 position limit, 3 overcurrent, 4 heartbeat lost), then `stale_<joint>`
                         (1 when this cycle's reply is missing, late or corrupt), then
                         `fault` (1.0 while in the error state), `fault_joint` (index of the
                         joint that caused it, -1 none), `fault_board` (its board node, -1 none),
                         `fault_code` (a FaultKind)
    Measurements lag one cycle: the replies read in cycle k answer the setpoints of cycle k-1.
    The heartbeat goes out in the sense pass, and when the control pass is gated off (group
    inactive) the sense pass re-sends the last setpoints, so measurements keep flowing and the
    boards' watchdogs stay quiet while the coordination layer holds the group.

    The bus is configured like python-can's `can.Bus`: `interface`, `channel`, `bitrate`, `fd`
    (STATE/SETPOINT are CAN FD frames, one per board) and any further `bus_options` (e.g.
    `data_bitrate`). The default is the `virtual` interface on a channel of its own with
    simulated boards. On hardware only the configuration changes:

        JointDriver("arm", joints, interface="socketcan", channel="can0", bitrate=1_000_000)

    after bringing the link up with FD enabled, e.g.
    `ip link set can0 up type can bitrate 1000000 dbitrate 5000000 fd on` (socketcan takes the
    bit rates from the link, python-can passes `fd=True` to open an FD socket). With
    interface=None python-can reads its own configuration (~/.canrc, CAN_INTERFACE,
    CAN_CHANNEL). Pass `bus` to use an open bus instead (a FaultyBus around one, in tests).

    Simulated boards: `boards="auto"` (default) creates a SimulatedBoards set for `joints` when
    the interface is virtual; pass a SimulatedBoards you made (to reach its joints and faults;
    one driver per set, since the driver steps it), or None for none.
    `board_timing="step"` advances them by `time.dt` inside sense(), in lock with the bus,
    integrating in ticks of `board_period` (1 ms: the boards' 1 kHz firmware loop; larger ticks
    cost less simulation time): deterministic on the simulated clock, and on the real-time
    clock the boards cost no thread of their own. `"thread"` runs their loop at
    `board_rate_hz` from start() to stop(), concurrently with the driver (a test of the
    driver's timing on a live bus; each such thread competes with the control loop for the
    interpreter).

    Host stalls: staleness counts in the driver's own cycles. A cycle right after this
    executor overran (`time.missed > 0`) in which every board is late is a stall of the host,
    not of the boards: its elements are marked stale, `counters.host_stalls` counts it, and no
    joint comes nearer to a fault. Stepped boards get the overrun too and their heartbeat
    watchdogs skip it (SimulatedBoards.advance).

    Frames: every frame sent and received is passed to `frame_listeners` (callables or
    python-can Listeners, e.g. a recorder topic or can.BLFWriter) with the cycle time as
    timestamp (`frame_timestamps="bus"` keeps the interface's own); `log_file="run.blf"` writes
    one through python-can's Logger (.blf, .asc, .log, .csv, ... by suffix).
    """

    stale_limit = Parameter(10, range=(1, 100_000),
                            doc="consecutive cycles without a valid reply (or joint enable "
                                "confirmation) before a joint puts the driver in error state")
    reply_wait = Parameter(0.0, range=(0.0, 0.01),
                           doc="seconds sense() may wait for replies still missing "
                               "(0: take what has arrived; a cycle never blocks longer)")
    finite_controller_inputs = True  # the kernel holds NaN/inf setpoints (mcaframe.finite_guard)
    disable_on_fault = Parameter(False,
                                 doc="on entering the error state send DISABLE to every board "
                                     "(default off: healthy joints keep running, the "
                                     "coordination layer decides)")

    def __init__(
        self,
        name: str,
        joints: Sequence[JointSpec],
        *,
        interface: str | None = "virtual",
        channel: str | int | None = None,
        bitrate: int | None = 1_000_000,
        bus_options: dict | None = None,
        bus: can.BusABC | None = None,
        boards: SimulatedBoards | str | None = "auto",
        board_timing: str = "step",
        board_rate_hz: float = 1000.0,
        board_period: float = 0.001,
        frame_listeners: Sequence[can.Listener | FrameCallback] = (),
        frame_timestamps: str = "cycle",
        log_file: str | None = None,
        event_history: int = 1000,
        **parameter_values,
    ):
        joints = list(joints)
        try:
            check_layout(joints)
        except p.ProtocolError as error:
            raise CanDriverError(f"JointDriver '{name}': {error}") from None
        if board_timing not in ("step", "thread"):
            raise CanDriverError(f"JointDriver '{name}': board_timing must be 'step' or "
                                 f"'thread', got {board_timing!r}")
        if isinstance(boards, str) and boards != "auto":
            raise CanDriverError(f"JointDriver '{name}': boards must be 'auto', None or a "
                                 f"SimulatedBoards, got {boards!r}")
        if frame_timestamps not in ("cycle", "bus"):
            raise CanDriverError(f"JointDriver '{name}': frame_timestamps must be 'cycle' or "
                                 f"'bus', got {frame_timestamps!r}")
        names = [j.name for j in joints]
        super().__init__(
            name,
            controller_inputs=[f"q_{n}" for n in names] + ["enable"],
            sensor_outputs=(
                [f"q_{n}" for n in names] + [f"dq_{n}" for n in names]
                + [f"i_{n}" for n in names] + [f"status_{n}" for n in names]
                + [f"stale_{n}" for n in names]
                + ["fault", "fault_joint", "fault_board", "fault_code"]
            ),
            **parameter_values,
        )
        self.joints = joints
        if interface == "virtual" and channel is None and bus is None:
            channel = f"mcaframe-{name}-{next(_channel_numbers)}"
        self.bus_config = {"interface": interface, "channel": channel, "bitrate": bitrate,
                           "fd": True, **(bus_options or {})}
        self._given_bus = bus
        self._boards_option = boards
        self.board_timing = board_timing
        self.board_rate_hz = board_rate_hz
        self.board_period = board_period
        self.frame_listeners: list[FrameCallback] = [as_callback(x) for x in frame_listeners]
        self.fault_listeners: list[Callable[[FaultEvent], None]] = []
        self.frame_timestamps = frame_timestamps
        self.log_file = log_file
        self.events: deque[FaultEvent] = deque(maxlen=event_history)
        self.counters = DriverCounters()
        self.bus: can.BusABC | None = None
        self.boards: SimulatedBoards | None = boards if isinstance(boards, SimulatedBoards) \
            else None
        self._own_bus = False
        self._link_bus: can.BusABC | None = None  # the bus _put and _poll were made for
        self._own_boards = False
        self._logger: can.Listener | None = None
        n = len(joints)
        self._n = n
        self._bounds = [j.plausible_bounds() for j in joints]
        layout = board_joints(joints)  # node -> joint indices in slot order
        self._board_of = [j.board for j in joints]
        self._first_joint_of = {node: indices[0] for node, indices in layout.items()}
        # per board: (SETPOINT id, joint indices, frame length, packer);
        # STATE id -> (indices, length, unpacker, node)
        self._setpoint_frames = [
            (p.SETPOINT_BASE + node, tuple(indices), p.frame_length(len(indices)),
             p.setpoint_struct(len(indices)).pack)
            for node, indices in layout.items()
        ]
        self._state_frames = {
            p.STATE_BASE + node: (tuple(indices), p.frame_length(len(indices)),
                                  p.state_struct(len(indices)).unpack, node)
            for node, indices in layout.items()
        }
        self._no_joints_fresh = [False] * n
        self._no_joints_missing = [0] * n
        self._no_joints_stale = [0.0] * n
        self._all_joints_stale = [1.0] * n
        # q, dq, i, status, stale, then fault, fault_joint, fault_board, fault_code
        self._pack_values = struct.Struct(f"={5 * n + 4}d").pack_into
        self.reset()

    @property
    def nodes(self) -> tuple[int, ...]:
        """The board nodes this driver talks to, in frame order."""
        return tuple(arbitration_id - p.SETPOINT_BASE
                     for arbitration_id, _, _, _ in self._setpoint_frames)

    # ---- run state and lifecycle -----------------------------------------------------------------
    def reset(self) -> None:
        """The run state of a fresh start, and the outputs before the first reply."""
        n = self._n
        self._seq = 0
        self._heartbeat = 0
        self._asked = False  # a SETPOINT round was sent since the last sense pass
        self._ever_asked = False
        self._controlled = False  # control() ran since the last sense pass
        self._last_setpoints: list[float] = []
        self._fresh = [False] * n
        self._missing = [0] * n
        self._problem = [FaultKind.STALE] * n
        self._confirmed = [False] * n
        self._armed = False
        self._enable_input = False
        self._arm_cycle = 0
        self._bus_error_cycles = 0
        self._bus_error_now = 0
        self._resend_enable: list[int] = []
        self.in_error = False
        self.fault_kind = FaultKind.NONE
        self.fault_joint = -1
        self.fault_board = -1
        self._reported: set[tuple[FaultKind, int, int]] = set()
        self.board_states: dict[int, p.BoardStatus] = {}
        self._alive: set[int] = set()  # boards that answered since start()
        self._write_initial_outputs()

    def _write_initial_outputs(self) -> None:
        n = self._n
        so = self.so
        so[:] = 0.0
        so[3 * n:4 * n] = float(p.JointStatus.DISABLED)
        so[4 * n:5 * n] = 1.0  # nothing measured yet
        so[5 * n + 1] = -1.0
        so[5 * n + 2] = -1.0
        self._values = so[:5 * n].tolist()  # q, dq, i, status, stale: written back each sense

    def start(self) -> None:
        """Open the bus (and simulated boards, logger), then reset; nothing is sent until the
        first cycle."""
        if self._given_bus is not None:
            self.bus = self._given_bus
        else:
            config = {k: v for k, v in self.bus_config.items() if v is not None}
            try:
                self.bus = can.Bus(**config)
            except (can.CanError, OSError, ValueError, ImportError) as error:
                raise CanDriverError(
                    f"{self.path}: cannot open CAN bus {config}: {type(error).__name__}: {error}"
                ) from error
            self._own_bus = True
        if self._boards_option == "auto" and self.boards is None \
                and self.bus_config["interface"] == "virtual" and self._given_bus is None:
            # the boards' heartbeat watchdog must outlast a few driver periods
            self.boards = SimulatedBoards(self.joints, interface="virtual",
                                          channel=self.bus_config["channel"],
                                          period=self.board_period,
                                          heartbeat_timeout=max(0.05, 5 * self.time.period))
            self._own_boards = True
        if self.boards is not None and self.board_timing == "thread":
            self.boards.start(self.board_rate_hz)
        if self.log_file is not None:
            self._logger = can.Logger(self.log_file)
            self.frame_listeners.append(self._logger.on_message_received)
        self.counters = DriverCounters()
        super().start()

    def stop(self) -> None:
        """Brake every board, then close what start() opened."""
        if self.bus is not None:
            self._send_frame(p.COMMAND_ID, p.encode_command(p.Command.DISABLE, 0))
        if self.boards is not None:
            if self.board_timing == "thread":
                self.boards.stop()
            else:
                self.boards.advance(0.0)  # let the boards hear the DISABLE
            if self._own_boards:
                self.boards.close()
                self.boards = None
                self._own_boards = False
        if self._logger is not None:
            if self._logger.on_message_received in self.frame_listeners:
                self.frame_listeners.remove(self._logger.on_message_received)
            self._logger.stop()
            self._logger = None
        if self.bus is not None and self._own_bus:
            self.bus.shutdown()
        self.bus = None
        self._link_bus = None
        self._own_bus = False

    def record_side_topics(self, recorder) -> RecorderFrames:
        """Every frame this driver sends and receives goes into the run's log on
        `/can/<bus>` (see `bus_name`), one message per cycle, decodable against
        joint_boards.dbc."""
        frames = _DriverFrames(self, recorder, self.bus_name)
        self.frame_listeners.append(frames)
        return frames

    @property
    def bus_name(self) -> str:
        """The bus's name in logs: the channel of a hardware interface (`can0`), else the
        driver's path (virtual channels are process-local names, often with a counter)."""
        channel = self.bus_config["channel"]
        if self.bus_config["interface"] not in (None, "virtual") and channel is not None:
            return str(channel)
        return self.path

    def safe_state(self) -> None:
        if self.bus is not None:
            self._send_frame(p.COMMAND_ID, p.encode_command(p.Command.DISABLE, 0))

    # ---- sense: replies in ----
    def sense(self) -> None:
        boards = self.boards
        time = self.time
        host_stalled = time.missed > 0  # this executor overran: the whole host stood still
        if boards is not None and self.board_timing == "step":
            boards.advance(time.dt, max(0.0, time.dt - time.period) if host_stalled else 0.0)
        n = self._n
        fresh = self._fresh
        fresh[:] = self._no_joints_fresh
        asked = self._asked  # a round went out since the last sense pass
        self._asked = False
        self._bus_error_now = 0
        self._drain()
        if self.reply_wait > 0.0 and asked and not all(fresh):
            deadline = _time.monotonic() + self.reply_wait
            while not all(fresh):
                remaining = deadline - _time.monotonic()
                if remaining <= 0.0 or not self._receive_one(remaining):
                    break
        values = self._values
        if asked and all(fresh):  # the usual cycle: every joint answered
            self._missing[:] = self._no_joints_missing
            values[4 * n:5 * n] = self._no_joints_stale
        elif asked and host_stalled and not any(fresh):
            # every board late at once, right after this executor's own overrun: the host
            # stood still, not the boards. The data is stale, but no joint is a step nearer
            # to its fault (a dead board stays silent after the host has caught up).
            values[4 * n:5 * n] = self._all_joints_stale
            self.counters.host_stalls += 1
        elif asked:
            missing = self._missing
            limit = self.stale_limit
            for k in range(n):
                if fresh[k]:
                    missing[k] = 0
                    values[4 * n + k] = 0.0
                    continue
                values[4 * n + k] = 1.0
                missing[k] += 1
                self.counters.missing += 1
                if missing[k] == 1:
                    self._event(self._problem[k], "warning", k,
                                "no valid reply this cycle")
                if missing[k] >= limit:
                    self._enter_error(self._problem[k], k,
                                      f"no valid reply for {missing[k]} cycles")
        if self._bus_error_now:
            self._bus_error_cycles += 1
            if self._bus_error_cycles >= self.stale_limit:
                self._enter_error(FaultKind.BUS_ERROR, -1,
                                  f"bus errors in {self._bus_error_cycles} consecutive cycles")
        else:
            self._bus_error_cycles = 0
        # one copy into the plan buffer instead of 5n element writes: struct packs the floats
        # straight into it, half the cost of numpy converting a list. The fault elements are
        # published here too, also for faults found in control(): sensor outputs belong to
        # the sense pass (Module.output_passes), where consumers read them in place.
        so = self.so
        fault = (1.0 if self.in_error else 0.0, self.fault_joint, self.fault_board,
                 int(self.fault_kind))
        if so.flags.c_contiguous and so.flags.writeable:
            self._pack_values(so, 0, *values, *fault)
        else:
            so[:5 * n + 4] = (*values, *fault)
        if self._armed:
            self._check_enabling()
        # the PC is alive whether or not this group's control pass runs
        self._heartbeat = (self._heartbeat + 1) & 0xFFFF
        self._send_frame(p.HEARTBEAT_ID, p.encode_heartbeat(self._heartbeat))
        if self._ever_asked and not self._controlled:
            # control() did not run last cycle (group gated off by the coordination layer):
            # keep measuring, with the setpoints held at their last values
            self._send_round(self._last_setpoints)
        self._controlled = False

    def _relink(self) -> None:
        """Per-frame send/poll for the current bus (it may be swapped, e.g. for a FaultyBus)."""
        bus = self.bus
        self._put = sender(bus)
        self._poll = poller(bus)
        self._link_bus = bus

    def _drain(self) -> None:
        if self.bus is not self._link_bus:
            self._relink()
        poll = self._poll
        handle = self._handle
        for _ in range(4 * self._n + 64):  # bounded: a babbling bus cannot hold the cycle
            try:
                message = poll()
            except can.CanError as error:
                self.counters.rx_errors += 1
                self._bus_error(f"receive failed: {error}")
                return
            if message is None:
                return
            handle(message)

    def _receive_one(self, timeout: float) -> bool:
        try:
            message = self.bus.recv(timeout)
        except can.CanError as error:
            self.counters.rx_errors += 1
            self._bus_error(f"receive failed: {error}")
            return False
        if message is None:
            return False
        self._handle(message)
        return True

    def _handle(self, message: can.Message) -> None:
        self.counters.rx += 1
        if self.frame_listeners:
            if self.frame_timestamps == "cycle":
                message.timestamp = self.time.now
            for listener in self.frame_listeners:
                listener(message)
        if message.is_error_frame:
            self.counters.error_frames += 1
            self._bus_error("CAN error frame received")
            return
        arbitration_id = message.arbitration_id
        board = self._state_frames.get(arbitration_id)
        if board is None:
            node = arbitration_id - p.BOARD_STATUS_BASE
            if node in self._first_joint_of:
                self._board_status(node, message.data)
            else:
                self.counters.ignored += 1
            return
        indices, length, unpack, node = board
        self._alive.add(node)
        data = message.data
        if len(data) != length:
            for k in indices:
                self._corrupt(k, f"STATE frame with {len(data)} bytes, expected {length}")
            return
        raw = unpack(data)
        expected_seq = self._seq & 0x0F
        fresh = self._fresh
        bounds = self._bounds
        values = self._values
        problem = self._problem
        n = self._n
        base = 0
        for k in indices:
            position = ((raw[base + 1] << 16) | raw[base]) * _POSITION_SCALE
            velocity = raw[base + 2] * _VELOCITY_SCALE
            current = raw[base + 3] * _CURRENT_SCALE
            last = raw[base + 4]
            base += 5
            status = last & 0x0F
            low, high, v_max, i_max = bounds[k]
            if status > _HIGHEST_STATUS or not (
                    low <= position <= high and -v_max <= velocity <= v_max
                    and -i_max <= current <= i_max):
                self._corrupt(k, f"implausible STATE q={position:.6f} dq={velocity:.3f} "
                                 f"i={current:.3f} status={status}")
                continue
            problem[k] = _STALE
            if last >> 4 != expected_seq or fresh[k]:
                self.counters.late += 1
                continue
            fresh[k] = True
            values[k] = position
            values[n + k] = velocity
            values[2 * n + k] = current
            values[3 * n + k] = status
            if status:
                self._judge_status(k, status)
            else:
                self._confirmed[k] = True

    def _judge_status(self, k: int, status: int) -> None:
        if status != _DISABLED:
            self._enter_error(_KIND_OF_STATUS[p.JointStatus(status)], k,
                              f"board reports {p.JointStatus(status).name}")
        elif self._armed and self._confirmed[k]:
            self._enter_error(FaultKind.BOARD_RESET, k,
                              "joint reports DISABLED while armed (board lost its enable)")

    def _board_status(self, node: int, data: bytes | bytearray) -> None:
        try:
            status = p.decode_board_status(data)
        except p.ProtocolError as error:
            self._event(FaultKind.CORRUPT_FRAME, "warning", -1, str(error), board=node)
            return
        self.board_states[node] = status
        if status.state == p.BoardState.BOOT and node in self._alive:  # not its power-up
            self._alive.discard(node)
            k = self._first_joint_of[node]
            if self._armed:
                self._enter_error(FaultKind.BOARD_RESET, k, "board sent a boot message",
                                  board=node)
            else:
                self._event(FaultKind.BOARD_RESET, "warning", k, "board sent a boot message",
                            board=node)

    def _corrupt(self, k: int, detail: str) -> None:
        self.counters.corrupt += 1
        self._problem[k] = FaultKind.CORRUPT_FRAME
        self._event(FaultKind.CORRUPT_FRAME, "warning", k, detail)

    def _bus_error(self, detail: str) -> None:
        self._bus_error_now += 1
        self._event(FaultKind.BUS_ERROR, "warning", -1, detail)

    def _check_enabling(self) -> None:
        """After arming, joints must report OK within stale_limit cycles; resend ENABLE
        to boards still disabled (an ENABLE frame can be lost like any other)."""
        confirmed = self._confirmed
        if all(confirmed):
            return
        waited = self.time.cycle - self._arm_cycle
        values = self._values
        n = self._n
        pending_nodes = set()
        for k in range(n):
            if not confirmed[k] and values[3 * n + k] == _DISABLED:
                if waited >= self.stale_limit:
                    self._enter_error(FaultKind.ENABLE_TIMEOUT, k,
                                      f"still DISABLED {waited} cycles after enable")
                else:
                    pending_nodes.add(self._board_of[k])
        self._resend_enable = sorted(pending_nodes)

    # ---- control: setpoints out ----
    def control(self) -> None:
        n = self._n
        ci = self.ci
        enable = bool(ci[n] > 0.5)
        rising = enable and not self._enable_input
        falling = self._enable_input and not enable
        self._enable_input = enable
        if rising:
            self._arm()
        elif falling and self._armed:
            self._armed = False
            self._send_frame(p.COMMAND_ID, p.encode_command(p.Command.DISABLE, 0))
        elif self._armed and self._resend_enable:
            for node in self._resend_enable:
                self._send_frame(p.COMMAND_ID, p.encode_command(p.Command.ENABLE, node))
        self._resend_enable = []
        self._send_round(self.ci.tolist())
        self._controlled = True

    def _send_round(self, setpoints: list[float]) -> None:
        """One SETPOINT frame per board; the next sense pass expects their replies."""
        self._seq = seq = (self._seq + 1) & 0xFF
        flags = p.ENABLE_FLAG if self._armed else 0
        measured = self.so
        send = self._send_frame
        for arbitration_id, indices, _length, pack in self._setpoint_frames:
            raw: list[int] = []
            for k in indices:
                q = setpoints[k]
                if not _isfinite(q):
                    q = setpoints[k] = float(measured[k])
                    self._event(FaultKind.BAD_SETPOINT, "warning", k,
                                "non-finite setpoint; holding the measured position")
                raw_q = round(q / _POSITION_SCALE)
                raw_q = _INT32_MIN if raw_q < _INT32_MIN else _INT32_MAX if raw_q > _INT32_MAX \
                    else raw_q
                raw += (raw_q, 0, seq, flags)
            if not send(arbitration_id, pack(*raw), True):
                for k in indices:
                    self._problem[k] = FaultKind.BUS_ERROR
        self._last_setpoints = setpoints
        self._asked = True
        self._ever_asked = True

    def _arm(self) -> None:
        self._armed = True
        self._arm_cycle = self.time.cycle
        self._confirmed = [False] * self._n
        if self.in_error:
            self._event(self.fault_kind, "info", self.fault_joint,
                        "error state acknowledged by enable", board=self.fault_board)
        self.in_error = False
        self.fault_kind = FaultKind.NONE
        self.fault_joint = self.fault_board = -1
        self._reported.clear()
        self._send_frame(p.COMMAND_ID, p.encode_command(p.Command.ENABLE, 0))

    def _send_frame(self, arbitration_id: int, data: bytes, fd: bool = False) -> bool:
        if self.bus is not self._link_bus:
            self._relink()
        now = self.time.now
        try:
            frame = self._put(arbitration_id, data, now, fd)
        except can.CanError as error:
            self.counters.tx_errors += 1
            self._bus_error(f"send of 0x{arbitration_id:03x} failed: {error}")
            return False
        self.counters.tx += 1
        if self.frame_listeners:
            if frame is None:  # the virtual shortcut made only the receivers' copies
                frame = new_frame(arbitration_id, data, now, fd)
            for listener in self.frame_listeners:
                listener(frame)
        return True

    # ---- reporting ----
    def _enter_error(self, kind: FaultKind, k: int, detail: str, board: int | None = None) -> None:
        board = (self._board_of[k] if k >= 0 else -1) if board is None else board
        key = (kind, k, board)
        if key in self._reported:
            return
        self._reported.add(key)
        self._event(kind, "error", k, detail, board=board)
        if self.in_error:
            return
        self.in_error = True
        self.fault_kind = kind
        self.fault_joint = k
        self.fault_board = board
        if self.disable_on_fault:
            self._armed = False
            self._send_frame(p.COMMAND_ID, p.encode_command(p.Command.DISABLE, 0))

    def _event(self, kind: FaultKind, severity: str, k: int, detail: str,
               board: int | None = None) -> None:
        if board is None:
            board = self._board_of[k] if k >= 0 else -1
        event = FaultEvent(
            cycle=self.time.cycle, time=self.time.now, kind=kind, severity=severity,
            joint=self.joints[k].name if k >= 0 else None, joint_index=k, board=board,
            detail=detail,
        )
        self.events.append(event)
        for listener in self.fault_listeners:
            listener(event)

    def errors(self) -> list[FaultEvent]:
        """The error events kept in `events` (warnings left out)."""
        return [e for e in self.events if e.severity == "error"]


class _DriverFrames(RecorderFrames):
    """A driver's frames into a recorder, detached from the driver when the recorder closes."""

    def __init__(self, driver: JointDriver, recorder, bus: str):
        super().__init__(recorder, bus)
        self._driver = driver

    def close(self) -> None:
        super().close()
        if self in self._driver.frame_listeners:
            self._driver.frame_listeners.remove(self)
