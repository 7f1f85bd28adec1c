"""Checked cyclic methods: verify that a module writes each output in its declared pass.

Sharing an output with its consumers (`sharing.share_inputs`) relies on `output_passes`;
`compile(check_passes=True)` runs every method through `checked_method`, which compares the
outputs the method must not write before and after the call. It costs a copy per vector per
call, so it is for tests and commissioning, not for the real-time loop.
"""

from __future__ import annotations

import types
from collections.abc import Callable

import numpy as np

from mcaframe.errors import PassError, StructureError
from mcaframe.module import Module

PASSES = ("sense", "control")
OUTPUTS = ("so", "co")


def output_pass(module: Module, vector: str) -> str:
    """The method that writes `vector` ("so" or "co"): declared, else MCA2's convention."""
    return module.output_passes.get(vector, _default(vector))


def check_declaration(module: Module) -> None:
    """Refuse an `output_passes` that names an unknown vector or pass."""
    declared = module.output_passes
    for vector, phase in declared.items():
        if vector not in OUTPUTS or phase not in PASSES:
            raise StructureError(
                f"{module.path}: {type(module).__name__}.output_passes has {vector!r}: "
                f"{phase!r}; keys are 'so' and 'co', values 'sense' or 'control'")


def checked_method(module: Module, phase: str, method: Callable[[], None]) -> Callable[[], None]:
    """`method` wrapped so that writing an output declared for the other pass raises PassError.

    The wrapper is bound to the module and named after the pass, so failure handling
    attributes an error to the module exactly as for the unwrapped method."""
    guarded = [v for v in OUTPUTS if output_pass(module, v) != phase]

    def run(self: Module) -> None:
        before = [getattr(self, v).copy() for v in guarded]
        method()
        for vector, old in zip(guarded, before, strict=True):
            new = getattr(self, vector)
            changed = np.flatnonzero(~((old == new) | (np.isnan(old) & np.isnan(new))))
            if changed.size:
                names = [self.element_names(vector)[k] for k in changed[:6]]
                raise PassError(
                    f"{self.path}: {phase}() wrote {vector} element(s) {', '.join(names)}, "
                    f"but output_passes declares {vector} for "
                    f"{output_pass(self, vector)}(); declare "
                    f"output_passes = {{..., {vector!r}: {phase!r}}} if that is intended")

    run.__name__ = run.__qualname__ = phase
    run.__code__ = run.__code__.replace(co_name=phase)
    return types.MethodType(run, module)


def _default(vector: str) -> str:
    return "sense" if vector == "so" else "control"


def checked_batch(batch, run: Callable[[], None]) -> Callable[[], None]:
    """A batch's call checked like `checked_method`, for all of its members at once."""
    phase = batch.phase
    first = batch.modules[0]
    guarded = [v for v in OUTPUTS if output_pass(first, v) != phase]
    views = {v: getattr(batch, v) for v in guarded}

    def checked() -> None:
        before = {v: view.copy() for v, view in views.items()}
        run()
        for vector, view in views.items():
            old = before[vector]
            changed = ~((old == view) | (np.isnan(old) & np.isnan(view)))
            rows, columns = np.nonzero(changed)
            if rows.size:
                module = batch.modules[int(rows[0])]
                name = module.element_names(vector)[int(columns[0])]
                error = PassError(
                    f"{module.path}: the batched {phase}() of {type(module).__name__} wrote "
                    f"{vector} element {name}, but output_passes declares {vector} for "
                    f"{output_pass(module, vector)}()")
                error.batch_row = int(rows[0])  # only that member fails (see Partition)
                raise error

    return checked
