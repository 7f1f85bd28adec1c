"""SIGINT/SIGTERM in a subprocess: stop at a cycle boundary, stop hooks, observers closed, exit
code 128+signal, nothing hangs (every wait below is bounded by 5 s)."""

import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

SCRIPT = textwrap.dedent('''
    import sys, time
    from pathlib import Path
    from mcaframe import Group, Module
    from mcaframe.executor import Executor, RealtimeConfig

    out = Path(sys.argv[1])
    clock = sys.argv[2]
    block_in_stop = sys.argv[3] == "block"

    class Worker(Module):
        sensor_outputs = ("n",)
        def sense(self):
            self.so[0] += 1
        def stop(self):
            (out / f"stopped-{self.path.replace('/', '.')}").write_text(str(int(self.so[0])))
            if block_in_stop:
                time.sleep(60)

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
                        log=lambda line: print(line, file=sys.stderr, flush=True))
    result = executor.run()
    (out / "reason").write_text(result.reason)
    sys.exit(result.exit_code)
''')


def start(tmp_path: Path, clock: str, block: str = "no") -> subprocess.Popen:
    script = tmp_path / "run.py"
    script.write_text(SCRIPT)
    process = subprocess.Popen(
        [sys.executable, str(script), str(tmp_path), clock, block],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    line = process.stdout.readline()  # the first cycle has run
    assert line.strip() == "ready", process.stderr.read()
    return process


def wait(process: subprocess.Popen) -> tuple[int, str]:
    try:
        _, err = process.communicate(timeout=5)
    except subprocess.TimeoutExpired:
        process.kill()
        process.communicate()
        pytest.fail("the executor did not exit within 5 s of the signal")
    return process.returncode, err


@pytest.mark.parametrize("clock, signum", [("sim", signal.SIGINT), ("real", signal.SIGINT),
                                           ("real", signal.SIGTERM)])
def test_signal_stops_cleanly(tmp_path, clock, signum):
    process = start(tmp_path, clock)
    process.send_signal(signum)
    code, err = wait(process)
    assert code == 128 + signum, err
    assert (tmp_path / "stopped-robot.fast.w").exists(), err
    assert (tmp_path / "stopped-robot.slow.w").exists(), err
    assert (tmp_path / "closed").read_text() == "ok"
    assert (tmp_path / "reason").read_text() == f"signal {int(signum)}"
    assert "stopping at the next cycle boundary" in err
    assert "container" in err  # the statistics table was printed at the end


def test_second_sigint_exits_at_once(tmp_path):
    process = start(tmp_path, "real", block="block")
    process.send_signal(signal.SIGINT)
    for _ in range(500):  # until the stop hooks started (the first one now blocks for 60 s)
        if any(tmp_path.glob("stopped-*")) or process.poll() is not None:
            break
        time.sleep(0.01)
    process.send_signal(signal.SIGINT)
    code, err = wait(process)
    assert code == 130, err
    assert "second SIGINT: exiting now" in err
    assert not (tmp_path / "closed").exists()
