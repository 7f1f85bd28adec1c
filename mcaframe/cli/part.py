"""`mcaframe part NAME`: run one part of a deployed robot in this process (mcaframe.parts).

The part builds the whole target (or scenario), compiles it with the deployment, runs only its
own modules and links them to the other parts over Zenoh: `--listen` where this part accepts
connections, `--connect` the other parts' endpoints (`tcp/HOST:PORT`), `--prefix` the key
prefix every part of the run shares. `mcaframe launch` starts parts this way on this machine.
"""

from __future__ import annotations

import json

from mcaframe.log.cli_options import add_record_arguments


def register(subparsers) -> None:
    parser = subparsers.add_parser("part", help="run one part of a deployed target",
                                   description=__doc__)
    parser.add_argument("name", help="the part to run (a part of the deployment)")
    parser.add_argument("--target", help="TARGET to build (default: the deployment's target)")
    parser.add_argument("--deployment", metavar="FILE",
                        help="deployment TOML (default: the one the target registers)")
    parser.add_argument("--scenario", help="run this scenario of TARGET")
    parser.add_argument("--sim", action="store_true",
                        help="simulated clock, in lock-step with the other parts")
    parser.add_argument("--duration", type=float, default=None, help="seconds of run time")
    parser.add_argument("--seed", type=int, default=1, help="random seed of a scenario")
    parser.add_argument("--rate", type=float, default=None,
                        help="Hz (default: the part's rate_hz; with --sim: 100)")
    parser.add_argument("--listen", action="append", default=[], metavar="ENDPOINT",
                        help="Zenoh endpoint to listen on, e.g. tcp/0.0.0.0:7447 (repeatable)")
    parser.add_argument("--connect", action="append", default=[], metavar="ENDPOINT",
                        help="Zenoh endpoint of another part, e.g. tcp/HOST:7447 (repeatable)")
    parser.add_argument("--prefix", default="mcaframe",
                        help="key prefix shared by every part of one run")
    parser.add_argument("--peers", default=None,
                        help="comma-separated parts to link with (default: every other part "
                             "that runs modules)")
    parser.add_argument("--share", metavar="FILE",
                        help="write this part's share of the result here (JSON; what launch "
                             "combines)")
    parser.add_argument("--recorder", metavar="PART", default=None,
                        help="the recording part of this run: send it every module, wait for it")
    add_record_arguments(parser, help_text="this part records the whole run (the deployment's "
                         "recording part)")
    parser.add_argument("--json", action="store_true", help="print the part's report as JSON")
    parser.set_defaults(func=_run, takes_extra_arguments=True)


def _run(args) -> int:
    from mcaframe.executor.shutdown import catch_early_signals

    catch_early_signals()  # a launcher's forwarded Ctrl-C may come while this part sets up
    from mcaframe.parts.part_main import run_part

    report = run_part(args)
    if args.json:
        print(json.dumps(report, indent=2, default=float))
    return int(report.get("exit_code", 1))
