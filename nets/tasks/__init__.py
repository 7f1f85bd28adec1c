"""Task descriptions shipped with mcaframe: the seed paper's experiments and more, as TOML task
files for ARMAR's catalogue, or one they name (`table2.toml`: the Table 2 world's) (`mcaframe
task check`, `mcaframe run armar --task FILE`).

`task_file("fetch_and_place")` is the path of ``fetch_and_place.toml``; `task_names()` lists
them."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from mcaframe.errors import TargetError


def task_names() -> list[str]:
    return sorted(entry.name[:-5] for entry in resources.files(__name__).iterdir()
                  if entry.name.endswith(".toml"))


def task_file(name: str) -> Path:
    path = Path(str(resources.files(__name__) / f"{name}.toml"))
    if not path.is_file():
        raise TargetError(f"no shipped task named '{name}' (shipped: {', '.join(task_names())})")
    return path
