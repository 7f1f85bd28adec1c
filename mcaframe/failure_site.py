"""Where a module's exception came from in the user's code: the frame a failure report names.

A traceback through a plan cycle starts in the kernel (partition, pass checks, batches) and may
end in numpy or the standard library. The line a user wants is the last one in *their* code:
the deepest frame below the module's own method that is neither the kernel's nor an installed
library's, where the failing module's own package counts as the user's even when installed.
"""

from __future__ import annotations

import os
import sys
import sysconfig
from types import TracebackType

from mcaframe.errors import SourceLocation

_KERNEL_DIR = os.path.dirname(os.path.abspath(__file__))
# installed without -e, the module library and the groups live inside the kernel's directory
_NOT_KERNEL = tuple(os.path.join(_KERNEL_DIR, name) for name in ("modules", "groups", "nets"))


def _library_dirs() -> tuple[str, ...]:
    paths = sysconfig.get_paths()
    found = {os.path.abspath(paths[key]) for key in ("stdlib", "platstdlib", "purelib", "platlib")
             if key in paths}
    found.update(os.path.abspath(p) for p in sys.path if p.endswith("site-packages"))
    return tuple(sorted(found))


_LIBRARY_DIRS = _library_dirs()


def _under(path: str, directory: str) -> bool:
    return path == directory or path.startswith(directory.rstrip(os.sep) + os.sep)


def _own_code(module: object) -> str | None:
    """The directory of the package defining the module's class (or its file, for a plain
    module), so a user package installed into site-packages still counts as user code."""
    parts = type(module).__module__.split(".")
    top = ".".join(parts[:2] if parts[0] == "mcaframe" else parts[:1])
    loaded = sys.modules.get(top)
    if loaded is None:
        return None
    search = getattr(loaded, "__path__", None)
    if search:
        return os.path.abspath(next(iter(search)))
    file = getattr(loaded, "__file__", None)
    return os.path.abspath(file) if file else None


def _is_kernel(path: str) -> bool:
    return _under(path, _KERNEL_DIR) and not any(_under(path, d) for d in _NOT_KERNEL)


def _is_library(path: str, own: str | None) -> bool:
    if own is not None and _under(path, own):
        return False
    return path.startswith("<") or any(_under(path, d) for d in _LIBRARY_DIRS)


def user_location(exc: BaseException, module: object) -> SourceLocation | None:
    """The frame to name for `exc` raised while `module` ran; None without a traceback."""
    frames: list[tuple[str, int, str, object]] = []
    tb: TracebackType | None = exc.__traceback__
    while tb is not None:
        code = tb.tb_frame.f_code
        path = code.co_filename  # "<string>" and the like stay as they are
        frames.append((path if path.startswith("<") else os.path.abspath(path), tb.tb_lineno,
                       code.co_name, tb.tb_frame.f_locals.get("self")))
        tb = tb.tb_next
    if not frames:
        return None
    # from the module's own method down (the kernel's wrappers may hold `self` too)
    start = next((k for k, (path, _, _, owner) in enumerate(frames)
                  if owner is module and not _is_kernel(path)), 0)
    below = frames[start:]
    own = _own_code(module)
    outside = [f for f in below if not _is_kernel(f[0])]
    user = [f for f in outside if not _is_library(f[0], own)]
    path, line, function, _ = (user or outside or below)[-1]
    return SourceLocation(path, line, function)
