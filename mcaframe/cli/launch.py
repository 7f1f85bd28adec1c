"""`mcaframe launch TARGET --parts a,b,c`: run a deployed target as parts on this machine.

Each part is a process (`mcaframe part NAME ...`) whose output is prefixed with its name;
SIGINT and SIGTERM are forwarded to every part, and `--timeout` stops them all. With
`--scenario` the parts' shares become one verdict, printed as `mcaframe run` prints it (the same
JSON keys with `--json`); with `--sim` the parts advance in lock-step on one simulated clock.
"""

from __future__ import annotations

import json
import signal
import sys
import time


def register(subparsers) -> None:
    parser = subparsers.add_parser("launch", help="run a deployed target as parts (processes)",
                                   description=__doc__)
    parser.add_argument("target", help="registered name or package.module:factory")
    parser.add_argument("--parts", required=True,
                        help="comma-separated parts of the deployment to start here")
    parser.add_argument("--deployment", metavar="FILE",
                        help="deployment TOML (default: the one the target registers)")
    parser.add_argument("--scenario", help="run a registered scenario of TARGET")
    parser.add_argument("--sim", action="store_true",
                        help="simulated clock: every part in lock-step on it")
    parser.add_argument("--duration", type=float, default=None, help="seconds of run time")
    parser.add_argument("--seed", type=int, default=1, help="random seed of a scenario")
    parser.add_argument("--rate", type=float, default=None, help="Hz for every part")
    parser.add_argument("--connect", action="append", default=[], metavar="ENDPOINT",
                        help="also connect every part to this endpoint (parts elsewhere)")
    parser.add_argument("--prefix", default=None,
                        help="key prefix of the run (default: unique to this launch)")
    parser.add_argument("--timeout", type=float, default=None, metavar="S",
                        help="stop every part after S seconds of wall time")
    parser.add_argument("--record", metavar="FILE.mcap", default=None,
                        help="record the whole run into one MCAP file (starts the "
                             "deployment's recording part too)")
    parser.add_argument("--force", action="store_true",
                        help="replace an existing FILE.mcap (once the new log is complete)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.set_defaults(func=_run, takes_extra_arguments=True)


def _run(args) -> int:
    from mcaframe.parts import DeploymentError
    from mcaframe.parts.launch import Launcher, find_deployment, scenario_entry
    from mcaframe.parts.transport import endpoints

    deployment = find_deployment(args.target, args.deployment)
    names = [p.strip() for p in args.parts.split(",") if p.strip()]
    for name in names:
        deployment.part(name)  # an unknown name is an error naming the parts
    scenario = scenario_entry(args.target, args.scenario) if args.scenario else None
    extra: dict[str, list[str]] = {}
    if args.record:
        from mcaframe.log.cli_options import record_output

        record_output(args)  # checked before any part starts
        recorder = deployment.recorder
        if recorder is None:
            raise DeploymentError(f"deployment '{deployment.name}' has no recording part "
                                  "(record = true)")
        if recorder.name not in names:
            names.append(recorder.name)
        for name in names:
            extra[name] = ["--recorder", recorder.name]
        extra[recorder.name] += ["--record", args.record] + (["--force"] if args.force else [])
    command = ["--target", args.target]
    if args.deployment:
        command += ["--deployment", args.deployment]
    if args.scenario:
        command += ["--scenario", args.scenario]
    if args.sim:
        command.append("--sim")
    if args.duration is not None:
        command += ["--duration", repr(args.duration)]
    if args.rate is not None:
        command += ["--rate", repr(args.rate)]
    command += ["--seed", str(args.seed), *args.extra_arguments]
    launcher = Launcher(names, quiet_stdout=args.json, timeout_s=args.timeout,
                        connect=endpoints(args.connect), prefix=args.prefix)
    started = time.perf_counter()
    launcher.start(command, extra)
    codes = launcher.wait()
    wall = time.perf_counter() - started
    interrupted = launcher.interrupted_by
    if scenario is None:
        failed = {n: c for n, c in codes.items() if c != 0}
        summary = {"parts": codes, "success": not failed, "wall_s": round(wall, 3)}
        if args.json:
            print(json.dumps(summary, indent=2))
        else:
            print(f"launch {args.target}: " + ", ".join(f"{n} exit {c}" for n, c in
                                                        codes.items()))
        if interrupted:
            return 128 + interrupted
        return 0 if not failed else 1
    shares = launcher.shares()
    missing = [n for n in names if n not in {(s.get("part") or {}).get("part") for s in shares}]
    recording = next((s["recording"] for s in shares if "recording" in s), None)
    # a verdict needs every part's share (each holds the facts of its own modules)
    verdict = scenario.combine(shares, wall) if shares and not missing else {
        "scenario": args.scenario, "success": False,
        "interrupted": signal.Signals(interrupted).name if interrupted else None,
        "metrics": {}, "firings": [], "duration_s": 0.0, "reason": "", "failures": []}
    if missing:
        verdict["success"] = False
        why = f"part(s) {', '.join(missing)} ended without a result (exit codes: " + \
            ", ".join(f"{n} {codes[n]}" for n in missing) + ")"
        verdict["reason"] = "; ".join(r for r in (verdict.get("reason"), why) if r)
    if recording is not None:
        verdict["recording"] = recording
        if not recording.get("complete"):
            verdict["success"] = False
    if args.json:
        print(json.dumps(verdict, indent=2, default=float))
    else:
        word = "INTERRUPTED" if verdict.get("interrupted") else \
            "SUCCESS" if verdict["success"] else "FAILURE"
        print(f"scenario {verdict['scenario']}: {word} in {verdict['duration_s']:.2f} s "
              f"{'simulated' if args.sim else 'real time'}, as parts {', '.join(names)}")
        for name, value in verdict["metrics"].items():
            print(f"  {name}: {value}")
        if verdict.get("reason"):
            print(f"  reason: {verdict['reason']}")
        print(f"  firings: {' '.join(verdict['firings'])}")
    sys.stdout.flush()
    if interrupted or verdict.get("interrupted"):
        return 128 + (interrupted or signal.Signals[verdict["interrupted"]])
    return 0 if verdict["success"] else 1
