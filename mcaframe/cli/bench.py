"""`mcaframe bench NAME`: benchmark commands, one file each in `mcaframe.bench`."""

from __future__ import annotations

import importlib
import pkgutil

import mcaframe.bench as bench_package


def register(subparsers) -> None:
    parser = subparsers.add_parser("bench", help="run a benchmark (kernel, rt, net, record, ...)")
    inner = parser.add_subparsers(dest="benchmark", metavar="BENCHMARK")
    for info in sorted(pkgutil.iter_modules(bench_package.__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{bench_package.__name__}.{info.name}")
        if hasattr(module, "register"):
            module.register(inner)
    parser.set_defaults(func=lambda args: parser.print_help() or 2)
