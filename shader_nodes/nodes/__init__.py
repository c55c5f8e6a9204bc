"""Node functions, one module per family; importing a module registers its functions.

`load_all()` imports every family module, so the registry is complete before a graph is
checked for unsupported nodes. A module that fails to import raises: a broken family must
stop the bake, not turn its nodes into "unsupported".
"""

from __future__ import annotations

import importlib
import pkgutil

_LOADED = False


def family_modules() -> list[str]:
    """The names of this package's node-family modules (private helpers excluded)."""
    return [info.name for info in pkgutil.iter_modules(__path__)
            if not info.name.startswith("_")]


def load_all() -> None:
    """Import every node-family module (once)."""
    global _LOADED
    if _LOADED:
        return
    for name in family_modules():
        importlib.import_module(f"{__name__}.{name}")
    _LOADED = True
