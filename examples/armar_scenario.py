"""Run an ARMAR scenario from Python and read its verdict.

The dual-arm lift: both arms of the 23-DOF ARMAR-like robot hold a dumbbell, and an
object-level controller lifts it. The planner runs the shipped task nets/tasks/dual_arm.toml;
the right arm is slower, and the task's sync points make the left arm wait for it at the end
of each phase, so the dumbbell stays level. The
scenario runs on the simulated clock (deterministic: the same numbers every time) and returns
the verdict `mcaframe run armar --scenario dual-arm --sim --json` prints.

Needs the robot: pip install 'mcaframe[robot]'

    python examples/armar_scenario.py
"""

from mcaframe.groups.armar import SUBSYSTEMS, build_robot
from mcaframe.groups.scenarios.dual_arm import scenario as dual_arm


def describe_robot() -> None:
    """The robot alone is an ordinary group: five subsystems over CAN joint drivers."""
    robot = build_robot()
    plan = robot.compile()
    print(f"robot '{robot.name}': {len(plan.leaves)} modules in "
          f"{len(SUBSYSTEMS)} subsystems ({', '.join(SUBSYSTEMS)})")


def main() -> None:
    describe_robot()
    verdict = dual_arm.run(sim=True, quiet=True)  # the same call the command line makes
    metrics = verdict["metrics"]
    print(f"dual-arm: success {verdict['success']}")
    for point, waits in metrics["sync_waits"].items():  # cycles each arm waited at each point
        print(f"  sync point {point}: left waited {waits['left']} cycles, "
              f"right {waits['right']}")
    print(f"  largest tilt of the dumbbell: {metrics['max_tilt_deg']:.2f} deg")
    print(f"  final height: {metrics['final_height_m']:.3f} m")


if __name__ == "__main__":
    main()
