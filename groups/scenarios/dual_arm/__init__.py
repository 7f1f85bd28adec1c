"""Scenario ``dual-arm``: a dumbbell lifted by both arms, synchronised by the net (``scenario``:
build and run; ``task``: the object trajectory and each hand's follower; ``verdict``: the lift's
referee and the pass criteria)."""
