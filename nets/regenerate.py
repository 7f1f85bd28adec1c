"""Write each Python-built net of this package as its PNML file: ``python -m
mcaframe.nets.regenerate`` after editing a net's Python (``--check`` only reports the files
that differ, and exits 1 if any does).

The Python is the source: the scenarios import its names (groups, segments, place names), and
a variant of a net can be built from the same description. The PNML files are
its export for other PNML tools, so they carry a note saying where they come from.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from mcaframe.petri.pnml import write_pnml

PACKAGE = "mcaframe.nets"
HERE = Path(__file__).resolve().parent


def pnml_text(name: str) -> str:
    """The PNML file the net ``name`` is shipped as: its ``build()`` written by ``write_pnml``,
    with a note after the XML declaration naming the Python it is generated from."""
    net = importlib.import_module(f"{PACKAGE}.{name}").build()
    declaration, _, body = write_pnml(net).partition("\n")
    note = (f"<!-- Generated from {PACKAGE}.{name}.build() by python -m {PACKAGE}.regenerate;"
            f" edit {name}.py, not this file. -->")
    return f"{declaration}\n{note}\n{body}"


def stale_files(directory: Path = HERE) -> list[Path]:
    """The PNML files in ``directory`` that are missing or differ from their net's Python."""
    from mcaframe.nets import python_nets

    return [directory / f"{name}.pnml" for name in python_nets()
            if not (directory / f"{name}.pnml").is_file()
            or (directory / f"{name}.pnml").read_text(encoding="utf-8") != pnml_text(name)]


def regenerate(directory: Path = HERE) -> list[Path]:
    """Rewrite the stale PNML files in ``directory``; the files written."""
    written = stale_files(directory)
    for path in written:
        path.write_text(pnml_text(path.stem), encoding="utf-8")
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog=f"python -m {PACKAGE}.regenerate",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true",
                        help="only list the PNML files that differ from their Python")
    parser.add_argument("--directory", type=Path, default=HERE,
                        help="where the PNML files are (default: this package)")
    args = parser.parse_args(argv)
    if args.check:
        stale = stale_files(args.directory)
        for path in stale:
            state = "differs from" if path.is_file() else "is missing, the net is"
            print(f"{path}: {state} {PACKAGE}.{path.stem}.build(); run "
                  f"python -m {PACKAGE}.regenerate", file=sys.stderr)
        return 1 if stale else 0
    for path in regenerate(args.directory):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
