"""Scenario ``dual-arm``: a dumbbell lifted by both arms, run by the planning level
(``scenario``: the shipped task, with or without its sync points; ``world``: the task world;
``verdict``: the lift's referee and the pass criteria)."""
