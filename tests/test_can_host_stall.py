"""A stall of the host is not a broken robot: simulated boards share the host with the driver,
so a cycle the executor overran must not look like dead boards or a lost PC heartbeat, while a
board that really stops answering, or a PC that really stops sending, is still caught."""

import time

import pytest
from test_can_boards import Pc
from test_can_driver import Rig

from mcaframe.modules.can import FaultKind, JointStatus, joint_layout, protocol

LIMIT = 5
STALL_S = 0.08  # eight 10 ms cycles: longer than the boards' 50 ms heartbeat watchdog


@pytest.fixture
def rig():
    r = Rig(stale_limit=LIMIT)
    r.step(3, enable=1.0)
    yield r
    r.close()


def overrun_cycle(rig, dt=STALL_S, missed=None):
    """One cycle as the real-time executor runs it after an overrun: dt covers the stall and
    `missed` counts the slots it dropped."""
    time_ = rig.time
    time_.cycle, time_.now, time_.dt = rig.k, rig.k * rig.period, dt
    time_.missed = round(dt / rig.period) - 1 if missed is None else missed
    rig.plan.cycle()
    time_.missed, time_.dt = 0, rig.period
    rig.k += 1


def test_stepped_boards_do_not_count_a_host_stall_against_the_heartbeat(rig):
    rig.step(20, q_b=1.0)
    overrun_cycle(rig)
    rig.step(150, q_b=1.0)
    assert rig.out("fault") == 0.0
    assert all(board.armed for board in rig.boards.boards.values())
    assert rig.out("status_b") == JointStatus.OK
    assert rig.out("q_b") == pytest.approx(1.0, abs=1e-3)


def test_the_same_gap_without_an_overrun_is_a_lost_heartbeat(rig):
    """Boards integrating 80 ms without hearing the PC, while its executor kept its grid, brake:
    the watchdog is only excused for time the host itself stood still."""
    rig.step(20, q_b=1.0)
    overrun_cycle(rig, missed=0)
    rig.step(3)
    assert rig.out("fault") == 1.0
    assert rig.out("fault_code") == FaultKind.HEARTBEAT_LOST


def test_every_board_late_after_an_overrun_is_stale_but_no_step_to_a_fault(rig):
    for node in (1, 2, 3):
        rig.bus.silence_board(node)
    for _ in range(2 * LIMIT):  # a long stall, seen as overrun after overrun
        overrun_cycle(rig, dt=rig.period * 2, missed=1)
        assert rig.out("stale_a") == 1.0 and rig.out("stale_f") == 1.0
    assert rig.out("fault") == 0.0
    assert rig.driver.counters.host_stalls == 2 * LIMIT
    for node in (1, 2, 3):
        rig.bus.silence_board(node, False)
    rig.step(2)
    assert rig.out("stale_a") == 0.0 and rig.out("fault") == 0.0


def test_a_dead_board_is_still_caught_across_host_stalls(rig):
    rig.bus.silence_board(2)
    overrun_cycle(rig, dt=rig.period * 2, missed=1)  # only board 2 late: not a host stall
    for _ in range(LIMIT):
        rig.step(1)
    assert rig.out("fault") == 1.0 and rig.out("fault_code") == FaultKind.STALE
    assert rig.driver.counters.host_stalls == 0


def test_every_board_silent_without_an_overrun_is_a_fault(rig):
    """A cut cable looks like every board late at once, but the executor kept its grid."""
    for node in (1, 2, 3):
        rig.bus.silence_board(node)
    rig.step(LIMIT + 1)
    assert rig.out("fault") == 1.0


def _armed_after(pc, settle_cycles=20):
    for _ in range(settle_cycles):  # heartbeats resume after the stall; let the boards tick
        pc.heartbeat()
        time.sleep(0.002)
    return {node: board.armed for node, board in pc.boards.boards.items()}


def test_board_thread_excuses_a_stall_it_shared_with_the_pc():
    pc = Pc(joint_layout(["a", "b", "c"], 2), heartbeat_timeout=0.05)
    try:
        pc.boards.start(rate_hz=1000.0)
        pc.command(protocol.Command.ENABLE)
        pc.heartbeat()
        assert _wait(lambda: all(b.armed for b in pc.boards.boards.values()))
        with pc.boards.hold():  # host stalls: no heartbeat sent, no board tick
            time.sleep(0.2)
        assert _armed_after(pc) == {1: True, 2: True}
    finally:
        pc.close()


def test_board_thread_still_brakes_when_only_the_pc_goes_quiet():
    pc = Pc(joint_layout(["a", "b", "c"], 2), heartbeat_timeout=0.05)
    try:
        pc.boards.start(rate_hz=1000.0)
        pc.command(protocol.Command.ENABLE)
        pc.heartbeat()
        assert _wait(lambda: all(b.armed for b in pc.boards.boards.values()))
        assert _wait(lambda: not any(b.armed for b in pc.boards.boards.values()), limit=2.0)
        assert pc.boards.joint("a").status == JointStatus.HEARTBEAT_LOST
    finally:
        pc.close()


def _wait(condition, limit=1.0):
    """Functional wait for a thread's reaction (not a timing check)."""
    end = time.monotonic() + limit
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.002)
    return condition()
