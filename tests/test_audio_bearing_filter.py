"""The vision + sound bearing filter: tracking, coasting, association, gating and restarts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcaframe.modules.audio import BearingFilter

DT = 0.01


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Feed:
    """Drives a BearingFilter: a person at world bearing `truth(t)`, 2 m from the origin."""

    def __init__(self, fusion: BearingFilter, truth, seed: int = 1):
        self.fusion, self.truth = fusion, truth
        self.rng = np.random.default_rng(seed)
        fusion.time.dt = DT
        self.t = 0.0

    def step(self, *, seen=False, vision_noise_deg=0.0, heard=False, acoustic=None,
             mirror=None, resolved=True, sigma_deg=2.0):
        truth = self.truth(self.t)
        bearing = truth + math.radians(vision_noise_deg) * self.rng.standard_normal()
        acoustic = truth if acoustic is None else acoustic
        mirror = _wrap(math.pi - acoustic) if mirror is None else mirror
        self.fusion.si[:] = (0.0, 0.0, float(seen), 2.0 * math.cos(bearing),
                             2.0 * math.sin(bearing), float(heard), acoustic, mirror,
                             float(resolved), math.radians(sigma_deg))
        self.fusion.sense()
        self.t += DT
        return self.fusion.named("so")


def _error_deg(out, truth: float) -> float:
    return abs(math.degrees(_wrap(out["bearing"] - truth)))


def test_no_estimate_before_the_first_measurement_then_one_every_cycle():
    feed = Feed(BearingFilter("f"), lambda t: 0.5)
    assert feed.step()["valid"] == 0.0
    assert feed.step(seen=True)["valid"] == 1.0
    sigmas = [feed.step()["sigma"] for _ in range(200)]  # nobody seen or heard: it predicts
    assert all(s2 > s1 for s1, s2 in zip(sigmas, sigmas[1:], strict=False))
    assert feed.fusion.so[0] == 1.0


def test_vision_tracks_a_walking_person_without_lag():
    rate = 0.4  # rad/s, a person crossing at 2 m
    feed = Feed(BearingFilter("f"), lambda t: -1.0 + rate * t)
    errors, rates = [], []
    for k in range(300):
        out = feed.step(seen=True, vision_noise_deg=0.1)
        if k > 100:
            errors.append(_error_deg(out, feed.truth(feed.t - DT)))
            rates.append(out["rate"])
    assert np.mean(rates) == pytest.approx(rate, rel=0.05)
    assert np.percentile(errors, 95) < 0.2  # the raw vision noise's own p95 is 0.2 deg


def test_vision_and_sound_together_beat_each_alone():
    feed = Feed(BearingFilter("f", vision_sigma_deg=2.0), lambda t: 0.3)
    rng = np.random.default_rng(4)
    errors = []
    for k in range(1500):
        sound = 0.3 + math.radians(2.0) * rng.standard_normal()
        out = feed.step(seen=True, vision_noise_deg=2.0, heard=True, acoustic=sound)
        if k > 100:
            errors.append(math.degrees(_wrap(out["bearing"] - 0.3)))
    assert np.std(errors) < 0.7 * 2.0  # each sense alone: 2 deg per measurement


def test_an_unresolved_voice_is_used_only_with_a_confident_track():
    truth = math.radians(150.0)
    front = _wrap(math.pi - truth)  # what the pair's front candidate says: 30 deg
    feed = Feed(BearingFilter("f"), lambda t: truth)
    out = feed.step(heard=True, acoustic=front, mirror=truth, resolved=False)
    assert out["valid"] == 0.0 and out["acoustic_used"] == 0.0  # which side? wait
    feed.step(seen=True)
    out = feed.step(heard=True, acoustic=front, mirror=truth, resolved=False)
    assert out["acoustic_used"] == 1.0  # confident: the candidate near the track (the mirror)
    assert _error_deg(out, truth) < 0.5


def test_a_resolved_voice_starts_a_track_where_vision_lost_it():
    feed = Feed(BearingFilter("f"), lambda t: 0.0 if t < 0.5 else 2.5)
    for _ in range(50):
        feed.step(seen=True)
    for _ in range(600):  # 6 s unseen and silent: the track goes stale
        out = feed.step()
    assert out["sigma"] > math.radians(60.0)
    for _ in range(10):
        out = feed.step(heard=True)
    assert _error_deg(out, 2.5) < 2.0 and out["sigma"] < math.radians(2.0)


def test_a_stray_voice_is_rejected_by_a_confident_track():
    feed = Feed(BearingFilter("f"), lambda t: 0.2)
    feed.step(seen=True)
    out = feed.step(seen=True, heard=True, acoustic=1.5)  # 75 deg away, sigma 2 deg
    assert out["acoustic_rejected"] == 1.0 and out["acoustic_used"] == 0.0
    assert _error_deg(out, 0.2) < 0.1


def test_a_track_that_keeps_rejecting_the_voice_restarts_from_it():
    fusion = BearingFilter("f", reinit_after=5)
    feed = Feed(fusion, lambda t: 0.2)
    feed.step(seen=True)
    outs = [feed.step(heard=True, acoustic=1.5) for _ in range(5)]
    assert [o["acoustic_used"] for o in outs] == [0.0] * 4 + [1.0]
    assert abs(math.degrees(_wrap(outs[-1]["bearing"] - 1.5))) < 0.5
    assert fusion.restarts == 1


def test_vision_far_from_a_confident_track_restarts_it():
    fusion = BearingFilter("f")
    feed = Feed(fusion, lambda t: 0.2 if t < 0.095 else -1.0)  # jumps at the 11th cycle
    for _ in range(10):
        feed.step(seen=True)
    out = feed.step(seen=True)
    assert _error_deg(out, -1.0) < 0.01 and fusion.restarts == 1


def test_the_gaze_point_is_at_the_seen_range_along_the_bearing():
    feed = Feed(BearingFilter("f", range_smoothing=1.0), lambda t: math.pi / 2)
    out = feed.step(seen=True)
    assert out["range"] == pytest.approx(2.0)
    assert (out["x"], out["y"]) == pytest.approx((0.0, 2.0), abs=1e-9)
