"""Front or back: the resolver against a pair that turns, a source that stays and one that moves."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcaframe.modules.audio import FrontBackResolver

DT = 0.01


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _run(resolver, source, heading, seconds: float, noise_deg: float = 2.0, seed: int = 1,
         heard=lambda t: True):
    """Drive the resolver with the lateral angle a pair at `heading(t)` (world, rad) measures
    of a source at world bearing `source(t)`; returns (t, outputs) per cycle."""
    rng = np.random.default_rng(seed)
    resolver.time.dt = DT
    rows = []
    for k in range(int(seconds / DT)):
        t = k * DT
        resolver.time.now = t
        psi = heading(t)
        lateral = math.asin(math.sin(source(t) - psi)) + math.radians(noise_deg) * \
            rng.standard_normal()
        axis = psi + math.pi / 2.0  # from the right microphone to the left one
        left = (0.1 * math.cos(axis), 0.1 * math.sin(axis))
        resolver.si[:] = (1.0 if heard(t) else 0.0, lateral, 0.05, *left, -left[0], -left[1])
        resolver.sense()
        rows.append((t, dict(zip(resolver.element_names("so"), resolver.so.tolist(),
                                 strict=True))))
    return rows


def _first_resolved(rows):
    return next((t for t, out in rows if out["resolved"] > 0.5), None)


@pytest.mark.parametrize("where, front", [(math.radians(150.0), 0.0),
                                          (math.radians(30.0), 1.0),
                                          (math.radians(-140.0), 0.0)])
def test_a_turning_pair_tells_front_from_back(where, front):
    rows = _run(FrontBackResolver("fb"), lambda t: where, lambda t: 0.5 * t, 1.5)
    decided = _first_resolved(rows)
    assert decided is not None and decided < 0.6  # after ~10 deg of turn
    for t, out in rows:
        if t >= decided:
            assert out["front"] == front
            assert abs(math.degrees(_wrap(out["bearing"] - where))) < 8.0


def test_a_pair_that_does_not_turn_cannot_tell():
    where = math.radians(150.0)
    rows = _run(FrontBackResolver("fb"), lambda t: where, lambda t: 0.2, 2.0)
    assert _first_resolved(rows) is None
    _, out = rows[-1]
    assert out["front"] == 1.0  # undecided: the front candidate, and the mirror beside it
    assert abs(math.degrees(_wrap(out["mirror"] - where))) < 8.0
    assert abs(math.degrees(_wrap(out["bearing"] - (0.4 - where + math.pi)))) < 8.0


def test_a_source_the_head_follows_decides_nothing():
    rows = _run(FrontBackResolver("fb"), lambda t: 0.6 * t, lambda t: 0.6 * t, 2.0)
    assert _first_resolved(rows) is None


def test_the_decision_carries_through_the_pair_axis():
    """A source behind-left; the pair turns towards it until it is in front: the bearing stays
    on the source while the lateral angle folds over at 90 deg."""
    where = math.radians(130.0)
    rows = _run(FrontBackResolver("fb"), lambda t: where, lambda t: min(0.6 * t, 2.0), 4.0)
    decided = _first_resolved(rows)
    assert decided is not None
    after = [out for t, out in rows if t >= decided]
    assert all(out["resolved"] == 1.0 for out in after)
    errors = [abs(math.degrees(_wrap(out["bearing"] - where))) for out in after]
    assert max(errors) < 10.0 and np.median(errors) < 2.0  # 2 deg of noise; near the axis
    assert after[0]["front"] == 0.0 and after[-1]["front"] == 1.0  # behind, then in front


def test_silence_longer_than_hold_forgets_the_side():
    where = math.radians(150.0)
    resolver = FrontBackResolver("fb", hold=0.5)
    rows = _run(resolver, lambda t: where, lambda t: 0.5 * t if t < 1.5 else 0.75, 4.0,
                heard=lambda t: t < 1.5 or t > 2.5)
    assert rows[140][1]["resolved"] == 1.0
    assert rows[210][1]["resolved"] == 0.0  # 0.6 s of silence
    assert rows[-1][1]["resolved"] == 0.0  # heard again, but the pair no longer turns


def test_the_pair_pose_comes_from_the_microphone_positions():
    resolver = FrontBackResolver("fb")
    resolver.si[:] = (1.0, 0.0, 0.05, 1.0, 2.1, 1.0, 1.9)  # left at +y: facing +x, at (1, 2)
    resolver.sense()
    out = resolver.named("so")
    assert out["heading"] == pytest.approx(0.0)
    assert (out["centre_x"], out["centre_y"]) == pytest.approx((1.0, 2.0))


def test_near_the_pair_axis_the_bearing_is_as_wide_as_the_gap_between_the_sides():
    resolver = FrontBackResolver("fb")
    resolver.si[:] = (1.0, math.radians(85.0), 0.01, 0.0, 0.1, 0.0, -0.1)
    resolver.sense()
    assert resolver.named("so")["sigma"] == pytest.approx(math.hypot(0.01, math.radians(5.0)))
    resolver.si[1] = math.radians(70.0)  # still within 10 deg of where the zone began
    resolver.sense()
    assert resolver.named("so")["sigma"] > math.radians(20.0)
    resolver.si[1] = math.radians(60.0)  # out of it
    resolver.sense()
    assert resolver.named("so")["sigma"] == pytest.approx(0.01)
