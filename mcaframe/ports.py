"""Port vectors: the four named float64 vectors every module has, and their element names.

MCA2 derived element names from enums with a DESCR macro; here they come from Python
declarations and are checked once, so that everything downstream (edges, logs, graphs) can rely
on them being unique identifiers that also work as ROS 2 message field names.
"""

from __future__ import annotations

import keyword
import re
from collections.abc import Iterable, Iterator

from mcaframe.errors import StructureError

VECTORS = ("si", "so", "ci", "co")
"""Sensor input, sensor output, controller input, controller output: MCA2's four vectors."""

VECTOR_TITLES = {
    "si": "sensor input",
    "so": "sensor output",
    "ci": "controller input",
    "co": "controller output",
}

_ELEMENT_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def check_element_names(names: Iterable[str], where: str) -> tuple[str, ...]:
    """Validate element names: lowercase identifiers, unique, usable as ros2msg field names."""
    result = tuple(names)
    seen: set[str] = set()
    for name in result:
        if not isinstance(name, str) or not _ELEMENT_NAME.match(name) or keyword.iskeyword(name):
            raise StructureError(
                f"{where}: element name {name!r} is not a lowercase identifier "
                "(letters, digits, '_', starting with a letter)"
            )
        if "__" in name or name.endswith("_"):
            raise StructureError(
                f"{where}: element name {name!r} has '__' or a trailing '_' "
                "(not allowed in ROS 2 message fields, which logs use)"
            )
        if name in seen:
            raise StructureError(f"{where}: element name {name!r} is declared twice")
        seen.add(name)
    return result


class ElementIndex:
    """Name -> index of one port vector: `module.SO.q_elbow` or `module.SO["q_elbow"]`.

    Indices are plain ints so that hot code indexes numpy arrays directly, as MCA2 modules
    indexed their vectors with enum values.
    """

    __slots__ = ("names", "_index", "_module", "_vector")
    names: tuple[str, ...]
    _index: dict[str, int]
    _module: object
    _vector: str

    def __init__(self, names: tuple[str, ...], module: object, vector: str):
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "_index", {n: i for i, n in enumerate(names)})
        object.__setattr__(self, "_module", module)
        object.__setattr__(self, "_vector", vector)

    @property
    def _owner(self) -> str:
        """'robot/arm/ik.si': the full path at the time of asking (modules move into groups)."""
        return f"{getattr(self._module, 'path', self._module)}.{self._vector}"

    def __getattr__(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise AttributeError(f"{self._owner} has no element {name!r}") from None

    def __getitem__(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise StructureError(
                f"{self._owner} has no element {name!r} (known: {', '.join(self.names) or 'none'})"
            ) from None

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("element indices are fixed at declaration")

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __len__(self) -> int:
        return len(self.names)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def get(self, name: str, default: int | None = None) -> int | None:
        return self._index.get(name, default)

    def __repr__(self) -> str:
        return f"ElementIndex({self._owner}: {', '.join(self.names)})"
