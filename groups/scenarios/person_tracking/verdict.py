"""The person-tracking verdict: gaze and mimic errors while the person is seen, how fast the
cameras find the person again after the voice, how the fused bearing compares with vision's
and sound's alone, and that the task went through its round (the platform turned after the
person; lost, heard, reacquired); with the limits they are judged by."""

from __future__ import annotations

from types import SimpleNamespace

from mcaframe.groups.scenarios.common.run import percentile, verdict
from mcaframe.groups.scenarios.person_tracking.bearing import BearingMonitor

SCENARIO = "person-tracking"
GAZE_LIMIT_DEG = 5.0
REACQUIRE_LIMIT_S = 3.0
MIMIC_LIMIT_M = 0.10
FUSION_LIMIT = 1.1  # fused bearing p95 over the better sense's
MIN_BOTH_SAMPLES = 100  # cycles with both senses needed for the fusion's verdict
FIRST_FUSED_LIMIT_S = 0.1  # the fused bearing's first answer after the run's start
ROUND = ("sync.follow.start", "follow.completed", "find_voice.start", "find_voice.completed",
         "task.restart", "sync.follow.start")
"""The firings of one round of the task: seen, lost, heard, reacquired, seen again."""
STATES = {1.0: "done", -1.0: "aborted"}


def facts(parts, runs_here=lambda path: True) -> dict:
    """What the verdict reads from the modules, each fact from one module (JSON-able). A part
    of a deployed run collects the facts of its own modules (`runs_here(path)`); the facts of
    all parts together are what one process collects."""
    monitor, referee = parts["monitor"], parts["bearing_monitor"]
    runner, phase = parts["runner"], parts["phase"]
    out: dict = {}
    if runs_here(monitor.path):
        out["monitor"] = {"gaze_errors": [float(e) for e in monitor.gaze_errors],
                          "mimic_errors": [float(e) for e in monitor.mimic_errors],
                          "reacquisitions": [float(t) for t in monitor.reacquisitions],
                          "phase_time": {p: float(t) for p, t in monitor.phase_time.items()}}
    if runs_here(referee.path):
        out["bearing_monitor"] = {
            "both": {k: [float(e) for e in v] for k, v in referee.both.items()},
            "sound_only": {k: [float(e) for e in v] for k, v in referee.sound_only.items()},
            "acoustic_all": [float(e) for e in referee.acoustic_all],
            "unresolved": int(referee.unresolved), "cycles": int(referee.cycles),
            "fused_cycles": int(referee.fused_cycles),
            "first_fused_s": None if referee.first_fused_s is None
            else float(referee.first_fused_s)}
    if runs_here(runner.path):
        out["net"] = {"missed_events": dict(runner.net_state.missed_events),
                      "state": STATES.get(runner.state, "running"), "version": runner.version}
    if runs_here(phase.path):
        out["phase"] = {"turns_ended": int(phase.turns_ended)}
    return out


def judge(outcome, parts) -> dict:
    return decide(outcome, facts(parts))


def decide(outcome, known: dict) -> dict:
    """The verdict from the facts (`facts`)."""
    monitor = SimpleNamespace(**known["monitor"])
    referee = SimpleNamespace(**known["bearing_monitor"])
    gaze95 = percentile(monitor.gaze_errors, 95)
    mimic95 = percentile(monitor.mimic_errors, 95)
    reacquired = monitor.reacquisitions
    names = outcome.names
    metrics = {
        "gaze_error_p95_deg": round(gaze95, 3),
        "gaze_error_max_deg": round(max(monitor.gaze_errors), 3) if monitor.gaze_errors
        else None,
        "gaze_samples": len(monitor.gaze_errors),
        "mimic_error_p95_m": round(mimic95, 4),
        "mimic_samples": len(monitor.mimic_errors),
        "reacquisition_s": [round(t, 3) for t in reacquired],
        "phase_time_s": {p: round(t, 2) for p, t in monitor.phase_time.items()},
        **_bearing_metrics(referee),
        "wall_s": round(outcome.wall_s, 3),
        "turns_after_person": known["phase"]["turns_ended"],
        "task_state": known["net"]["state"],
        "net_version": known["net"]["version"],
        "missed_events": dict(known["net"]["missed_events"]),
    }
    failures = []
    if not monitor.gaze_errors:
        failures.append("the person was never tracked")
    elif gaze95 > GAZE_LIMIT_DEG:
        failures.append(f"gaze error p95 {gaze95:.2f} deg > {GAZE_LIMIT_DEG} deg")
    if not monitor.mimic_errors:
        failures.append("the arms never mimicked the hands")
    elif mimic95 > MIMIC_LIMIT_M:
        failures.append(f"mimic error p95 {mimic95 * 100:.1f} cm > {MIMIC_LIMIT_M * 100:.0f} cm")
    if not reacquired:
        failures.append("the person spoke while lost but was not seen again")
    elif max(reacquired) > REACQUIRE_LIMIT_S:
        failures.append(f"reacquisition took {max(reacquired):.2f} s > {REACQUIRE_LIMIT_S} s")
    failures += _bearing_failures(referee)
    if known["phase"]["turns_ended"] == 0:
        failures.append("the platform never turned after the person until the head was "
                        "centred again")
    if not _in_order(names, ROUND):
        failures.append(f"the task did not go round lost -> heard -> reacquired (firings: "
                        f"{names})")
    if known["net"]["state"] == "aborted":
        failures.append("the task net ended in its safe state (task.aborted)")
    return verdict(SCENARIO, outcome, metrics, failures)


def _in_order(names: list[str], wanted: tuple[str, ...]) -> bool:
    """``wanted`` occurs in ``names`` as a subsequence."""
    rest = iter(names)
    return all(any(n == w for n in rest) for w in wanted)


def _bearing_metrics(referee: BearingMonitor | SimpleNamespace) -> dict:
    """p95 bearing errors over the cycles where both senses have the person, and coverage."""
    both = referee.both
    return {
        **{f"bearing_error_{sense}_deg": round(percentile(errors, 95), 3)
           for sense, errors in both.items()},
        "bearing_samples": len(both["fused"]),
        **{f"bearing_error_{sense}_sound_only_deg": round(percentile(errors, 95), 3)
           for sense, errors in referee.sound_only.items()},
        "sound_only_samples": len(referee.sound_only["fused"]),
        "bearing_error_acoustic_all_deg": round(percentile(referee.acoustic_all, 95), 3),
        "acoustic_frames": len(referee.acoustic_all),
        "acoustic_unresolved_frames": referee.unresolved,
        "first_fused_s": None if referee.first_fused_s is None
        else round(referee.first_fused_s, 3),
        "fused_cycles": referee.fused_cycles,
        "cycles": referee.cycles,
    }


def _bearing_failures(referee: BearingMonitor | SimpleNamespace) -> list[str]:
    both = referee.both
    if referee.first_fused_s is None:
        return ["the fusion never gave a bearing"]
    if len(both["fused"]) < MIN_BOTH_SAMPLES:
        return [f"only {len(both['fused'])} cycles had the person both seen and heard "
                f"(< {MIN_BOTH_SAMPLES}): the fusion cannot be judged"]
    failures = []
    vision, acoustic, fused = (percentile(both[s], 95) for s in ("vision", "acoustic", "fused"))
    better = min(vision, acoustic)
    if fused > FUSION_LIMIT * better:
        failures.append(f"fused bearing error p95 {fused:.3f} deg > {FUSION_LIMIT} x the better "
                        f"sense's {better:.3f} deg (vision {vision:.3f}, sound {acoustic:.3f})")
    if referee.first_fused_s > FIRST_FUSED_LIMIT_S:
        failures.append(f"the first fused bearing came at {referee.first_fused_s:.3f} s "
                        f"> {FIRST_FUSED_LIMIT_S} s")
    if referee.fused_cycles < referee.cycles:
        failures.append(f"no fused bearing in {referee.cycles - referee.fused_cycles} of the "
                        f"{referee.cycles} cycles since its first")
    return failures
