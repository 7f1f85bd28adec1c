"""Scenario ``table2``: the seed paper's Table 2 net gating three task-executing subsystems
(``scenario``: build, run and verdict; ``tasks``: the subsystems, the planner, the monitor)."""
