"""The project's exception types: every error a user can cause is one of these."""


class MCAFrameError(Exception):
    """Base of every error mcaframe raises on purpose."""


class StructureError(MCAFrameError):
    """A group, edge or export is wired wrongly; raised at build/compile time."""


class AlgebraicLoopError(StructureError):
    """Elements feed back into themselves within one pass without a delay edge."""


class PassError(MCAFrameError):
    """A module wrote an output vector in a method its `output_passes` does not name for it."""


class ParameterError(MCAFrameError):
    """A parameter value is refused (wrong type, out of range, unknown name)."""


class ModuleError(MCAFrameError):
    """A module raised inside sense()/control(); carries its full path and the cycle."""

    def __init__(self, path: str, phase: str, cycle: int, cause: BaseException):
        self.path = path
        self.phase = phase
        self.cycle = cycle
        self.cause = cause
        hint = ""
        if isinstance(cause, ValueError) and "read-only" in str(cause):
            hint = (" (an input driven by an edge is read-only to its module: it may be the "
                    "producer's output itself; compute into a local array or an output)")
        super().__init__(
            f"module '{path}' failed in {phase}() at cycle {cycle}: "
            f"{type(cause).__name__}: {cause}{hint}"
        )


class TargetError(MCAFrameError):
    """A command-line TARGET could not be resolved to a group."""
