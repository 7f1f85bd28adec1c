"""The kernel's CLI knows the robot, the CAN driver and the nets only through entry points."""

import subprocess
import sys

PROBE = """
import sys
from mcaframe.cli import build_parser
build_parser()
heavy = sorted(m for m in sys.modules
               if m.startswith(("mcaframe.groups", "mcaframe.modules", "mcaframe.nets",
                                "mcaframe.bench", "pinocchio", "can")))
print(",".join(heavy))
"""


def test_building_the_command_line_loads_no_robot_code():
    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                          timeout=60, check=True)
    assert done.stdout.strip() == ""


def test_kernel_sources_never_import_the_packages_built_on_it():
    from pathlib import Path

    kernel = Path(__file__).resolve().parent.parent / "mcaframe"
    offenders = []
    for source in kernel.rglob("*.py"):
        for number, line in enumerate(source.read_text().splitlines(), start=1):
            text = line.strip()
            if text.startswith(("import mcaframe.", "from mcaframe.")) and any(
                    name in text for name in ("mcaframe.modules", "mcaframe.groups",
                                               "mcaframe.nets")):
                offenders.append(f"{source.relative_to(kernel.parent)}:{number}: {text}")
    assert offenders == []


def test_benchmarks_live_with_what_they_measure_without_shims():
    """Every benchmark entry point names the module that measures (and registers) it."""
    from importlib.metadata import entry_points

    values = {entry.name: entry.value for entry in entry_points(group="mcaframe.benchmarks")}
    assert values["can"] == "mcaframe.modules.can.bench"
    assert values["armar"] == "mcaframe.groups.armar.bench"
    assert values["kernel"] == "mcaframe.bench.kernel"
    for entry in entry_points(group="mcaframe.benchmarks"):
        assert callable(entry.load().register), entry.value
