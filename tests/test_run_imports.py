"""Nothing is imported or compiled for the first time inside the cycle: on a cold machine a
first import in the middle of a real-time run stalls every module at once. The demo's scenario
runs in a fresh interpreter that logs every import made between the executor's start and end."""

import json
import subprocess
import sys

PROBE = """
import json, sys
events, running = [], [False]
def hook(event, args):
    if running[0] and event in ("import", "compile"):
        events.append(f"{event}: {args[0] if event == 'import' else args[1]}")
sys.addaudithook(hook)
from mcaframe.executor import executor
run = executor.Executor.run
def watched(self, *a, **k):
    running[0] = True
    try:
        return run(self, *a, **k)
    finally:
        running[0] = False
executor.Executor.run = watched
from mcaframe.groups.scenarios.fetch_and_place import scenario as fetch
verdict = fetch.run(sim=True, record=sys.argv[1], duration=8.0, quiet=True)
print(json.dumps({"events": events, "phase": verdict["metrics"]["final_phase"]}))
"""


def test_the_demo_scenario_imports_nothing_while_it_runs(tmp_path):
    done = subprocess.run([sys.executable, "-c", PROBE, str(tmp_path / "run.mcap")],
                          capture_output=True, text=True, timeout=120, check=True)
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["phase"] not in ("waiting", "grasping")  # the run got past the grasp
    assert result["events"] == []
