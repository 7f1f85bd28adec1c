"""Scenario ``table2``: the seed paper's Table 2 experiment as a task run by the planner
(``scenario``: the run; ``world``: the task world "table2" and its verdict; ``catalogue``: the
subsystems A, B, C; ``tasks``: their task interfaces and the gating monitor). The task itself
is ``nets/tasks/table2.toml``."""
