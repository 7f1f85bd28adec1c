"""The README's example runs verbatim and does what its comment says."""

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_example_runs_and_servo_reaches_target():
    blocks = _python_blocks()
    assert blocks, "README lost its Python example"
    example = blocks[0]
    assert 15 <= len(example.strip().splitlines()) <= 25
    namespace: dict = {}
    output = io.StringIO()
    with contextlib.redirect_stdout(output):
        exec(compile(example, str(README), "exec"), namespace)
    robot = namespace["robot"]
    assert abs(robot.named("so")["angle"] - 1.0) < 1e-3
    assert "'angle': 0.9999" in output.getvalue()
    assert [m.path for m in namespace["plan"].leaves] == ["robot/arm/joint", "robot/arm/servo"]


def test_readme_names_exactly_the_two_commands():
    text = README.read_text()
    assert "make demo" in text and "make test" in text
