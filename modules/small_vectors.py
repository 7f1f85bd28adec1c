"""Checks on the short vectors modules read every cycle, cheaper than numpy's calls.

`np.array_equal` and `np.isfinite(a).all()` cost microseconds of per-call overhead on a
handful of elements; Python's float comparisons give the same answers (0.0 == -0.0,
nan != nan) in a fraction of that, which matters at 1 kHz over many modules.
"""

from __future__ import annotations

import math

import numpy as np

_isfinite = math.isfinite


def same_values(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    """np.array_equal for small float vectors; False when either is missing."""
    return a is not None and b is not None and a.tolist() == b.tolist()


def all_finite(a: np.ndarray) -> bool:
    """np.isfinite(a).all() for a small vector."""
    return all(map(_isfinite, a.tolist()))
