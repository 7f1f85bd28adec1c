"""JointDriver in a compiled group on the simulated clock: setpoints down, measurements up."""

import itertools

import can
import numpy as np
import pytest

from mcaframe import Group, Module
from mcaframe.errors import ParameterError
from mcaframe.executor import Executor
from mcaframe.modules.can import (
    CanDriverError,
    FaultKind,
    FaultyBus,
    FrameCapture,
    JointDriver,
    JointStatus,
    SimulatedBoards,
    joint_layout,
    protocol,
)

_channels = itertools.count()
NAMES = ("a", "b", "c", "d", "e", "f")


class Rig:
    """A driver in a one-module group, its boards and a FaultyBus, stepped on a simulated
    clock the way the executor's lockstep loop steps it (now = k * period, dt = period)."""

    def __init__(self, names=NAMES, per_board=2, period=0.01, loss=0.0, seed=1, **options):
        self.joints = joint_layout(list(names), per_board)
        channel = f"test-driver-{next(_channels)}"
        self.boards = SimulatedBoards(self.joints, channel=channel)
        self.bus = FaultyBus(can.Bus(interface="virtual", channel=channel), self.joints,
                             loss=loss, seed=seed)
        self.driver = JointDriver("drv", self.joints, bus=self.bus, boards=self.boards,
                                  **options)
        group = Group("robot")
        group.add(self.driver)
        self.plan = group.compile()
        self.time = self.plan.partitions["main"].time
        self.period = period
        self.time.period = period
        self.plan.start()
        self.k = 0

    def set(self, **values):
        for name, value in values.items():
            self.driver.ci[self.driver.CI[name]] = value

    def step(self, cycles=1, **values):
        self.set(**values)
        for _ in range(cycles):
            self.time.cycle = self.k
            self.time.now = self.k * self.period
            self.time.dt = self.period
            self.plan.cycle()
            self.k += 1

    def out(self, name):
        return float(self.driver.so[self.driver.SO[name]])

    def index(self, name):
        return [j.name for j in self.joints].index(name)

    def board(self, name):
        return self.joints[self.index(name)].board

    def close(self):
        self.plan.stop()
        self.boards.close()
        self.bus.shutdown()


@pytest.fixture
def rig():
    r = Rig()
    yield r
    r.close()


def test_element_names_are_exactly_the_documented_ones():
    driver = JointDriver("drv", joint_layout(["shoulder", "elbow"]))
    assert driver.element_names("ci") == ("q_shoulder", "q_elbow", "enable")
    assert driver.element_names("so") == (
        "q_shoulder", "q_elbow", "dq_shoulder", "dq_elbow", "i_shoulder", "i_elbow",
        "status_shoulder", "status_elbow", "stale_shoulder", "stale_elbow",
        "fault", "fault_joint", "fault_board", "fault_code")
    assert driver.element_names("si") == () and driver.element_names("co") == ()


def test_before_enable_joints_report_disabled_and_stay(rig):
    rig.step(1)
    assert rig.out("stale_a") == 1.0  # nothing asked yet, nothing measured
    rig.step(5, q_a=0.5)
    assert rig.out("stale_a") == 0.0
    assert rig.out("status_a") == JointStatus.DISABLED
    assert rig.out("fault") == 0.0
    assert rig.boards.joint("a").position == 0.0


def test_measurements_are_the_simulated_joints_state_one_cycle_late(rig):
    rig.step(3, enable=1.0)
    for k in range(40):
        sampled = {name: rig.boards.joint(name).position for name in ("a", "c")}
        current = rig.boards.joint("a").current
        rig.step(1, q_a=0.3 * np.sin(0.2 * k), q_c=-0.2)
        assert rig.out("q_a") == pytest.approx(sampled["a"], abs=1e-6)
        assert rig.out("q_c") == pytest.approx(sampled["c"], abs=1e-6)
        assert rig.out("i_a") == pytest.approx(current, abs=1e-3)
        assert rig.out("status_a") == JointStatus.OK and rig.out("stale_a") == 0.0


class StepSource(Module):
    """Enables the driver and steps one joint's setpoint at t = 0.1 s."""

    controller_outputs = ("q_b", "enable")

    def control(self):
        self.co[0] = 0.8 if self.time.now >= 0.1 else 0.0
        self.co[1] = 1.0


class Trace:
    """Executor observer: the driver's sensor outputs after every cycle."""

    def __init__(self, driver):
        self.driver = driver
        self.rows = []

    def on_cycle(self, partition, t):
        self.rows.append(self.driver.named("so"))

    def close(self):
        pass


def test_step_is_tracked_within_the_velocity_limit_under_the_executor():
    joints = joint_layout(list(NAMES), 2)
    group = Group("robot")
    source = group.add(StepSource("source"))
    driver = group.add(JointDriver("driver", joints))
    group.control_edge(source, driver)
    trace = Trace(driver)
    Executor(group.compile(), 100.0, clock="sim", observers=[trace], log=lambda line: None,
             print_table=False).run(duration=1.5)
    v_max = joints[1].velocity_limit
    dq = [row["dq_b"] for row in trace.rows]
    q = [row["q_b"] for row in trace.rows]
    assert max(abs(v) for v in dq) <= v_max * (1 + 1e-3)
    assert max(dq) >= 0.99 * v_max  # it did move as fast as allowed
    assert q[-1] == pytest.approx(0.8, abs=1e-3)
    assert all(later >= earlier - 1e-6 for earlier, later in zip(q, q[1:], strict=False))
    # 0.8 rad at 1.5 rad/s needs >= 0.53 s: the step cannot arrive earlier than physics allows
    arrived = next(i for i, value in enumerate(q) if value > 0.79)
    assert arrived * 0.01 >= 0.1 + 0.8 / v_max - 0.02
    assert all(row["q_a"] == 0.0 and row["fault"] == 0.0 for row in trace.rows)
    assert driver.bus is None  # stop() closed what start() opened


def test_every_frame_reaches_the_listeners_and_the_blf_log(tmp_path):
    capture = FrameCapture()
    path = tmp_path / "bus.blf"
    r = Rig(frame_listeners=[capture], log_file=str(path))
    try:
        r.step(10, enable=1.0, q_a=0.2)
    finally:
        r.close()
    tx = [f for f in capture.frames if not f.rx]
    rx = [f for f in capture.frames if f.rx]
    boards = len(NAMES) // 2
    setpoints = [f for f in tx if protocol.SETPOINT_BASE < f.arbitration_id < 0x700]
    assert len(setpoints) == 10 * boards  # one SETPOINT per board and cycle
    assert sum(1 for f in rx if protocol.STATE_BASE < f.arbitration_id < 0x200) == 9 * boards
    assert {f.timestamp for f in tx} >= {k * 0.01 for k in range(10)}  # cycle time stamps
    logged = list(can.BLFReader(str(path)))
    assert [(m.arbitration_id, bytes(m.data), m.is_rx) for m in logged] == [
        (f.arbitration_id, f.data, f.rx) for f in capture.frames]
    last = capture.frames[-1]  # stop() brakes the boards
    assert (last.arbitration_id, protocol.decode_command(last.data)) == (
        protocol.COMMAND_ID, (protocol.Command.DISABLE, 0))


def test_socketcan_is_chosen_by_configuration_alone():
    driver = JointDriver("arm", joint_layout(["a"]), interface="socketcan",
                         channel="mcaframe_no_such_can", bitrate=500_000)
    assert driver.bus_config == {"interface": "socketcan", "channel": "mcaframe_no_such_can",
                                 "bitrate": 500_000, "fd": True}
    with pytest.raises(CanDriverError, match="socketcan.*mcaframe_no_such_can"):
        driver.start()  # this machine has no such interface; the error names the config
    assert driver.boards is None  # no simulated boards behind a real interface


def test_parameters_are_validated():
    with pytest.raises(ParameterError, match="reply_wait"):
        JointDriver("drv", joint_layout(["a"]), reply_wait=1.0)
    with pytest.raises(CanDriverError, match="share slot 0 of board 1"):
        JointDriver("drv", [*joint_layout(["a"]), *joint_layout(["b"])])


def test_enable_edge_acknowledges_a_fault_and_joints_follow_again(rig):
    rig.step(3, enable=1.0)
    upper = rig.joints[0].upper
    rig.step(300, q_a=upper + 0.5)
    assert rig.out("fault") == 1.0 and rig.out("fault_code") == FaultKind.POSITION_LIMIT
    rig.step(1, enable=0.0, q_a=0.0)
    rig.step(3, enable=1.0)
    assert rig.out("fault") == 0.0 and rig.out("fault_joint") == -1.0
    rig.step(300)
    assert rig.out("q_a") == pytest.approx(0.0, abs=1e-3)
    assert rig.out("status_a") == JointStatus.OK


def test_boards_in_their_own_thread_serve_the_same_driver():
    """Real-time mode, functional only: no assertion on how long anything took."""
    import time

    joints = joint_layout(list(NAMES), 2)
    channel = f"test-driver-{next(_channels)}"
    boards = SimulatedBoards(joints, channel=channel, heartbeat_timeout=5.0)
    driver = JointDriver("drv", joints, channel=channel, boards=boards, board_timing="thread",
                         reply_wait=0.005)
    driver.start()
    try:
        assert boards.running
        driver.ci[driver.CI.enable] = 1.0
        driver.ci[driver.CI.q_c] = 0.3
        for cycle in range(400):
            driver.time.cycle = cycle
            driver.control()
            time.sleep(0.002)
            driver.sense()
            if abs(driver.so[driver.SO.q_c] - 0.3) < 1e-3:
                break
        assert driver.so[driver.SO.q_c] == pytest.approx(0.3, abs=1e-3)
        assert driver.so[driver.SO.fault] == 0.0
    finally:
        driver.stop()
        boards.close()
    assert not boards.running


def test_gated_off_group_keeps_measuring_and_the_boards_stay_armed():
    root = Group("robot")
    arm = root.add(Group("arm"))
    driver = arm.add(JointDriver("driver", joint_layout(["a", "b"], 2)))
    plan = root.compile()
    clock = plan.partitions["main"].time
    plan.start()
    k = 0

    def run(cycles):
        nonlocal k
        for _ in range(cycles):
            clock.cycle, clock.now, clock.dt = k, k * 0.01, 0.01
            plan.cycle()
            k += 1

    try:
        driver.ci[driver.CI.enable] = 1.0
        driver.ci[driver.CI.q_a] = 0.3
        run(80)
        assert driver.so[driver.SO.q_a] == pytest.approx(0.3, abs=1e-3)
        plan.set_active("robot/arm", False)  # the coordination layer holds the arm
        driver.ci[driver.CI.q_a] = -0.3  # not sent: the control pass is held
        driver.boards.joint("a").load = 10.0  # someone leans on the held joint
        run(2)
        replies = driver.counters.rx
        run(78)  # far longer than the boards' 50 ms heartbeat timeout
        assert driver.counters.rx - replies >= 78  # a STATE from the board every cycle
        out = driver.named("so")
        pushed = driver.boards.joint("a").position
        assert pushed < 0.3 - 0.02  # it gave way a little, the board holds it there
        assert out["q_a"] == pytest.approx(pushed, abs=1e-6)  # and the driver still sees it
        assert (out["stale_a"], out["status_a"], out["fault"]) == (0.0, JointStatus.OK, 0.0)
        driver.boards.joint("a").load = 0.0
        plan.set_active("robot/arm", True)
        run(80)
        assert driver.so[driver.SO.q_a] == pytest.approx(-0.3, abs=1e-3)
        assert driver.so[driver.SO.fault] == 0.0
    finally:
        plan.stop()


def test_auto_boards_follow_the_driver_configuration():
    driver = JointDriver("drv", joint_layout(["a", "b", "c", "d"], 2), board_period=0.0025)
    driver.time.period = 0.02
    driver.start()
    try:
        assert driver.boards.period == 0.0025
        assert sorted(driver.boards.boards) == list(driver.nodes) == [1, 2]
        assert driver.boards.board(1).heartbeat_timeout == pytest.approx(0.1)  # 5 periods
    finally:
        driver.stop()
    assert driver.boards is None


def test_frames_land_in_the_runs_mcap_as_a_raw_frames_topic(tmp_path):
    from mcaframe.log.reader import LogFile
    from mcaframe.log.recorder import Recorder
    from mcaframe.modules.can import RecorderFrames

    joints = joint_layout(["a", "b", "c"], 2)
    group = Group("robot")
    source = group.add(StepSource("source"))
    driver = group.add(JointDriver("driver", joints))
    group.control_edge(source, driver, {"enable": "enable", "q_b": "q_b"})
    plan = group.compile()
    path = tmp_path / "run.mcap"
    capture = FrameCapture()
    with Recorder(str(path), plan) as recorder:
        frames = RecorderFrames(recorder, bus="arm")
        driver.frame_listeners += [frames, capture]
        Executor(plan, 100.0, clock="sim", observers=[frames, recorder], log=lambda line: None,
                 print_table=False).run(cycles=20)
    with LogFile(str(path)) as log:
        messages = log.read_json("/can/arm")
    logged = [(f["id"], bytes.fromhex(f["data"]), f["rx"])
              for _, message in messages for f in message["frames"]]
    assert logged == [(f.arbitration_id, f.data, f.rx) for f in capture.frames]
    assert len(messages) == 21  # one per cycle, plus stop()'s DISABLE
