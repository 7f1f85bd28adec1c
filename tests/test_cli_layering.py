"""The kernel's CLI knows the robot, the CAN driver and the nets only through entry points."""

import subprocess
import sys

PROBE = """
import sys
from mcaframe.cli import build_parser
build_parser()
heavy = sorted(m for m in sys.modules
               if m.startswith(("mcaframe.groups.armar", "mcaframe.modules.can", "pinocchio")))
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
