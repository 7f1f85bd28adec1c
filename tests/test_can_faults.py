"""Every fault the driver must survive: detected in bounded cycles, reported with joint and
board, the rest of the joints keep running. Simulated clock, 100 Hz, stale_limit 5 unless set."""

import math

import pytest
from test_can_driver import Rig

from mcaframe.modules.can import FaultKind, JointStatus, protocol

LIMIT = 5


@pytest.fixture
def rig():
    r = Rig(stale_limit=LIMIT)
    r.step(3, enable=1.0)
    assert r.out("fault") == 0.0 and all(r.out(f"status_{j.name}") == 0 for j in r.joints)
    yield r
    r.close()


def cycles_until(rig, condition, limit=200):
    for n in range(1, limit + 1):
        rig.step(1)
        if condition():
            return n
    raise AssertionError(f"condition not met within {limit} cycles")


def assert_error(rig, kind, joint, board=None):
    assert rig.out("fault") == 1.0
    assert rig.out("fault_code") == kind
    assert rig.out("fault_joint") == (rig.index(joint) if joint else -1)
    board = rig.board(joint) if board is None and joint else board
    assert rig.out("fault_board") == (board if board is not None else -1)
    first = rig.driver.errors()[0]
    assert (first.kind, first.joint, first.board) == (kind, joint, board if board else -1)
    assert str(first).count(joint or "bus") >= 1  # the message names what failed


def assert_others_keep_running(rig, healthy=("a", "b")):
    """Healthy joints stay fresh and still follow a new setpoint after the fault."""
    rig.step(120, **{f"q_{name}": 0.4 for name in healthy})
    for name in healthy:
        assert rig.out(f"stale_{name}") == 0.0
        assert rig.out(f"status_{name}") == JointStatus.OK
        assert rig.out(f"q_{name}") == pytest.approx(0.4, abs=1e-3)


@pytest.mark.parametrize("how", ["bus", "board"])
def test_silent_board_goes_stale_then_error_naming_it(rig, how):
    if how == "bus":
        rig.bus.silence_board(2)  # its frames vanish on the wire
    else:
        rig.boards.silence_board(2)  # its firmware hangs
    n = cycles_until(rig, lambda: rig.out("fault") == 1.0)
    assert n <= LIMIT + 1
    assert_error(rig, FaultKind.STALE, "c")
    assert rig.out("stale_c") == 1.0 and rig.out("stale_d") == 1.0
    assert {e.joint for e in rig.driver.errors()} == {"c", "d"}  # both joints of board 2
    assert_others_keep_running(rig, ("a", "b", "e", "f"))


def test_board_reset_reported_with_board_and_recovered_by_enable(rig):
    rig.bus.reset_board(3)
    n = cycles_until(rig, lambda: rig.out("fault") == 1.0)
    boot_cycles = math.ceil(rig.boards.board(3).boot_time / rig.period)
    assert n <= boot_cycles + 2
    assert_error(rig, FaultKind.BOARD_RESET, "e")
    assert rig.boards.board(3).resets == 1
    assert_others_keep_running(rig, ("a", "b", "c", "d"))
    assert rig.out("status_e") == JointStatus.DISABLED  # the reset board waits for the PC
    rig.step(1, enable=0.0)
    rig.step(100, enable=1.0, q_e=-0.3)
    assert rig.out("fault") == 0.0
    assert rig.out("q_e") == pytest.approx(-0.3, abs=1e-3)


def test_reset_without_boot_message_is_still_caught_by_status(rig):
    rig.bus.block_ids({protocol.board_status_id(1)})  # the boot message gets lost
    rig.bus.reset_board(1)
    n = cycles_until(rig, lambda: rig.out("fault") == 1.0)
    assert n <= 5
    assert_error(rig, FaultKind.BOARD_RESET, "a")
    assert_others_keep_running(rig, ("c", "d", "e", "f"))


def test_one_implausible_slot_is_a_warning_and_a_stale_cycle_of_that_joint(rig):
    rig.bus.corrupt("range", count=1, board=2, slot=1)  # joint d
    rig.step(1)
    assert rig.out("stale_d") == 1.0 and rig.out("stale_c") == 0.0
    warning = rig.driver.events[-1]
    assert (warning.kind, warning.severity, warning.joint, warning.board) == (
        FaultKind.CORRUPT_FRAME, "warning", "d", 2)
    rig.step(1)
    assert rig.out("stale_d") == 0.0 and rig.out("fault") == 0.0
    assert rig.driver.counters.corrupt == 1


def test_one_frame_of_wrong_length_makes_the_boards_joints_stale_for_a_cycle(rig):
    rig.bus.corrupt("length", count=1, board=2)
    rig.step(1)
    assert [rig.out(f"stale_{n}") for n in "abcdef"] == [0, 0, 1, 1, 0, 0]
    warnings = [(e.kind, e.joint, e.board) for e in rig.driver.events][-4:-2]
    assert warnings == [(FaultKind.CORRUPT_FRAME, "c", 2), (FaultKind.CORRUPT_FRAME, "d", 2)]
    rig.step(1)
    assert rig.out("stale_c") == 0.0 and rig.out("fault") == 0.0


@pytest.mark.parametrize("kind", ["length", "range"])
def test_persistent_corruption_is_an_error_naming_the_joint(rig, kind):
    rig.bus.corrupt(kind, count=10_000, board=2, slot=0)
    n = cycles_until(rig, lambda: rig.out("fault") == 1.0)
    assert n <= LIMIT + 1
    assert_error(rig, FaultKind.CORRUPT_FRAME, "c")
    assert_others_keep_running(rig, ("a", "b", "e", "f"))


def test_ten_percent_frame_loss_is_survived_without_error():
    r = Rig(loss=0.10, seed=7, stale_limit=10)
    try:
        r.step(5, enable=1.0)
        missing_before = r.driver.counters.missing
        stale_cycles = 0
        for _ in range(400):
            r.step(1, q_a=0.5, q_f=-0.5)
            stale_cycles += sum(r.out(f"stale_{j.name}") for j in r.joints)
        assert r.bus.dropped > 0.1 * 400 * len(r.joints)  # the loss really happened
        # every lost request or reply is seen in its own cycle
        assert stale_cycles == r.driver.counters.missing - missing_before > 0
        warnings = [e for e in r.driver.events if e.kind == FaultKind.STALE]
        assert warnings and all(e.joint is not None and e.board > 0 for e in warnings)
        assert r.out("fault") == 0.0 and not r.driver.errors()
        assert r.out("q_a") == pytest.approx(0.5, abs=1e-3)
        assert r.out("q_f") == pytest.approx(-0.5, abs=1e-3)
    finally:
        r.close()


def test_frame_loss_runs_are_reproducible():
    def run():
        r = Rig(loss=0.10, seed=3)
        try:
            rows = []
            for k in range(80):
                r.step(1, enable=1.0, q_b=0.3 if k > 10 else 0.0)
                rows.append(r.driver.so.tolist())
            return rows
        finally:
            r.close()

    assert run() == run()


def test_short_send_failures_are_warnings(rig):
    rig.bus.fail_sends(2)  # the heartbeat and board 1's SETPOINT in the next cycle
    rig.step(2)
    assert rig.driver.counters.tx_errors == 2
    assert [rig.out(f"stale_{j.name}") for j in rig.joints] == [1, 1, 0, 0, 0, 0]
    late = [(e.kind, e.joint, e.board) for e in rig.driver.events][-2:]
    assert late == [(FaultKind.BUS_ERROR, "a", 1), (FaultKind.BUS_ERROR, "b", 1)]
    rig.step(1)
    assert rig.out("fault") == 0.0
    assert all(rig.out(f"stale_{j.name}") == 0.0 for j in rig.joints)


def test_bus_off_is_an_error_within_the_stale_limit(rig):
    rig.bus.fail_sends(1_000_000)
    n = cycles_until(rig, lambda: rig.out("fault") == 1.0)
    assert n <= LIMIT + 1
    assert rig.out("fault_code") == FaultKind.BUS_ERROR
    assert rig.driver.errors()[0].kind == FaultKind.BUS_ERROR


def test_error_frames_every_cycle_are_a_bus_level_error(rig):
    cycles = 0
    while rig.out("fault") == 0.0 and cycles <= LIMIT:
        rig.bus.inject_error_frames(1)
        rig.step(1)
        cycles += 1
    assert cycles == LIMIT
    assert_error(rig, FaultKind.BUS_ERROR, None)
    assert all(rig.out(f"stale_{j.name}") == 0.0 for j in rig.joints)  # data still flows


def test_a_failing_receive_does_not_raise_and_recovers(rig):
    rig.bus.fail_receives(1)
    rig.step(1)
    assert all(rig.out(f"stale_{j.name}") == 1.0 for j in rig.joints)
    assert rig.driver.events[-1].kind == FaultKind.STALE
    rig.step(2)
    assert all(rig.out(f"stale_{j.name}") == 0.0 for j in rig.joints)
    assert rig.out("fault") == 0.0 and rig.driver.counters.late > 0
    assert rig.driver.counters.rx_errors == 1


def test_position_limit_reported_and_others_keep_running(rig):
    upper = rig.joints[rig.index("c")].upper
    rig.set(q_c=upper + 0.5)
    n = cycles_until(rig, lambda: rig.out("fault") == 1.0, limit=400)
    assert n * rig.period >= upper / rig.joints[2].velocity_limit - 0.05  # it had to get there
    assert n * rig.period <= upper / rig.joints[2].velocity_limit + 0.1
    assert_error(rig, FaultKind.POSITION_LIMIT, "c")
    assert rig.out("status_c") == JointStatus.POSITION_LIMIT
    assert_others_keep_running(rig, ("a", "b", "d", "e", "f"))


def test_overcurrent_reported_and_others_keep_running(rig):
    joint = rig.boards.joint("f")
    joint.load = 0.8 * joint.spec.torque_limit
    n = cycles_until(rig, lambda: rig.out("fault") == 1.0)
    assert n <= math.ceil(joint.spec.overcurrent_time / rig.period) + 3
    assert_error(rig, FaultKind.OVERCURRENT, "f")
    assert_others_keep_running(rig, ("a", "b", "c", "d", "e"))


def test_lost_heartbeat_brakes_boards_and_is_reported(rig):
    rig.step(20, q_b=1.0)
    rig.bus.block_ids({protocol.HEARTBEAT_ID})
    n = cycles_until(rig, lambda: rig.out("fault") == 1.0)
    timeout = rig.boards.board(1).heartbeat_timeout
    assert n <= math.ceil(timeout / rig.period) + 3
    assert rig.out("fault_code") == FaultKind.HEARTBEAT_LOST
    assert rig.boards.joint("b").velocity == 0.0
    kinds = {(e.kind, e.board) for e in rig.driver.errors()}
    assert kinds == {(FaultKind.HEARTBEAT_LOST, b) for b in (1, 2, 3)}
    rig.bus.block_ids({protocol.HEARTBEAT_ID}, blocked=False)
    rig.step(1, enable=0.0)
    rig.step(100, enable=1.0)
    assert rig.out("fault") == 0.0 and rig.out("q_b") == pytest.approx(1.0, abs=1e-3)


def test_non_finite_setpoint_holds_the_joint(rig):
    rig.step(30, q_a=0.2)
    rig.step(20, q_a=float("nan"))
    # the kernel's finite guard holds the last finite setpoint: the driver never sees NaN
    assert {(e.module, e.element) for e in rig.plan.finite_guard.events} == {("robot/drv", "q_a")}
    assert not [e for e in rig.driver.events if e.kind == FaultKind.BAD_SETPOINT]
    assert rig.out("q_a") == pytest.approx(0.2, abs=2e-3)
    assert rig.out("fault") == 0.0


def test_without_the_kernel_guard_the_driver_holds_the_measured_position():
    r = Rig(stale_limit=LIMIT)
    try:
        r.plan.stop()
        r.driver.finite_controller_inputs = False
        r.plan = r.driver.parent.compile()
        r.time = r.plan.partitions["main"].time
        r.time.period = r.period
        r.plan.start()
        r.step(3, enable=1.0)
        r.step(30, q_a=0.2)
        r.step(20, q_a=float("nan"))
        assert r.driver.events[-1].kind == FaultKind.BAD_SETPOINT
        assert r.out("q_a") == pytest.approx(0.2, abs=2e-3)
        assert r.out("fault") == 0.0
    finally:
        r.close()


def test_disable_on_fault_brakes_every_board():
    r = Rig(stale_limit=LIMIT, disable_on_fault=True)
    try:
        r.step(3, enable=1.0)
        r.bus.silence_board(1)
        r.step(LIMIT + 2, q_c=0.5)
        assert r.out("fault") == 1.0
        r.step(2)
        assert r.out("status_c") == JointStatus.DISABLED
    finally:
        r.close()
