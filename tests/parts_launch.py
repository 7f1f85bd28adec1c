"""`mcaframe launch armar --parts execution,coordination,world --scenario NAME --sim --json`
as a real set of processes, for the tests that compare a scenario run as parts with one
process that uses the same boundary delays."""

from __future__ import annotations

import json
import subprocess
import sys

PARTS = ("execution", "coordination", "world")


def launch_scenario(scenario: str, duration: str) -> tuple[dict, str]:
    """The launched run's JSON verdict and the parts' stderr (each line prefixed by its part)."""
    launched = subprocess.run(
        [sys.executable, "-m", "mcaframe", "launch", "armar", "--parts", ",".join(PARTS),
         "--scenario", scenario, "--sim", "--json", "--duration", duration, "--timeout", "120"],
        capture_output=True, text=True, timeout=180)
    assert launched.returncode in (0, 1), launched.stderr[-2000:]
    return json.loads(launched.stdout), launched.stderr


def assert_every_part_ran(stderr: str, cycles: int) -> None:
    for name in PARTS:
        assert f"[{name:<12}] part '{name}': {cycles} cycles" in stderr
