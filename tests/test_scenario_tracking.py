"""Scenario person-tracking: head and arms follow the person, the platform turns after them,
the voice brings the robot back when the cameras lost them."""

from __future__ import annotations

import pytest

from mcaframe.groups import scenario_tracking


@pytest.fixture(scope="module")
def verdict():
    return scenario_tracking.run(sim=True, seed=1, quiet=True)


def test_tracking_meets_its_criteria(verdict):
    metrics = verdict["metrics"]
    assert verdict["success"], verdict["reason"]
    assert metrics["gaze_error_p95_deg"] <= 5.0
    assert metrics["mimic_error_p95_m"] <= 0.10
    assert len(metrics["reacquisition_s"]) == 1
    assert 0.0 < metrics["reacquisition_s"][0] <= 3.0
    # enough judged samples for the percentiles to mean something (100 Hz)
    assert metrics["gaze_samples"] > 1500 and metrics["mimic_samples"] > 1500


def test_the_net_runs_through_every_phase_in_order(verdict):
    assert verdict["firings"] == scenario_tracking.EXPECTED
    phases = verdict["metrics"]["phase_time_s"]
    assert phases["turning"] > 0.5  # the platform turned after the person
    assert phases["orienting"] == pytest.approx(verdict["metrics"]["reacquisition_s"][0],
                                                abs=0.05)  # turned to the voice until seen
    assert phases["lost"] > 1.0
    assert verdict["metrics"]["missed_events"] == {}
