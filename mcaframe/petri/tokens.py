"""Token counts every part of the Petri package shares (net, marking, state, drawing).

A leaf module, so that drawing a marking needs nothing of the engine that produced it.
"""

MAX_TOKENS = (1 << 31) - 1
"""Largest initial marking, capacity or arc weight: counts stay exact in int64 matrices and far
below the analysis's internal ω."""

OMEGA = -1
"""Token count standing for "unbounded" (ω) in coverability markings."""
