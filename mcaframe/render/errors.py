"""Errors of the structure renderer, so the CLI can print them instead of a traceback."""

from __future__ import annotations

from mcaframe.errors import MCAFrameError

INSTALL_HINT = (
    "install graphviz to get the 'dot' program "
    "(Debian/Ubuntu: sudo apt-get install graphviz; macOS: brew install graphviz)"
)


class RenderError(MCAFrameError):
    """A structure cannot be drawn as asked (unknown group, bad option, bad output format).

    A malformed structure description is a `mcaframe.errors.StructureFormatError`."""


class DotNotFoundError(RenderError):
    """The graphviz `dot` program is not installed; only DOT text can be produced."""

    def __init__(self) -> None:
        super().__init__(f"'dot' not found on PATH; {INSTALL_HINT}")


class DotFailedError(RenderError):
    """`dot` ran but refused or crashed on the graph; carries its stderr."""
