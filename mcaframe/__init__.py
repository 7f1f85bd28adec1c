"""mcaframe: MCA2-style modular controllers in Python.

Modules with four uniform port vectors are wired into groups, compiled into a plan that runs on
one buffer, scheduled by an executor, gated by coordination nets and recorded to MCAP.
"""

from importlib.metadata import PackageNotFoundError, version

from mcaframe.errors import (
    AlgebraicLoopError,
    LifecycleError,
    MCAFrameError,
    ModuleError,
    ParameterError,
    PassError,
    StructureError,
    StructureFormatError,
    TransitionError,
    VectorRebindError,
)
from mcaframe.group import Group
from mcaframe.lifecycle import Lifecycle
from mcaframe.module import CycleTime, Module
from mcaframe.parameter import Parameter
from mcaframe.plan import Partition, Plan
from mcaframe.structure import Structure

try:
    __version__ = version("mcaframe")
except PackageNotFoundError:  # a source tree on sys.path without an install
    __version__ = "0+unknown"

__all__ = [
    "AlgebraicLoopError",
    "CycleTime",
    "Group",
    "Lifecycle",
    "LifecycleError",
    "MCAFrameError",
    "Module",
    "ModuleError",
    "Parameter",
    "ParameterError",
    "Partition",
    "PassError",
    "Plan",
    "Structure",
    "StructureError",
    "TransitionError",
    "StructureFormatError",
    "VectorRebindError",
]
