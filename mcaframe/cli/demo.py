"""`mcaframe demo`: the main job on the built-in simulated robot, with a log and a graph.

It runs the registered demo scenario (entry-point group `mcaframe.demos`, first one wins) on the
real-time executor with recording; where no robot scenario is installed it runs the servo
example instead. Output goes to `--out`: the MCAP log and an SVG of the structure.
"""

from __future__ import annotations

import time
from importlib.metadata import entry_points
from pathlib import Path

DEMO_GROUP = "mcaframe.demos"


def run_demo(args) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    demos = list(entry_points(group=DEMO_GROUP))
    if demos:
        return int(demos[0].load()(out=out, sim=args.sim, quiet=False) or 0)
    return _servo_example(out, sim=args.sim)


def _servo_example(out: Path, *, sim: bool) -> int:
    from mcaframe.executor import Executor
    from mcaframe.targets import resolve_target

    group = resolve_target("example")
    plan = group.compile()
    log_path = out / "example.mcap"
    observers = []
    try:
        from mcaframe.log import Recorder

        observers.append(Recorder(str(log_path), plan, config={"target": "example"}))
    except ImportError:
        log_path = None
    started = time.perf_counter()
    result = Executor(plan, 1000.0, "sim" if sim else "real", observers=observers).run(
        duration=4.0)
    elapsed = time.perf_counter() - started
    print(f"servo example: 4.0 s at 1 kHz on the {'simulated' if sim else 'real-time'} clock "
          f"in {elapsed:.2f} s wall time: {result.reason}")
    for name, value in group.named("so").items():
        print(f"  {name} = {value:+.4f}")
    svg = _draw(group, out / "example.svg")
    if log_path is not None:
        print(f"log:   {log_path}  (open it in Foxglove: File > Open local file)")
        print(f"       replay: mcaframe replay {log_path} --rate 1")
    if svg is not None:
        print(f"graph: {svg}")
    return result.exit_code


def _draw(group, path: Path):
    try:
        from mcaframe.render import write_graph
        from mcaframe.render.graph_sources import source_from_group
        from mcaframe.render.structure_graph import structure_graph
    except ImportError:
        return None
    source = source_from_group(group)
    return write_graph(structure_graph(source.structure), path)


def register(subparsers) -> None:
    parser = subparsers.add_parser("demo", help="run the main demo and write its log and graph")
    parser.add_argument("--out", default="out", help="folder for the log and the graph")
    parser.add_argument("--sim", action="store_true", help="simulated instead of real-time clock")
    parser.set_defaults(func=run_demo)
