"""`mcaframe bench NAME`: benchmark commands.

The kernel's own benchmarks are files in `mcaframe.bench`; benchmarks of what is built on the
kernel (the nets, the CAN driver, the robot) register through the `mcaframe.benchmarks`
entry-point group, so the kernel never imports them by name. Each provides
`register(subparsers)`.
"""

from __future__ import annotations

import importlib
import pkgutil
from importlib.metadata import entry_points

import mcaframe.bench as bench_package

ENTRY_POINT_GROUP = "mcaframe.benchmarks"


def register(subparsers) -> None:
    parser = subparsers.add_parser("bench", help="run a benchmark (kernel, rt, net, record, ...)")
    inner = parser.add_subparsers(dest="benchmark", metavar="BENCHMARK")
    registrars = {}
    for info in pkgutil.iter_modules(bench_package.__path__):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{bench_package.__name__}.{info.name}")
        if hasattr(module, "register"):
            registrars[info.name] = module.register
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        registrars.setdefault(entry.name, entry)
    for name in sorted(registrars):
        registrar = registrars[name]
        if not callable(getattr(registrar, "register", None)) and hasattr(registrar, "load"):
            registrar = registrar.load()
        (registrar.register if hasattr(registrar, "register") else registrar)(inner)
    parser.set_defaults(func=lambda args: parser.print_help() or 2)
