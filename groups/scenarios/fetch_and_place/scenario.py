"""Fetch-and-place (seed paper, Section 5, mobile manipulation): the main scenario and demo.

A person walks up and offers a bottle. The scenario is the shipped task
nets/tasks/fetch_and_place.toml run by the planning level in its world (the fetch-and-place
room of mcaframe.groups.scenarios.tasks.world): the task is checked against ARMAR's catalogue,
compiled into a condition/event net of the paper's ready/active pattern and verified before
anything moves; a TaskRunner gates the subsystems by it and hands each its subtask. The head
looks at the bottle once the cameras see the person close enough; the right arm grasps the
bottle from the person's hand (checked by the wrist force sensor; one failed grasp is retried,
a second one aborts); after a good grasp the platform drives around two obstacles to the
table while the head looks at it, and the right arm places the bottle on its target.

Verdict: the bottle stands on the table within 3 cm of the target; the platform's footprint
never touched an obstacle, the table, a wall or the person (minimum clearance > 0, measured
against the world's true shapes); the task net reached ``task.done`` with the subtasks
completed in the task's order (look, grasp, drive, place).

Variants (also as `mcaframe run armar --scenario fetch-and-place` options):
- `slips=n` (`--slips N`): the first n closures of the gripper slip. One is retried by the net
  and the task succeeds with two grasp attempts; a second failed grasp makes the net give up:
  it ends in its ``task.aborted`` safe state (every subsystem braked), and the verdict says why.
- `unmapped_obstacle=True` (`--unmapped-obstacle`): once the platform is under way, a crate is
  put down on its planned path. It is in no map: the lasers see it, the occupancy grid takes it
  in, the navigator replans around it (`replans` >= 1 is required), and the clearance referee
  measures against the crate too.
- `fault="right_arm_board"` (`--fault right_arm_board`): one of the right arm's CAN boards
  stops answering while the arm reaches for the bottle: the arm's task interface fails the
  grasp with a driver fault, the net must end in its safe state, and the verdict says why.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from mcaframe import Group
from mcaframe.errors import TargetError
from mcaframe.groups import armar  # noqa: F401 - first: without the robot extra, its one-line error
from mcaframe.groups.scenarios.common.options import slip_count
from mcaframe.groups.scenarios.common.run import compile_group, run_scenario
from mcaframe.groups.scenarios.common.shares import combined_outcome, merge_facts, share
from mcaframe.groups.scenarios.fetch_and_place.faults import BoardSilencer, CratePlacer
from mcaframe.groups.scenarios.fetch_and_place.verdict import SCENARIO, decide, facts, judge
from mcaframe.groups.scenarios.tasks import world as task_world
from mcaframe.nets.tasks import task_file
from mcaframe.parts import Deployment
from mcaframe.parts.runtime import PartSpec
from mcaframe.petri.pnml import write_pnml
from mcaframe.task import read_task

DEFAULT_DURATION_S = 60.0
FAULTS = ("right_arm_board",)
REPLAY_TARGET = "mcaframe.groups.scenarios.fetch_and_place.scenario:build_group"
SAFE_STATE_HOLD_S = 0.5  # after an abort the run goes on this long, so the brakes act
TASK = "fetch_and_place"  # nets/tasks/fetch_and_place.toml
RUNNER = "coordination"  # the task runner's name: the log topics /fetch_and_place/coordination/*


def build(seed: int = 1, *, slips: int = 0, driver_options: dict | None = None):
    """The scenario group (the task world running nets/tasks/fetch_and_place.toml) and its
    parts by role (`mcaframe.groups.scenarios.tasks.world.build`)."""
    spec = read_task(task_file(TASK))
    return task_world.build(spec, seed, slips=slips, name="fetch_and_place",
                            runner_name=RUNNER, driver_options=driver_options)


def build_group() -> Group:
    """The scenario's group alone: the factory `mcaframe replay FILE TARGET` rebuilds from."""
    return build()[0]


def run(sim: bool = True, record: str | None = None, duration: float | None = None,
        seed: int = 1, quiet: bool = False, *, fault: str | None = None,
        slips: int = 0, unmapped_obstacle: bool = False,
        deployment: Deployment | None = None, part: PartSpec | None = None) -> dict:
    """Fetch-and-place and its verdict (or, --slips N, with slipping grasps; with a crate on
    the planned path, --unmapped-obstacle; with a silent CAN board, --fault).

    `fault="right_arm_board"` injects a board that stops answering during the grasp;
    `slips=n` makes the first n grasps slip; `unmapped_obstacle` puts a crate on the planned
    path once the platform is under way. With a `deployment` the part boundaries are one-cycle
    delays; with `part` too, this process runs that part only and returns its share of the
    verdict (`combine` makes the verdict of all parts' shares)."""
    if part is not None and deployment is None:
        raise TargetError("a part needs its deployment")
    if part is not None and (fault is not None or unmapped_obstacle):
        raise TargetError("--fault and --unmapped-obstacle reach into two parts (the task's "
                          "state and a driver's bus, the navigator and the world): run them in "
                          "one process")
    if fault is not None and fault not in FAULTS:
        raise TargetError(f"unknown fault {fault!r} (known: {', '.join(FAULTS)})")
    if not isinstance(slips, int) or isinstance(slips, bool) or not 0 <= slips <= 100:
        raise TargetError(f"slips must be a whole number in 0..100 (got {slips!r})")
    options = None  # the boards step in lock with the bus on either clock
    root, parts = build(seed, slips=slips, driver_options=options)
    plan = compile_group(root, deployment=deployment)
    runner = parts["runner"]
    silencer = BoardSilencer(parts["robot"]) if fault else None
    placer = CratePlacer(parts["world"], parts["robot"]) if unmapped_obstacle else None

    aborted_at: list[float] = []

    def done() -> bool | str:
        state = runner.state
        if state == 1.0:
            return "bottle placed"
        if state == -1.0:
            aborted_at[:] = aborted_at or [runner.time.now]
            if runner.time.now - aborted_at[0] >= SAFE_STATE_HOLD_S:
                return "task aborted by the net"
        if silencer is not None:
            silencer()
        if placer is not None:
            placer()
        return False

    before = silencer.install if silencer is not None else None
    outcome = run_scenario(
        plan, nets=[runner], done=done, sim=sim, record=record, quiet=quiet,
        duration=duration if duration is not None else DEFAULT_DURATION_S,
        config={"scenario": SCENARIO, "seed": seed, "fault": fault or "", "slips": slips,
                "unmapped_obstacle": bool(unmapped_obstacle)},
        net_pnml=write_pnml(parts["report"].task_net.net), before_run=before, part=part)
    if part is not None:
        local = set(outcome.part["local"]) if outcome.part else set()
        return share(outcome, facts(parts, local.__contains__), slips=slips)
    return judge(outcome, parts, fault=fault, silencer=silencer, placer=placer, slips=slips)


def combine(shares: list[dict], wall_s: float) -> dict:
    """The verdict of a deployed run from every part's share (`run(..., part=...)`)."""
    slips = shares[0]["options"].get("slips", 0) if shares else 0
    return decide(combined_outcome(shares, wall_s), merge_facts(shares), slips=slips)


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    """The scenario's own options of `mcaframe run armar --scenario fetch-and-place`."""
    parser.add_argument("--slips", type=slip_count, default=0, metavar="N",
                        help="the first N gripper closures slip (1: retried, 2 or more: the "
                             "net gives up and ends in its safe state)")
    parser.add_argument("--unmapped-obstacle", action="store_true",
                        help="put a crate on the planned path once the platform is under way")
    parser.add_argument("--fault", choices=FAULTS, default=None,
                        help="inject a fault (right_arm_board: a CAN board goes silent "
                             "mid-grasp)")


run.add_arguments = _add_arguments
run.combine = combine


def run_board_fault(sim: bool = True, record: str | None = None, duration: float | None = None,
                    seed: int = 1, quiet: bool = False) -> dict:
    """Fetch-and-place with one of the right arm's CAN boards going silent during the grasp
    (the injected-fault scenario): the verdict is a failure with the net's reason."""
    return run(sim=sim, record=record, duration=duration, seed=seed, quiet=quiet,
               fault="right_arm_board")




def demo(out: Path, sim: bool = False, quiet: bool = False, json_output: bool = False) -> int:
    """`make demo`: fetch-and-place on the real-time executor, recorded, with a structure SVG;
    the verdict as a block a person reads, or (`json_output`) the verdict's JSON with the
    files written (`log`, `graph`) and the wall time."""
    import json

    from mcaframe.log.output import LogOutput
    from mcaframe.verdict_text import verdict_block

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    log_path = out / "fetch_and_place.mcap"
    # the demo owns its folder: its log of an earlier run is replaced once the new one is done
    output = LogOutput(log_path, overwrite=True, option="demo log")
    started = time.perf_counter()
    result = run(sim=sim, record=output, quiet=True)
    elapsed = time.perf_counter() - started
    svg = _draw(out / "armar_fetch_and_place.svg")
    report = output.report()
    success = bool(result["success"]) and report.complete
    if json_output:
        print(json.dumps({**result, "wall_s": round(elapsed, 3), "recording": report.to_dict(),
                          "log": str(log_path) if report.complete else None,
                          "graph": str(svg) if svg is not None else None},
                         indent=2, default=float))
        return 0 if success else 1
    written: dict[str, str | list[str]] = {}
    if not report.complete:
        written["log"] = f"FAILED: {report.error}"
    else:
        written["log"] = [
            f"{log_path} ({report.seconds_kept:.1f} s of log time)",
            "  open it in Foxglove: File > Open local file..., or drag it into app.foxglove.dev",
            f"  inspect it: mcaframe log info {log_path}",
            f"  replay it:  mcaframe replay {log_path} {REPLAY_TARGET} --speed 1"]
    if svg is not None:
        written["graph"] = str(svg)
    print(verdict_block(result, clock="simulated" if sim else "real time", wall_s=elapsed,
                        written=written))
    return 0 if success else 1


def _draw(path: Path):
    from mcaframe.render import write_graph
    from mcaframe.render.structure_graph import structure_graph

    root, _ = build()
    plan = compile_group(root)
    return write_graph(structure_graph(plan.structure()), path)
