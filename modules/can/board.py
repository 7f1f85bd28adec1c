"""Simulated joint controller boards: the embedded default when no CAN hardware is attached.

A `SimulatedBoard` is one node's firmware: it answers each SETPOINT frame at once with the
STATE frame of its joints, watches the PC heartbeat while armed, runs its joints' loops every
tick and reports latched faults in BOARD_STATUS frames. `SimulatedBoards` puts several boards
on one python-can connection (like boards behind one bus segment; one connection keeps the
virtual bus's per-receiver copy cost low) and drives them either

* in lock with the bus: `boards.advance(dt)` handles every pending frame, then integrates `dt`
  in ticks of `period`; deterministic, so tests and simulated runs are repeatable, and the
  default on the real-time clock too (the driver steps its boards once per cycle); or
* in a thread: `boards.start(rate_hz)` runs the same firmware in a thread that wakes on every
  frame and ticks at `rate_hz` (1 kHz by default); `boards.stop()` ends it.

Simulated boards share the host with the PC side, so a stall of the host (a busy machine, a
long garbage collection) stops both. Their heartbeat watchdogs do not count such a stall: in
lock with the bus the driver passes it (`advance(dt, host_stall=...)`, the part of `dt` its own
executor overran), and the thread notices its own late wake-up. A board whose PC really stops
sending heartbeats while the host runs still brakes, as hardware would.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

import can

from . import protocol as p
from .joint_model import JointModel
from .spec import JointSpec, check_layout
from .virtual_link import poller, sender

SendFrame = Callable[[int, bytes], None]
_HOST_STALL_TICKS = 3  # a thread wake-up later than this many ticks is a stall of the host
_POSITION_SCALE = p.POSITION_SCALE
_VELOCITY_SCALE = p.VELOCITY_SCALE
_CURRENT_SCALE = p.CURRENT_SCALE
_Q_LOW, _Q_HIGH = p.STATE_RAW_POSITION_RANGE
_S_LOW, _S_HIGH = p.RAW_INT16_RANGE
_ENABLE = p.ENABLE_FLAG
_OK = p.JointStatus.OK
_DISABLED = p.JointStatus.DISABLED


class SimulatedBoard:
    """One controller board (CAN node) serving a few joints."""

    def __init__(
        self,
        node: int,
        joints: Sequence[JointSpec],
        send: SendFrame,
        *,
        heartbeat_timeout: float = 0.05,
        boot_time: float = 0.02,
        status_period: float = 0.1,
        now: float = 0.0,
    ):
        p.check_node(node)
        self.node = node
        self.models = [JointModel(spec) for spec in sorted(joints, key=lambda j: j.slot)]
        self.length = p.frame_length(len(self.models))
        self._unpack_setpoints = p.setpoint_struct(len(self.models)).unpack
        self._pack_states = p.state_struct(len(self.models)).pack
        self._state_id = p.state_id(node)
        self.heartbeat_timeout = heartbeat_timeout
        self.boot_time = boot_time
        self.status_period = status_period
        self.armed = False
        self.silent = False  # a hung board: hears nothing, says nothing
        self.booting_until: float | None = None
        self.booted_at = now
        self.last_heartbeat = now
        self.last_status = now
        self.last_error = 0
        self.last_error_slot = -1
        self.status_counter = 0
        self.resets = 0
        self.bad_frames = 0  # frames addressed to this board that it could not use
        self._send = send
        self.send_status(now, state=p.BoardState.BOOT)  # power-up announcement

    # ---- frames in ----
    def handle(self, arbitration_id: int, data: bytes | bytearray, now: float) -> None:
        if self.silent or self.booting_until is not None:
            return
        if arbitration_id == p.HEARTBEAT_ID:
            self.last_heartbeat = now
            return
        if arbitration_id == p.COMMAND_ID:
            self._command(data, now)
            return
        if arbitration_id != p.SETPOINT_BASE + self.node:
            return
        if len(data) != self.length:
            self.bad_frames += 1
            return
        raw = self._unpack_setpoints(data)
        armed = self.armed
        # the STATE reply is encoded in the same pass (protocol.encode_states, inlined)
        reply: list[int] = []
        base = 0
        for joint in self.models:
            joint.setpoint = raw[base] * _POSITION_SCALE
            joint.velocity_ff = raw[base + 1] * _VELOCITY_SCALE
            fault = joint.fault
            joint.follow = follow = armed and bool(raw[base + 3] & _ENABLE) and not fault
            status = fault or (_OK if follow else _DISABLED)
            raw_q = round(joint.position / _POSITION_SCALE)
            raw_q = _Q_LOW if raw_q < _Q_LOW else _Q_HIGH if raw_q > _Q_HIGH else raw_q
            raw_v = round(joint.velocity / _VELOCITY_SCALE)
            raw_i = round(joint.current / _CURRENT_SCALE)
            reply += (
                raw_q & 0xFFFF,
                raw_q >> 16,
                _S_LOW if raw_v < _S_LOW else _S_HIGH if raw_v > _S_HIGH else raw_v,
                _S_LOW if raw_i < _S_LOW else _S_HIGH if raw_i > _S_HIGH else raw_i,
                (status & 0x0F) | ((raw[base + 2] & 0x0F) << 4),
            )
            base += 4
        self._send(self._state_id, self._pack_states(*reply))

    def _command(self, data: bytes | bytearray, now: float) -> None:
        try:
            command, node = p.decode_command(data)
        except p.ProtocolError:
            self.bad_frames += 1
            return
        if node not in (0, self.node):
            return
        if command == p.Command.ENABLE:
            for joint in self.models:
                joint.clear()
            self.armed = True
            self.last_heartbeat = now
            self.last_error, self.last_error_slot = 0, -1
            self.send_status(now)
        elif command == p.Command.DISABLE:
            self.armed = False
            for joint in self.models:
                joint.follow = False
            self.send_status(now)
        elif command == p.Command.RESET:
            self.reset(now)
        else:
            self.bad_frames += 1

    def excuse_host_stall(self, seconds: float, until: float) -> None:
        """The host (and so this simulated board's firmware) stood still for `seconds` before
        `until`: the PC could not send heartbeats either, so the watchdog does not count it."""
        self.last_heartbeat = min(self.last_heartbeat + seconds, until)

    # ---- time ----
    def tick(self, now: float, h: float) -> None:
        """One firmware loop iteration ending at `now`, integrating `h` seconds."""
        if self.silent:
            return
        if self.booting_until is not None:
            if now >= self.booting_until:
                self.booting_until = None
                self.booted_at = now
                self.send_status(now, state=p.BoardState.BOOT)
            return
        if self.armed and now - self.last_heartbeat > self.heartbeat_timeout:
            self.armed = False
            for joint in self.models:
                joint.latch(p.JointStatus.HEARTBEAT_LOST)
            self._record_fault(p.JointStatus.HEARTBEAT_LOST, 0, now)
        for slot, joint in enumerate(self.models):
            fault = joint.step(h)
            if fault is not None:
                self._record_fault(fault, slot, now)
        if now - self.last_status >= self.status_period:
            self.send_status(now)

    def _record_fault(self, fault: p.JointStatus, slot: int, now: float) -> None:
        self.last_error = int(fault)
        self.last_error_slot = slot
        self.send_status(now)

    def reset(self, now: float) -> None:
        """Reboot: brake, forget arming and faults, stay silent for `boot_time`."""
        self.resets += 1
        self.armed = False
        self.last_error, self.last_error_slot = 0, -1
        for joint in self.models:
            joint.follow = False
            joint.clear()
            joint.brake()
        self.booting_until = now + self.boot_time

    # ---- frames out ----
    @property
    def state(self) -> p.BoardState:
        if self.booting_until is not None:
            return p.BoardState.BOOT
        if any(j.fault != p.JointStatus.OK for j in self.models):
            return p.BoardState.FAULT
        return p.BoardState.ENABLED if self.armed else p.BoardState.READY

    def send_status(self, now: float, state: p.BoardState | None = None) -> None:
        self.last_status = now
        self.status_counter = (self.status_counter + 1) & 0xFF
        status = p.BoardStatus(
            state=int(self.state if state is None else state),
            error=self.last_error,
            joint=self.last_error_slot + 1,
            counter=self.status_counter,
            uptime_ms=max(0, int((now - self.booted_at) * 1000)),
        )
        self._send(p.board_status_id(self.node), p.encode_board_status(status))


class SimulatedBoards:
    """The boards serving `joints` (grouped by JointSpec.board) on one python-can connection.

    `interface`/`channel` follow python-can (`can.Bus(interface=..., channel=...)`); pass `bus`
    to use an existing connection instead. The set owns and closes what it opened.
    """

    def __init__(
        self,
        joints: Sequence[JointSpec],
        *,
        interface: str = "virtual",
        channel: str | None = None,
        bus: can.BusABC | None = None,
        period: float = 0.001,
        heartbeat_timeout: float = 0.05,
        boot_time: float = 0.02,
        status_period: float = 0.1,
        initial_positions: dict[str, float] | None = None,
    ):
        check_layout(joints)
        if bus is None and channel is None:
            raise p.ProtocolError("SimulatedBoards needs a channel (or a bus)")
        if not period > 0:
            raise p.ProtocolError(f"board period must be > 0, got {period}")
        for joint in joints:  # explicit integration of the velocity loop: keep it monotone
            bandwidth = joint.velocity_gain + joint.viscous / joint.inertia
            if period * bandwidth >= 1.0:
                raise p.ProtocolError(
                    f"board period {period * 1e3:g} ms is too long for joint '{joint.name}': "
                    f"its velocity loop ({bandwidth:.0f} 1/s) needs a period below "
                    f"{1e3 / bandwidth:.2f} ms; shorten the period or lower velocity_gain")
        self.joints = list(joints)
        self.period = period
        self.now = 0.0
        self._own_bus = bus is None
        self.bus = bus if bus is not None else can.Bus(interface=interface, channel=channel)
        self.send_errors = 0
        self._link_bus: can.BusABC | None = None  # the bus _put and _poll_one were made for
        self._lock = threading.RLock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._clock_origin = 0.0
        nodes = sorted({j.board for j in joints})
        self.boards: dict[int, SimulatedBoard] = {
            node: SimulatedBoard(
                node,
                [j for j in joints if j.board == node],
                self._send,
                heartbeat_timeout=heartbeat_timeout,
                boot_time=boot_time,
                status_period=status_period,
            )
            for node in nodes
        }
        self._routes: dict[int, SimulatedBoard] = {
            p.SETPOINT_BASE + node: board for node, board in self.boards.items()
        }
        self._models: dict[str, JointModel] = {
            model.spec.name: model for board in self.boards.values() for model in board.models
        }
        for name, position in (initial_positions or {}).items():
            model = self.joint(name)
            model.position = model.setpoint = position

    # ---- access for tests and fault injection ----
    def joint(self, name: str) -> JointModel:
        try:
            return self._models[name]
        except KeyError:
            raise p.ProtocolError(
                f"no simulated joint '{name}'; joints: {sorted(self._models)}"
            ) from None

    def board(self, node: int) -> SimulatedBoard:
        try:
            return self.boards[node]
        except KeyError:
            raise p.ProtocolError(f"no simulated board {node}; boards: {sorted(self.boards)}") \
                from None

    def board_of(self, joint_name: str) -> SimulatedBoard:
        return self.boards[self.joint(joint_name).spec.board]

    def reset_board(self, node: int) -> None:
        """Power-cycle one board now (what a brown-out or a watchdog reset does)."""
        with self._lock:
            self.board(node).reset(self._clock())

    def silence_board(self, node: int, silent: bool = True) -> None:
        """Make one board hang (hear and say nothing) or recover."""
        with self._lock:
            self.board(node).silent = silent

    @contextmanager
    def hold(self) -> Iterator[None]:
        """Hold every board's firmware while the block runs: what a stall of the host they
        share with the PC side does to simulated boards (fault injection, in thread mode)."""
        with self._lock:
            yield

    # ---- simulated time ----
    def advance(self, dt: float, host_stall: float = 0.0) -> None:
        """Handle every pending frame at the current time, then integrate `dt` seconds.

        `host_stall`: the part of `dt` during which the host stood still (the caller's
        executor overran); the joints integrate all of `dt`, the heartbeat watchdogs skip it."""
        if self._thread is not None:
            raise p.ProtocolError("advance() while the boards run in their own thread")
        with self._lock:
            self._poll(self.now)
            if host_stall > 0.0:
                for board in self.boards.values():
                    board.excuse_host_stall(min(host_stall, dt), self.now + dt)
            steps = max(1, round(dt / self.period))
            h = dt / steps
            for _ in range(steps):
                self.now += h
                for board in self.boards.values():
                    board.tick(self.now, h)

    def _relink(self) -> None:
        bus = self.bus
        self._put = sender(bus)
        self._poll_one = poller(bus)
        self._link_bus = bus

    def _poll(self, now: float) -> None:
        if self.bus is not self._link_bus:
            self._relink()
        poll = self._poll_one
        while (message := poll()) is not None:
            self._dispatch(message, now)

    def _dispatch(self, message: can.Message, now: float) -> None:
        if message.is_error_frame or message.is_remote_frame:
            return
        arbitration_id = message.arbitration_id
        board = self._routes.get(arbitration_id)
        if board is not None:
            board.handle(arbitration_id, message.data, now)
        elif arbitration_id in (p.COMMAND_ID, p.HEARTBEAT_ID):
            for board in self.boards.values():
                board.handle(arbitration_id, message.data, now)

    def _send(self, arbitration_id: int, data: bytes) -> None:
        if self.bus is not self._link_bus:
            self._relink()
        try:
            self._put(arbitration_id, data, self._clock(), len(data) > 8)
        except can.CanError:
            self.send_errors += 1

    # ---- real time ----
    def _clock(self) -> float:
        if self._thread is None:
            return self.now
        return time.monotonic() - self._clock_origin

    def start(self, rate_hz: float = 1000.0) -> None:
        """Run the boards' loops in a daemon thread at `rate_hz`, answering frames as they come."""
        if self._thread is not None:
            return
        if not rate_hz > 0:
            raise p.ProtocolError(f"board rate must be > 0, got {rate_hz}")
        self._stop.clear()
        self._clock_origin = time.monotonic() - self.now  # board time continues from self.now
        self._thread = threading.Thread(
            target=self._run, args=(1.0 / rate_hz,), name="mcaframe-can-boards", daemon=True
        )
        self._thread.start()

    def _run(self, tick_period: float) -> None:
        recv = self.bus.recv
        last_tick = self._clock()
        next_tick = last_tick + tick_period
        while not self._stop.is_set():
            try:
                message = recv(max(0.0, next_tick - self._clock()))
            except can.CanError:
                message = None
            with self._lock:
                while message is not None:
                    self._dispatch(message, self._clock())
                    try:
                        message = recv(0.0)
                    except can.CanError:
                        message = None
                now = self._clock()
                if now >= next_tick:
                    stalled = now - last_tick - _HOST_STALL_TICKS * tick_period
                    if stalled > 0.0:  # this thread could not run: the host stood still
                        for board in self.boards.values():
                            board.excuse_host_stall(stalled, now)
                    # after a stall, integrate at most two ticks: catching up on all of it
                    # would cost more CPU than the stall and stall the next cycle in turn
                    elapsed = min(now - last_tick, 2 * self.period)
                    steps = max(1, round(elapsed / self.period))
                    for _ in range(steps):
                        for board in self.boards.values():
                            board.tick(now, elapsed / steps)
                    last_tick = now
                    next_tick += tick_period
                    if next_tick < now:  # overran: skip the missed ticks, keep the grid
                        next_tick = now + tick_period
                self.now = now

    def stop(self) -> None:
        if self._thread is None:
            return
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.now = self._clock()
        self._thread = None

    @property
    def running(self) -> bool:
        return self._thread is not None

    def close(self) -> None:
        self.stop()
        if self._own_bus:
            self.bus.shutdown()

    def __enter__(self) -> SimulatedBoards:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
