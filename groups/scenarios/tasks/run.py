"""`mcaframe run armar --task FILE`: a task file run on ARMAR in the world it names
(`[task] world`, by default the fetch-and-place room; see worlds.py).

The task is read, checked against ARMAR's catalogue, compiled and verified before the world is
built (a refused task raises TaskRejected with every reason); the run ends when the task net
is done, or has aborted and held its safe state for half a second, or when the world says so
(its parts' ``done``, e.g. the person's script ended), or at `duration`."""

from __future__ import annotations

import argparse
from pathlib import Path

from mcaframe.errors import TargetError
from mcaframe.groups.scenarios.common.options import slip_count
from mcaframe.groups.scenarios.common.run import compile_group, run_scenario
from mcaframe.groups.scenarios.common.shares import share
from mcaframe.groups.scenarios.tasks.worlds import world_for
from mcaframe.parts import Deployment
from mcaframe.parts.runtime import PartSpec
from mcaframe.petri.pnml import write_pnml
from mcaframe.task import TaskSpec, read_task
from mcaframe.task.runner import Replanner

DEFAULT_DURATION_S = 90.0
SAFE_STATE_HOLD_S = 0.5
BACKGROUND_SWAP_CYCLES = 10
"""With --replan-in-background on the simulated clock, the replanned net is swapped in this
many cycles after the failing cycle (0.1 s at 100 Hz: the time the planner is given)."""


def run_task(task: str | Path | TaskSpec, *, sim: bool = True, record=None,
             duration: float | None = None, seed: int = 1, quiet: bool = False,
             slips: int = 0, replan: bool = False,
             replanner: Replanner | None = None,
             replan_in_background: bool = False, deployment: Deployment | None = None,
             part: PartSpec | None = None) -> dict:
    """Run the task (a file or a TaskSpec) and judge it; see the module docstring.

    `slips=n`: the first n closures of the right gripper slip. `replan`: a failure without an
    `on_failure` is replanned by `ArmarReplanner` (or by `replanner`, if given).
    `replan_in_background`: the replanner and the verification run on a thread off the
    cycle while the rest of the task goes on; on the simulated clock the new net is swapped
    in `BACKGROUND_SWAP_CYCLES` cycles after the failure (deterministic), on the real-time
    clock at the first cycle after it is verified. With a `deployment` the part boundaries
    are one-cycle delays; with `part` too, this process runs that part only and returns its
    share of the verdict (for a world with ``facts``, see worlds.py)."""
    if not isinstance(slips, int) or isinstance(slips, bool) or not 0 <= slips <= 100:
        raise TargetError(f"slips must be a whole number in 0..100 (got {slips!r})")
    if replan_in_background and not (replan or replanner is not None):
        raise TargetError("--replan-in-background needs --replan (there is nothing to "
                          "replan without it)")
    spec = task if isinstance(task, TaskSpec) else read_task(task)
    if replan and replanner is None:
        from mcaframe.groups.armar.tasks import catalogue
        from mcaframe.groups.armar.tasks.replan import ArmarReplanner
        replanner = ArmarReplanner(catalogue())
    world = world_for(spec)
    if part is not None and deployment is None:
        raise TargetError("a part needs its deployment")
    if part is not None and world.facts is None:
        raise TargetError(f"world '{world.name}' does not run as parts (its verdict reads "
                          "the modules of one process)")
    root, parts = world.build(spec, seed, slips=slips, replanner=replanner)
    plan = compile_group(root, deployment=deployment)
    runner = parts["runner"]
    if replan_in_background:
        runner.replan_in_background = True
        runner.replan_swap_cycles = BACKGROUND_SWAP_CYCLES if sim else None
    aborted_at: list[float] = []
    world_done = parts.get("done")

    def done() -> bool | str:
        if world_done is not None and (finished := world_done()):
            return finished
        state = runner.state
        if state == 1.0:
            return "task done"
        if state == -1.0:
            aborted_at[:] = aborted_at or [runner.time.now]
            if runner.time.now - aborted_at[0] >= SAFE_STATE_HOLD_S:
                return "task aborted"
        return False

    outcome = run_scenario(
        plan, nets=[runner], done=done, sim=sim, record=record, quiet=quiet,
        duration=duration if duration is not None else parts.get("duration_s",
                                                                 DEFAULT_DURATION_S),
        config={"task": spec.name, "seed": seed, "slips": slips},
        net_pnml=write_pnml(parts["report"].task_net.net), part=part)
    if part is not None:
        assert world.facts is not None
        local = set(outcome.part["local"]) if outcome.part else set()
        return share(outcome, world.facts(parts, local.__contains__))
    result = world.judge(outcome, parts)
    if replanner is not None:  # ARMAR's needs the robot extra, as its worlds do
        from mcaframe.groups.armar.tasks.replan import ArmarReplanner
        if isinstance(replanner, ArmarReplanner):
            result["metrics"]["replan_decisions"] = replanner.decisions
    if replan_in_background:
        result["metrics"]["replan_swaps"] = [
            {k: h[k] for k in ("t", "from", "to")} for h in runner.history
            if h["kind"] == "swap"]
    return result


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of `mcaframe run armar --task FILE`."""
    parser.add_argument("--slips", type=slip_count, default=0, metavar="N",
                        help="the first N closures of the right gripper slip")
    parser.add_argument("--replan", action="store_true",
                        help="replan a failure the task has no on_failure for (another arm, "
                             "or look again and approach from further away)")
    parser.add_argument("--replan-in-background", action="store_true",
                        help="with --replan: plan and verify on a thread while the rest of the "
                             f"task goes on; swapped in {BACKGROUND_SWAP_CYCLES} cycles after "
                             "the failure on the simulated clock, once verified in real time")


run_task.add_arguments = _add_arguments  # type: ignore[attr-defined]
