"""One part in this process: what `mcaframe part` does (mcaframe.parts.runtime has the link)."""

from __future__ import annotations

import os
import sys

from mcaframe.errors import TargetError
from mcaframe.log.cli_options import record_output, recording_outcome
from mcaframe.parts.launch import find_deployment, scenario_entry, write_share
from mcaframe.parts.runtime import PartSpec, part_priority
from mcaframe.parts.side_topics import side_observers
from mcaframe.parts.transport import LinkConfig, endpoints

SIM_RATE_HZ = 100.0


def run_part(args) -> dict:
    """Run the part `args.name`; its report (and, for a scenario, its share) as a dict."""
    deployment = find_deployment(args.target or "", args.deployment) if args.deployment \
        else None
    target = args.target or (deployment.target if deployment is not None else None)
    if target is None:
        raise TargetError("mcaframe part: give --target (the deployment names none)")
    if deployment is None:
        deployment = find_deployment(target, None)
    part = deployment.part(args.name)
    pin_process(part.name, part.cpus)
    config = LinkConfig(prefix=args.prefix, listen=endpoints(args.listen),
                        connect=endpoints(args.connect))
    peers = tuple(p for p in args.peers.split(",") if p) if args.peers else None
    recorder = part.name if part.record else args.recorder
    spec = PartSpec(part.name, config, peers, recorder=recorder, rate_hz=part.rate_hz,
                    realtime=part.realtime, priority=part_priority(deployment, part.name))
    output = record_output(args)
    if output is not None and not part.record:
        raise TargetError(f"part '{part.name}' does not record (the deployment's recording "
                          f"part: {deployment.recorder.name if deployment.recorder else 'none'})")
    if args.scenario:
        from mcaframe.cli.run import scenario_options

        scenario = scenario_entry(target, args.scenario)
        options = scenario_options(scenario, f"{target}.{args.scenario}", args.extra_arguments)
        share = scenario(sim=args.sim, record=output, duration=args.duration, seed=args.seed,
                         quiet=False, deployment=deployment, part=spec, **options)
        report_out = recording_outcome(output)
        if report_out is not None:
            share["recording"] = report_out.to_dict()
        write_share(args.share, share)
        report = dict(share.get("part") or {})
        outcome = share["outcome"]
        failed = bool(report.get("failure")) or outcome["failed"]
        report["exit_code"] = 128 + outcome["signal"] if outcome["signal"] else int(failed)
        _say(report, outcome["stop_reason"])
        return report
    return _run_target(args, target, deployment, part, spec)


def pin_process(part: str, cpus: tuple[int, ...] | None) -> list[int] | None:
    """The deployment's CPUs for this part, for every thread of the process: done first, so
    Zenoh's threads (started with the session) inherit them. A refusal (a CPU this machine or
    container lacks) warns and leaves the affinity as it was."""
    if cpus is None:
        return None
    try:
        os.sched_setaffinity(0, cpus)
    except (OSError, ValueError) as error:
        print(f"part '{part}': warning: cpus {list(cpus)} refused ({error}); running on cpus "
              f"{sorted(os.sched_getaffinity(0))}", file=sys.stderr, flush=True)
        return None
    got = sorted(os.sched_getaffinity(0))
    print(f"part '{part}': on cpus {got}", file=sys.stderr, flush=True)
    return got


def _run_target(args, target, deployment, part, spec: PartSpec) -> dict:
    from mcaframe.executor import Executor, RealtimeConfig
    from mcaframe.targets import resolve_target

    if args.extra_arguments:
        raise TargetError(f"mcaframe part: unknown options {' '.join(args.extra_arguments)}")
    group = resolve_target(target)
    plan = group.compile(deployment=deployment)
    runtime = spec.runtime(plan, lockstep=args.sim)
    rate = args.rate or (SIM_RATE_HZ if args.sim else part.rate_hz or SIM_RATE_HZ)
    realtime = spec.realtime_config() if not args.sim else RealtimeConfig.off()
    observers: list = [runtime]
    output = record_output(args)
    recorder = None
    if output is not None:
        from mcaframe.log import Recorder

        assert plan.assignment is not None  # compiled with the deployment just above
        recorder = Recorder(output, plan, side_topics=lambda module: False, config={
            "target": target, **plan.assignment.log_config(leaf.path for leaf in plan.leaves)})
        runtime.log = recorder
        observers.append(recorder)
    observers[1:1] = side_observers(runtime, plan, recorder)
    executor = Executor(plan, rate, "sim" if args.sim else "real", observers=observers,
                        realtime=realtime, print_table=False)
    result = executor.run(duration=args.duration)
    recording_outcome(output)
    report = runtime.report()
    report["stop_reason"] = result.reason
    report["overloaded"] = result.overloaded
    report["outputs"] = {leaf.path: {**leaf.named("so"), **leaf.named("co")}
                         for leaf in plan.leaves if leaf.path in runtime.local}
    report["exit_code"] = result.exit_code if not runtime.failure else max(1, result.exit_code)
    write_share(args.share, {"part": report, "result": {"reason": result.reason,
                                                        "exit_code": report["exit_code"]}})
    _say(report, result.reason)
    return report


def _say(report: dict, reason: str) -> None:
    line = f"part '{report.get('part')}': {report.get('cycles', 0)} cycles, {reason}"
    if report.get("failure"):
        line += f"; FAILED: {report['failure']}"
    print(line, file=sys.stderr, flush=True)
    superseded = report.get("superseded") or {}
    if superseded and report.get("recording"):
        print(f"part '{report.get('part')}': the log holds each module's latest sample at every "
              "cycle of this part; samples a faster part replaced before that: "
              + ", ".join(f"{part} {n}" for part, n in superseded.items()),
              file=sys.stderr, flush=True)
