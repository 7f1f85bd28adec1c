"""`mcaframe run TARGET`: build a group, run it on the simulated or real-time clock.

With `--scenario NAME` the run is handed to a registered scenario (entry-point group
`mcaframe.scenarios`), which builds its own world and coordination net and ends with a verdict.
With `--task FILE` a task description is run by TARGET's task runner (entry-point group
`mcaframe.task_runs`): planned, verified, run in the target's world, judged like a scenario.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
from importlib.metadata import entry_points

from mcaframe.errors import TargetError
from mcaframe.log.cli_options import add_record_arguments

SCENARIO_GROUP = "mcaframe.scenarios"
TASK_RUN_GROUP = "mcaframe.task_runs"
_SHOWN = 8  # output elements printed after a run; --json gives all


def _parse_rates(text: str) -> float | dict[str, float]:
    """'1000' for every container, or 'main=1000,coord=100' per container."""
    def rate(value: str, where: str) -> float:
        try:
            hz = float(value)
        except ValueError:
            raise TargetError(f"--rate {where}: {value!r} is not a number of Hz") from None
        if not 0.0 < hz <= 100_000.0:
            raise TargetError(f"--rate {where}: {hz:g} Hz is outside (0, 100000]")
        return hz

    if "=" not in text:
        return rate(text, "")
    rates = {}
    for item in text.split(","):
        name, _, value = item.partition("=")
        rates[name.strip()] = rate(value, name.strip())
    return rates


def run_target(args) -> int:
    from mcaframe.executor import Executor
    from mcaframe.executor.overrun import parse_policies
    from mcaframe.log.cli_options import announce, record_output, recording_outcome
    from mcaframe.targets import resolve_target

    if args.scenario or args.task:
        return _run_scenario(args)
    overrun = parse_policies(args.overrun or "skip")
    output = record_output(args)  # checked with the other arguments, before anything opens
    group = resolve_target(args.target)
    deployment = _deployment(args)
    plan = group.compile(strict=args.strict, deployment=deployment)
    executor = Executor(plan, _parse_rates(args.rate), _clock(args),
                        print_table=not args.json, keep_going=args.keep_going,
                        overrun=overrun)
    if deployment is not None:
        from mcaframe.parts.boundary import LocalBoundary

        executor.observers.append(LocalBoundary(plan))
    live = start_live(args, plan)  # before the log: a port in use leaves no file behind
    recorder = None
    if output is not None:  # the file is created only once everything else is known good
        from mcaframe.log import Recorder

        try:
            recorder = Recorder(output, plan, config={
                "target": args.target, "rate": args.rate,
                "clock": "sim" if args.sim else "real",
                **(plan.assignment.log_config(leaf.path for leaf in plan.leaves)
                   if plan.assignment is not None else {})})
        except BaseException:
            if live is not None:
                live.close()
            raise
        executor.observers.append(recorder)
        if not args.json:
            announce(output)
    from mcaframe.progress import RunProgress

    executor.observers.append(RunProgress(args.duration, desc=args.target))  # terminal only
    if live is not None:
        live.recorder = recorder  # operator requests go into the log too
        executor.observers.append(live)
    try:
        result = executor.run(duration=args.duration, cycles=args.cycles)
    finally:
        if live is not None:
            live.close()
    report = recording_outcome(output)
    errors = [str(error) for error in result.errors]
    exit_code = result.exit_code
    if report is not None and not report.complete:
        errors.append(report.error or "the log is incomplete")
        exit_code = exit_code or 1  # data was lost: never a success
    if args.json:
        document = {
            "target": args.target,
            "reason": result.reason,
            "exit_code": exit_code,
            "interrupted": result.signal_name,
            "errors": errors,
            "failures": [error.to_dict() for error in result.errors],
            "escalations": result.escalations,
            "overloaded": result.overloaded,
            "held": result.held,
            "stats": executor.stats(),
            "outputs": {vector: group.named(vector) for vector in ("so", "co")},
        }
        if report is not None:
            document["recording"] = report.to_dict()
        if live is not None:
            document["live"] = live.stats()
        print(json.dumps(document, indent=2, default=float))
    else:
        print(f"{args.target}: {result.reason}")
        for error in result.errors:
            where = f" at {error.location}" if error.location is not None else ""
            print(f"  FAILED: '{error.path}' in {error.phase}() at cycle {error.cycle}{where}: "
                  f"{type(error.cause).__name__}: {error.cause}")
        for line in result.escalations:
            print(f"  escalation: {line}")
        for entry in result.overloaded:
            print(f"  overloaded: container '{entry['container']}' overran in "
                  f"{100 * entry['overrun_fraction']:.0f} % of {entry['cycles']} cycles "
                  f"({entry['achieved_rate_hz']:.4g} of {entry['rate_hz']:g} Hz)")
        for row in result.held:
            print(f"  held: {row['module']}.ci.{row['element']}: {row['count']} non-finite "
                  f"value(s) from {row['producer']}, first at cycle {row['first_cycle']}")
        for vector in ("so", "co"):
            values = list(group.named(vector).items())
            if values:
                shown = ", ".join(f"{k}={v:.4g}" for k, v in values[:_SHOWN])
                hidden = len(values) - _SHOWN
                more = f" ... and {hidden} more (--json)" if hidden > 0 else ""
                print(f"  {group.path}.{vector}: {shown}{more}")
        if report is not None and report.complete:
            print(f"  recorded to {args.record} ({report.seconds_kept:.3f} s of log time)")
    return exit_code


def _pace(args) -> float | None:
    """How fast simulated time may go against the wall clock: --speed, or 1 with --live (so a
    person can watch), else None (as fast as it goes)."""
    if not args.sim:
        return None
    return args.speed if args.speed is not None else (1.0 if args.live is not None else None)


def _clock(args):
    """The run's clock: real time, the simulated clock as fast as it goes, or paced."""
    if not args.sim:
        return "real"
    speed = _pace(args)
    if speed is None:
        return "sim"
    from mcaframe.executor import PacedSimClock

    return PacedSimClock(speed)


def start_live(args, plan, recorder=None):
    """The live view `--live [HOST:]PORT` asks for (None without it), announced on stderr."""
    if args.live is None:
        return None
    from mcaframe.live import Live, announce, parse_address
    from mcaframe.live.server import DEFAULT_RATE_HZ

    host, port = parse_address(args.live)
    rate = DEFAULT_RATE_HZ if args.live_rate is None else args.live_rate
    live = Live(plan, host, port, readonly=args.live_readonly,
                allow_any_address=args.live_any_address, recorder=recorder,
                max_rate_hz=None if rate == math.inf else rate,
                start_epoch=getattr(args, "log_epoch", "auto"))
    print(f"mcaframe: {announce(live)}", file=sys.stderr, flush=True)
    return live


def live_address_refused(args, command: str) -> bool:
    """Check --live's address before anything starts; True (and a message) if refused."""
    from mcaframe.live import LiveError, parse_address
    from mcaframe.live.address import check_host

    try:
        host, _ = parse_address(args.live)
        check_host(host, args.live_any_address)
    except LiveError as error:
        print(f"mcaframe {command}: {error}", file=sys.stderr)
        return True
    return False


def _live_rate(text: str) -> float:
    """--live-rate's value: Hz, or 'full' (every cycle: infinity)."""
    if text.strip().lower() == "full":
        return math.inf
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of Hz or 'full', got '{text}'") \
            from None


def add_live_arguments(parser) -> None:
    """--live and its safety flags (run and replay share them)."""
    parser.add_argument("--live", nargs="?", const="", default=None, metavar="[HOST:]PORT",
                        help="serve the run to Foxglove (Open connection -> Foxglove "
                        "WebSocket -> ws://127.0.0.1:8765); default 127.0.0.1:8765")
    parser.add_argument("--live-any-address", action="store_true",
                        help="let --live listen on an address other than loopback (anyone "
                        "reaching it can change parameters and stop the run)")
    parser.add_argument("--live-rate", type=_live_rate, default=None, metavar="HZ|full",
                        help="send at most HZ cycles a second per container to the live view "
                        "(default 50; 'full': every cycle; the recording keeps every cycle)")
    parser.add_argument("--live-readonly", action="store_true",
                        help="the live view shows and reads parameters but sets none and "
                        "offers no operator services")


def _run_scenario(args) -> int:
    from mcaframe.log.cli_options import announce, record_output, recording_outcome

    output = record_output(args)  # before the scenario (and its robot) is even loaded
    if args.task:
        scenario, options = _task_run(args)
    else:
        scenario, options = _scenario(args)
    if not args.json:
        announce(output)
    deployment = _deployment(args)
    if deployment is not None:
        import inspect

        what = "a task file" if args.task else f"scenario '{args.scenario}'"
        if "deployment" not in inspect.signature(scenario).parameters:
            raise TargetError(f"{what} of '{args.target}' does not run with a deployment")
        options["deployment"] = deployment
    lives: list = []

    def make_live(plan, observers):
        from mcaframe.log import Recorder

        recorder = next((o for o in observers if isinstance(o, Recorder)), None)
        lives.append(start_live(args, plan, recorder))
        return lives[-1]

    from mcaframe.executor.attach import attach

    try:
        with attach(make_live if args.live is not None else None, pace=_pace(args)):
            verdict = scenario(sim=args.sim, record=output, duration=args.duration,
                               seed=args.seed, quiet=args.json, **options)
    finally:
        for live in lives:
            live.close()
    if lives:
        verdict["live"] = lives[-1].stats()
    return _report(args, verdict, output, recording_outcome)


def _scenario(args):
    scenarios = {ep.name: ep for ep in entry_points(group=SCENARIO_GROUP)}
    key = f"{args.target}.{args.scenario}"
    if key not in scenarios:
        known = sorted(name.partition(".")[2] for name in scenarios
                       if name.startswith(f"{args.target}."))
        raise TargetError(
            f"TARGET '{args.target}' has no scenario '{args.scenario}' "
            f"(known: {', '.join(known) or 'none'})"
        )
    scenario = scenarios[key].load()
    return scenario, _scenario_options(scenario, key, args.extra_arguments)


def _task_run(args):
    """TARGET's task runner with the task file bound; its options like a scenario's."""
    from functools import partial

    runners = {ep.name: ep for ep in entry_points(group=TASK_RUN_GROUP)}
    if args.target not in runners:
        raise TargetError(f"TARGET '{args.target}' runs no task files (targets with a task "
                          f"runner: {', '.join(sorted(runners)) or 'none'})")
    runner = runners[args.target].load()
    options = _scenario_options(runner, f"{args.target}.task", args.extra_arguments)
    return partial(runner, args.task), options


def _report(args, verdict: dict, output, recording_outcome) -> int:
    interrupted = verdict.get("interrupted")
    report = recording_outcome(output)
    if report is not None:
        verdict["recording"] = report.to_dict()
        if not report.complete:  # the run lost data: not a success, whatever the task did
            verdict["success"] = False
            verdict["reason"] = "; ".join(r for r in (verdict.get("reason"), report.error) if r)
    if args.json:
        print(json.dumps(verdict, indent=2, default=float))
    else:
        from mcaframe.verdict_text import verdict_block

        written = {}
        if report is not None:
            written["log"] = (f"{args.record} ({report.seconds_kept:.3f} s of log time)"
                              if report.complete else f"INCOMPLETE: {report.error}")
        print(verdict_block(verdict, clock="simulated" if args.sim else "real time",
                            written=written))
    if interrupted:
        return 128 + signal.Signals[interrupted]
    return 0 if verdict["success"] else 1


def _scenario_options(scenario, key: str, extra: list[str]) -> dict:
    """Options a scenario declares for itself (`scenario.add_arguments(parser)`), parsed from
    what the `run` command did not know; the kernel's CLI knows no scenario's flags."""
    target, _, name = key.partition(".")
    add_arguments = getattr(scenario, "add_arguments", None)
    if add_arguments is None:
        if extra:
            raise TargetError(f"scenario '{name}' of '{target}' takes no option "
                              f"{' '.join(extra)!r}")
        return {}
    parser = argparse.ArgumentParser(prog=f"mcaframe run {target} --scenario {name}",
                                     add_help=False, exit_on_error=False)
    add_arguments(parser)
    try:
        options, unknown = parser.parse_known_args(extra)
    except argparse.ArgumentError as error:
        raise TargetError(f"scenario '{name}': {error}") from None
    if unknown:
        raise TargetError(f"scenario '{name}' of '{target}' has no option "
                          f"{' '.join(unknown)!r}; {parser.format_usage().strip()}")
    return vars(options)


scenario_options = _scenario_options  # also what `mcaframe part` / `launch` parse with


def _deployment(args):
    """`--deployment [FILE]`: one process with the deployment's part boundaries (each edge
    between two parts a one-cycle delay, as between processes; mcaframe.parts)."""
    if args.deployment is None:
        return None
    from mcaframe.parts.launch import find_deployment

    return find_deployment(args.target, args.deployment or None)


def register(subparsers) -> None:
    parser = subparsers.add_parser("run", help="run a group (TARGET) on an executor")
    parser.add_argument("target", help="registered name (e.g. example) or package.module:factory")
    parser.add_argument("--duration", type=float, default=None, help="seconds of run time")
    parser.add_argument("--cycles", type=int, default=None, help="stop after this many cycles")
    parser.add_argument("--sim", action="store_true",
                        help="simulated clock: lockstep, as fast as possible, deterministic")
    parser.add_argument("--rate", default="1000",
                        help="Hz for every container, or name=Hz,name=Hz per container")
    parser.add_argument("--speed", type=float, default=None, metavar="X",
                        help="with --sim: pace simulated time to X times the wall clock "
                        "(default with --live: 1)")
    add_record_arguments(parser)
    add_live_arguments(parser)
    parser.add_argument("--scenario", help="run a registered scenario of TARGET")
    parser.add_argument("--task", metavar="FILE",
                        help="run a task description (TOML) on TARGET, judged like a scenario")
    parser.add_argument("--seed", type=int, default=1, help="random seed of a scenario")
    parser.add_argument("--strict", action="store_true", help="unconnected inputs are errors")
    parser.add_argument("--overrun", metavar="POLICY",
                        help="what a cycle ending after its deadline does: skip (default), "
                             "catch-up[:MAX_LATE], escalate[:OVERRUNS/WINDOW][:stop|:safe-state]"
                             " (safe_state() hooks, then stop or go on; the run fails), or "
                             "NAME=POLICY,... per container")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--deployment", nargs="?", const="", default=None, metavar="FILE",
                        help="run in one process with the part boundaries of a deployment "
                             "(FILE, or the target's own): each edge between two parts is a "
                             "one-cycle delay, as between the processes of `mcaframe launch`")
    parser.add_argument("--keep-going", action="store_true",
                        help="after a module failure, stop only its top-level group and run "
                        "the others to the end (the run still exits 1)")
    parser.set_defaults(takes_extra_arguments=True)  # a scenario's own options
    parser.set_defaults(func=_checked)


def _checked(args) -> int:
    if args.scenario and args.task:
        print("mcaframe run: give --scenario NAME or --task FILE, not both", file=sys.stderr)
        return 2
    scenario = args.scenario or args.task  # a task run is judged like a scenario
    if args.duration is None and args.cycles is None and not scenario \
            and args.live is None:
        print("mcaframe run: give --duration S or --cycles N (with --live: or neither, to run "
              "until Ctrl-C or the operator's stop)", file=sys.stderr)
        return 2
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        print(f"mcaframe run: --duration must be a finite number of seconds > 0 "
              f"(got {args.duration:g})", file=sys.stderr)
        return 2
    if args.extra_arguments and not scenario:
        print(f"mcaframe run: unrecognized arguments: {' '.join(args.extra_arguments)}",
              file=sys.stderr)
        return 2
    if args.keep_going and scenario:
        print("mcaframe run: --keep-going applies to a plain run of TARGET; a scenario stops at "
              "its first module failure and reports a FAILURE", file=sys.stderr)
        return 2
    if args.overrun is not None and scenario:
        print("mcaframe run: --overrun applies to a TARGET run; a scenario sets its own "
              "executor", file=sys.stderr)
        return 2
    if args.speed is not None and not args.sim:
        print("mcaframe run: --speed paces the simulated clock: add --sim (the real-time "
              "clock runs at 1x)", file=sys.stderr)
        return 2
    if args.speed is not None and not (math.isfinite(args.speed) and args.speed > 0):
        print(f"mcaframe run: --speed must be a finite number > 0 (got {args.speed:g})",
              file=sys.stderr)
        return 2
    if (args.live_any_address or args.live_readonly or args.live_rate is not None) \
            and args.live is None:
        print("mcaframe run: --live-any-address, --live-readonly and --live-rate go with "
              "--live", file=sys.stderr)
        return 2
    if args.live_rate is not None and not (args.live_rate > 0 and not math.isnan(args.live_rate)):
        print(f"mcaframe run: --live-rate must be a number of Hz > 0 or 'full' "
              f"(got {args.live_rate:g})",
              file=sys.stderr)
        return 2
    if args.live is not None and live_address_refused(args, "run"):
        return 2
    if args.cycles is not None and args.cycles <= 0:
        print(f"mcaframe run: --cycles must be > 0 (got {args.cycles})", file=sys.stderr)
        return 2
    return run_target(args)
