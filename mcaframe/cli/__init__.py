"""The `mcaframe` command: a thin layer over public functions.

Each file in this package contributes one subcommand through `register(subparsers)`; the
subcommand stores its handler as `func` (returning the exit code). Adding a command means adding
a file, never editing a central table.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys

from mcaframe import __version__
from mcaframe.errors import MCAFrameError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mcaframe",
        description="Compose, run, record, replay and draw MCA2-style controller groups.",
    )
    parser.add_argument("--version", action="version", version=f"mcaframe {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        command = importlib.import_module(f"{__name__}.{info.name}")
        command.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra and not getattr(args, "takes_extra_arguments", False):
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    args.extra_arguments = extra
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except MCAFrameError as error:
        print(f"mcaframe: error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("mcaframe: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like: not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - interpreter exit flushes it
        return 0


if __name__ == "__main__":
    sys.exit(main())
