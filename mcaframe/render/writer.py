"""Write a graph to disk: rendered by `dot` when it is installed, as DOT text when it is not.

`dot` is a system program, not a Python dependency, so a machine without it must still get a
useful result: the .dot file (viewable in any Graphviz viewer, or rendered later) plus one line
saying how to install graphviz. Never a traceback for a missing program.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path
from typing import TextIO

import graphviz

from mcaframe.render.errors import INSTALL_HINT, DotFailedError, DotNotFoundError, RenderError

RENDERED_FORMATS = ("svg", "png", "pdf")
DOT_SUFFIXES = (".dot", ".gv")


def find_dot() -> str | None:
    """Path of the `dot` program, or None. Tests replace this to simulate a bare machine."""
    return shutil.which("dot")


def write_graph(
    graph: graphviz.Digraph, out_path: str | Path, *, notice: TextIO | None = None
) -> Path:
    """Write `graph` to `out_path` (.svg, .png, .pdf rendered by dot; .dot/.gv as DOT text).

    Returns the file actually written: `out_path`, or the same name with `.dot` when `dot` is
    missing (then one line saying so, and how to install graphviz, goes to `notice`, stderr by
    default).
    """
    out = Path(out_path)
    suffix = out.suffix.lower()
    if suffix in DOT_SUFFIXES:
        return _write_source(graph, out)
    fmt = suffix.lstrip(".")
    if fmt not in RENDERED_FORMATS:
        allowed = ", ".join(f".{f}" for f in RENDERED_FORMATS + ("dot", "gv"))
        raise RenderError(f"cannot write {out}: unknown suffix {suffix or '(none)'}; use {allowed}")
    dot = find_dot()
    if dot is None:
        written = _write_source(graph, out.with_suffix(".dot"))
        print(
            f"mcaframe: 'dot' not found, wrote {written} instead of {out}; {INSTALL_HINT}",
            file=notice or sys.stderr,
        )
        return written
    try:
        data = run_dot(graph.source, fmt, dot=dot)
    except DotFailedError as error:
        kept = _write_source(graph, out.with_suffix(".dot"))
        raise DotFailedError(f"{error}; the graph was written to {kept}") from error
    _write(out, data)
    return out


def _write(out: Path, data: bytes) -> None:
    """Write a rendered file; a path that cannot take it is one RenderError naming it."""
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(data)
    except OSError as error:
        raise RenderError(f"cannot write {out}: {error.strerror or error}") from None


def run_dot(source: str, fmt: str, *, dot: str | None = None) -> bytes:
    """Lay out DOT `source` with `dot -T<fmt>`; errors become DotNotFoundError/DotFailedError."""
    dot = dot or find_dot()
    if dot is None:
        raise DotNotFoundError()
    try:
        result = subprocess.run(
            [dot, f"-T{fmt}"], input=source.encode("utf-8"), capture_output=True, check=False
        )
    except OSError as error:  # vanished or not executable between lookup and run
        raise DotNotFoundError() from error
    if result.returncode != 0:
        message = result.stderr.decode("utf-8", "replace").strip().splitlines()
        raise DotFailedError(
            f"dot -T{fmt} failed (exit {result.returncode}): "
            + ("; ".join(message[-3:]) if message else "no message")
        )
    return result.stdout


def _write_source(graph: graphviz.Digraph, out: Path) -> Path:
    _write(out, graph.source.encode("utf-8"))
    return out
