"""SIGINT, SIGTERM and SIGHUP sent to a real subprocess: stop at a cycle boundary, stop hooks,
observers closed, exit code 128+signal; a second signal bounds the wait for the stop hooks, a
third exits at once. Every wait below is bounded; none is a fixed sleep standing in for an
event (the tests wait for a line on stdout or for a file a hook writes)."""

import signal
import sys
import textwrap
from pathlib import Path

import pytest
from child_process import ChildProcess

SCRIPT = textwrap.dedent('''
    import sys, time
    from pathlib import Path
    from mcaframe import Group, Module
    from mcaframe.executor import Executor, RealtimeConfig

    out = Path(sys.argv[1])
    clock = sys.argv[2]
    mode = sys.argv[3]                  # stop hooks: "quick", "slow" (0.5 s) or "block" (60 s)
    grace = float(sys.argv[4])
    duration = None if sys.argv[5] == "none" else float(sys.argv[5])

    class Worker(Module):
        sensor_outputs = ("n",)
        def sense(self):
            self.so[0] += 1
        def stop(self):
            name = self.path.replace("/", ".")
            (out / f"stopping-{name}").write_text("")
            time.sleep({"quick": 0.0, "slow": 0.5, "block": 60.0}[mode])
            (out / f"stopped-{name}").write_text(str(int(self.so[0])))

    class Observer:
        def __init__(self):
            self.announced = False
        def on_cycle(self, partition, t_intended):
            if not self.announced:
                self.announced = True
                print("ready", flush=True)
        def close(self):
            (out / "closed").write_text("ok")

    root = Group("robot")
    root.add(Group("fast", container="fast")).add(Worker("w"))
    root.add(Group("slow", container="slow")).add(Worker("w"))
    executor = Executor(root.compile(), {"fast": 500.0, "slow": 20.0}, clock=clock,
                        realtime=RealtimeConfig.off(), observers=[Observer()],
                        log=lambda line: print(line, file=sys.stderr, flush=True),
                        shutdown_grace_s=grace)
    result = executor.run(duration=duration)
    (out / "reason").write_text(result.reason)
    sys.exit(result.exit_code)
''')
WORKERS = ("robot.fast.w", "robot.slow.w")


def start(tmp_path: Path, clock: str = "real", mode: str = "quick", grace: float = 5.0,
          duration: float | None = None, **popen) -> ChildProcess:
    script = tmp_path / "run.py"
    script.write_text(SCRIPT)
    run = ChildProcess([sys.executable, str(script), str(tmp_path), clock, mode, str(grace),
                        "none" if duration is None else str(duration)], **popen)
    run.wait_for_line("ready", 10.0, stdout=True)  # the first cycle has run
    return run


def wait(run: ChildProcess, limit_s: float = 5.0) -> tuple[int, str]:
    code, _, err = run.finish(limit_s)
    return code, err


@pytest.mark.parametrize("clock, signum", [("sim", signal.SIGINT), ("real", signal.SIGINT),
                                           ("real", signal.SIGTERM), ("real", signal.SIGHUP)])
def test_every_signal_stops_cleanly(tmp_path, clock, signum):
    run = start(tmp_path, clock)
    run.send(signum)
    code, err = wait(run)
    assert code == 128 + signum, err
    for worker in WORKERS:
        assert (tmp_path / f"stopped-{worker}").exists(), err
    assert (tmp_path / "closed").read_text() == "ok"
    assert (tmp_path / "reason").read_text() == f"interrupted by {signal.Signals(signum).name}"
    assert f"{signal.Signals(signum).name}: stopping at the next cycle boundary" in err
    assert "container" in err  # the statistics table was printed at the end


def test_second_signal_waits_for_the_stop_hooks(tmp_path):
    run = start(tmp_path, mode="slow")
    run.send(signal.SIGINT)
    run.wait_for_file(tmp_path / f"stopping-{WORKERS[1]}")  # a 0.5 s stop hook has begun
    run.send(signal.SIGINT)
    code, err = wait(run)
    assert code == 130, err
    assert "SIGINT again: waiting at most 5 s for the stop hooks" in err
    for worker in WORKERS:  # both hooks completed, and the observers closed after them
        assert (tmp_path / f"stopped-{worker}").exists(), err
    assert (tmp_path / "closed").read_text() == "ok"
    assert "exiting now" not in err


def test_second_signal_bounds_a_hanging_stop_hook(tmp_path):
    run = start(tmp_path, mode="block", grace=0.5)
    run.send(signal.SIGTERM)
    run.wait_for_file(tmp_path / f"stopping-{WORKERS[1]}")  # this hook sleeps for 60 s
    run.send(signal.SIGINT)
    code, err = wait(run)
    assert code == 128 + signal.SIGTERM, err  # the first signal's code
    assert "the stop hooks did not finish within 0.5 s of the second signal: exiting now" in err
    assert "in stop" in err and "time.sleep" in err  # where the main thread hung
    assert not (tmp_path / "closed").exists()


def test_third_signal_exits_at_once(tmp_path):
    run = start(tmp_path, mode="block", grace=30.0)
    run.send(signal.SIGINT)
    run.wait_for_file(tmp_path / f"stopping-{WORKERS[1]}")
    run.send(signal.SIGINT)
    run.wait_for_line("waiting at most 30 s")  # taken: signals sent too close would merge
    run.send(signal.SIGINT)
    code, err = wait(run)
    assert code == 130, err
    assert "SIGINT a third time: exiting now" in err
    assert not (tmp_path / "closed").exists()


def test_signal_after_the_run_ended_does_not_interrupt_it(tmp_path):
    run = start(tmp_path, mode="slow", duration=0.2)
    run.wait_for_file(tmp_path / f"stopping-{WORKERS[1]}")  # the run reached its end
    run.send(signal.SIGINT)
    code, err = wait(run)
    assert code == 0, err
    assert (tmp_path / "reason").read_text() == "end"
    assert "SIGINT while the run was already ending (end): finishing the stop hooks" in err
    assert (tmp_path / "closed").read_text() == "ok"


def test_sighup_stays_ignored_under_nohup(tmp_path):
    run = start(tmp_path, preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_IGN))
    run.send(signal.SIGHUP)
    run.send(signal.SIGTERM)
    code, err = wait(run)
    assert code == 128 + signal.SIGTERM, err
    assert "SIGHUP" not in err
