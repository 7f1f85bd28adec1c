"""Registers `mcaframe bench can` without importing what it measures until it runs.

The benchmark itself lives in `mcaframe.modules.can.bench`; the CLI loads this small file
for every command, so the heavy imports wait until the benchmark is chosen.
"""

from __future__ import annotations


def _run(args) -> int:
    from mcaframe.modules.can.bench import run

    return run(args)


def register(subparsers) -> None:
    parser = subparsers.add_parser("can", help="CAN joint driver request/reply cycle")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--joints", type=int, default=23, help="joints on the bus (<= 32)")
    parser.add_argument("--cycles", type=int, default=2000, help="measured cycles")
    parser.add_argument("--no-realtime", dest="realtime", action="store_false",
                        help="skip SCHED_FIFO/mlockall (measure as an ordinary process)")
    parser.set_defaults(func=_run)
