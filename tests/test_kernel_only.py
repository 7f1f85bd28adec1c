"""`pip install mcaframe` is the kernel only: without the robot extra (pinocchio, python-can)
the kernel's commands work, and what needs the robot fails with one line naming the extra.

The commands run in a fresh interpreter whose import system refuses `pinocchio` and `can`
(and their submodules) as an uninstalled package would; `tools/kernel_only_install.py` checks
the same in a real virtual environment installed without extras.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

import mcaframe
from mcaframe.errors import MCAFrameError, MissingDependencyError
from mcaframe.optional import missing_modules, require

ROBOT_MODULES = ("pinocchio", "can")

# Runs `mcaframe ARGS...` with the named top-level modules unimportable; the last line of
# stdout lists which robot modules were imported anyway (none can be, but the check is cheap).
WRAPPER = """
import sys
from importlib.abc import MetaPathFinder
BLOCKED = tuple(sys.argv[1].split(","))
class Uninstalled(MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None
sys.meta_path.insert(0, Uninstalled())
from mcaframe.cli import main
code = main(sys.argv[2:])
sys.stdout.flush()
sys.exit(code)
"""

INSTALL_HINT = "pip install 'mcaframe[robot]'"


def _mcaframe(*args: str, blocked=ROBOT_MODULES, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", WRAPPER, ",".join(blocked), *args],
                          capture_output=True, text=True, timeout=60, cwd=cwd)


def test_the_wrapper_really_makes_the_robot_unimportable():
    done = subprocess.run(
        [sys.executable, "-c", WRAPPER.replace("from mcaframe.cli import main", "import can"),
         "pinocchio,can"], capture_output=True, text=True, timeout=60)
    assert done.returncode != 0
    assert "ModuleNotFoundError: No module named 'can'" in done.stderr


def test_version_and_list_without_the_robot():
    from mcaframe import __version__

    version = _mcaframe("--version")
    assert (version.returncode, version.stdout.strip()) == (0, f"mcaframe {__version__}")

    listing = _mcaframe("list", "--json")
    assert listing.returncode == 0, listing.stderr
    assert listing.stderr == ""
    found = json.loads(listing.stdout)
    assert found["targets"]["example"].startswith("Setpoints on top")
    armar = found["targets"]["armar"]
    assert armar.startswith("(not installed: needs pinocchio and python-can")
    assert INSTALL_HINT in armar
    # table2 runs on the kernel alone; the scenarios on the robot say what they need
    assert "not installed" not in found["scenarios"]["armar --scenario table2"]
    assert INSTALL_HINT in found["scenarios"]["armar --scenario dual-arm"]
    assert INSTALL_HINT in found["demos"]["armar.fetch-and-place"]
    assert found["benchmarks"]["can"] == f"(not installed: needs python-can: {INSTALL_HINT})"
    assert "not installed" not in found["benchmarks"]["kernel"]
    assert "table2" in found["nets"]

    text = _mcaframe("list", "targets")
    assert text.returncode == 0 and "Traceback" not in text.stderr + text.stdout


def test_kernel_commands_run_without_the_robot(tmp_path):
    run = _mcaframe("run", "example", "--sim", "--duration", "0.5", "--json", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert (result["target"], result["reason"]) == ("example", "end")
    assert set(result["outputs"]["so"]) >= {"q_axis_a", "q_axis_b"}

    check = _mcaframe("net", "check", "table2", "--json")
    assert check.returncode == 0, check.stderr
    report = json.loads(check.stdout)
    assert (report["states"], report["deadlocks"], report["live"]) == (8, [], True)

    graph = _mcaframe("graph", "example", "-o", str(tmp_path / "example.dot"))
    assert graph.returncode == 0, graph.stderr
    assert (tmp_path / "example.dot").read_text().startswith("digraph example {")


def test_recording_and_reading_logs_without_the_robot(tmp_path):
    run = _mcaframe("run", "example", "--sim", "--duration", "0.2", "--record", "run.mcap",
                    cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    info = _mcaframe("log", "info", "run.mcap", cwd=tmp_path)
    assert info.returncode == 0, info.stderr
    assert "/example/axis_a" in info.stdout
    graph = _mcaframe("graph", "run.mcap", "-o", "from_log.dot", cwd=tmp_path)
    assert graph.returncode == 0, graph.stderr
    assert (tmp_path / "from_log.dot").read_text().startswith("digraph example {")


@pytest.mark.parametrize("args", [
    ("run", "armar", "--sim", "--duration", "0.1"),
    ("run", "armar", "--scenario", "fetch-and-place", "--sim"),
    ("graph", "armar", "-o", "armar.dot"),
    ("demo", "--sim", "--out", "demo"),
    ("bench", "armar"),
    ("run", "mcaframe.groups.armar:build_robot", "--sim", "--duration", "0.1"),
])
def test_what_needs_the_robot_fails_with_one_line_naming_the_extra(args, tmp_path):
    done = _mcaframe(*args, cwd=tmp_path)
    assert done.returncode == 1
    assert done.stderr.splitlines() == [
        f"mcaframe: error: the ARMAR robot needs pinocchio and python-can: {INSTALL_HINT}"]
    assert list(tmp_path.iterdir()) == []  # nothing written before the refusal


def test_one_missing_package_is_named_alone(tmp_path):
    done = _mcaframe("bench", "can", blocked=("can",), cwd=tmp_path)
    assert done.returncode == 1
    assert done.stderr.splitlines() == [
        "mcaframe: error: mcaframe.modules.can (the CAN joint driver) needs python-can: "
        f"{INSTALL_HINT}"]


PROBE = """
import importlib, pkgutil, sys
import mcaframe, mcaframe.cli
from mcaframe.cli import build_parser
build_parser()
imported = ["mcaframe"]
for info in pkgutil.walk_packages(mcaframe.__path__, "mcaframe."):
    if info.name == "mcaframe.__main__" or info.name.startswith(
            ("mcaframe.modules", "mcaframe.groups", "mcaframe.bench.peer_")):
        continue  # the command itself, the robot packages, the peers of the bench extra
    imported.append(info.name)
    importlib.import_module(info.name)
print(len(imported))
print(",".join(sorted(m for m in sys.modules if m.partition(".")[0] in ("pinocchio", "can"))))
"""


def test_no_kernel_module_imports_the_robot_packages():
    """Every kernel and CLI module imports with pinocchio and can installed but unused."""
    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    count, robot = done.stdout.split("\n")[:2]
    kernel = Path(mcaframe.__file__).parent
    files = [f for f in kernel.rglob("*.py")
             if f.name != "__main__.py" and not f.name.startswith("peer_")]
    assert int(count) == len(files)  # the walk reached every file of the kernel
    assert robot == ""


def test_require_names_what_is_missing_and_the_extra():
    require({"json": "json"}, extra="x", needed_by="nothing")  # present: no error
    assert missing_modules({"json": "json", "no_such_module_mcaframe": "nsm"}) == ("nsm",)
    with pytest.raises(MissingDependencyError) as raised:
        require({"no_such_module_a": "A", "json": "json", "no_such_module_b": "B"},
                extra="robot", needed_by="the thing")
    error = raised.value
    assert str(error) == f"the thing needs A and B: {INSTALL_HINT}"
    assert isinstance(error, MCAFrameError) and isinstance(error, ModuleNotFoundError)
    assert (error.missing, error.extra, error.name) == (("A", "B"), "robot", "A")


def test_the_table2_task_runs_on_the_kernel_alone(tmp_path):
    """The Table 2 scenario is a task run by the planner; neither needs the robot extra."""
    run = _mcaframe("run", "armar", "--scenario", "table2", "--sim", "--json", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    verdict = json.loads(run.stdout)
    assert verdict["success"] and verdict["metrics"]["transitions_fired"] == 10
