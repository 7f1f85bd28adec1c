"""The dual-arm dumbbell lift without its synchronisation transitions: the control experiment
that shows what the synchronisation points do (`mcaframe run armar --scenario dual-arm
--no-sync`). Built from nets/dual_arm.py, the one description of both nets."""

from __future__ import annotations

from mcaframe.petri import Net

from .dual_arm import build as _build_dual_arm


def build() -> Net:
    """Each arm starts its next segment as soon as it reports its own synchronisation point."""
    return _build_dual_arm(sync=False)
