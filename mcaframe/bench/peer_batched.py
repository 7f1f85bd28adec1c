"""mcaframe with batched execution, measured as "mcaframe-batched" (robot workload only).

The same groups and module classes as "mcaframe", compiled as they are (`batch=True`, the
default): the arm modules offer `Module.batch_method` forms, so the plan runs each level's five
same-class modules as one numpy call over strided views of its buffer (see mcaframe.batch).
The chain has one module per level, so there is nothing to batch there.
"""

from __future__ import annotations

import numpy as np

from mcaframe.bench.peer_mcaframe import _PlanCase, robot_group
from mcaframe.bench.peer_workloads import WIDTH, RobotSpec

FRAMEWORK = "mcaframe-batched"
REQUIRES: tuple[str, ...] = ()


def build_robot(spec: RobotSpec) -> _PlanCase:
    group, drivers = robot_group(spec)
    return _PlanCase(group, lambda: np.array([d.joints[:WIDTH] for d in drivers]), batch=True)
