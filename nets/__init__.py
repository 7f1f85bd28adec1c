"""Coordination nets shipped with mcaframe, loadable by name: ``load_net("table2")``.

A net named N is the PNML file ``N.pnml`` in this package (the data other tools can open) or,
without one, the ``build()`` function of the module ``N.py`` (nets generated in Python).
Adding a net means adding a file; nothing here lists them.
"""

from __future__ import annotations

import importlib
import pkgutil
from importlib import resources

from mcaframe.petri import Net
from mcaframe.petri.errors import PetriError
from mcaframe.petri.pnml import read_pnml


def available_nets() -> list[str]:
    """Names ``load_net`` accepts, sorted."""
    names = {entry.name[:-5] for entry in resources.files(__name__).iterdir()
             if entry.name.endswith(".pnml")}
    for info in pkgutil.iter_modules(__path__):
        if not info.name.startswith("_"):
            module = importlib.import_module(f"{__name__}.{info.name}")
            if callable(getattr(module, "build", None)):
                names.add(info.name)
    return sorted(names)


def load_net(name: str) -> Net:
    """The shipped net called ``name`` (PNML file first, else the module's ``build()``)."""
    pnml = resources.files(__name__) / f"{name}.pnml"
    if pnml.is_file():
        return read_pnml(pnml.read_bytes(), source=f"mcaframe.nets/{name}.pnml")
    if name.isidentifier() and not name.startswith("_"):
        try:
            module = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as error:
            if error.name != f"{__name__}.{name}":
                raise
        else:
            if callable(getattr(module, "build", None)):
                return module.build()
    raise PetriError(f"no net named '{name}' (available: {', '.join(available_nets())})")
