"""Lazy exports of a subpackage: a name is imported from its module on first use.

Subpackages whose modules pull heavy dependencies (OMPL, MuJoCo batches) export their public names
this way, so ``import graspbench.planning`` stays cheap and a name's module loads only when used.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_getattr(package: str, table: Mapping[str, str], namespace: dict[str, Any]) -> Callable[[str], Any]:
    """A module-level ``__getattr__`` serving ``table`` (public name -> module within ``package``).

    Args:
        package: The subpackage's ``__name__``.
        table: Public name -> the module (relative to ``package``) that defines it.
        namespace: The subpackage's ``globals()``; a loaded name is cached there.
    """

    def __getattr__(name: str) -> Any:
        module = table.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        namespace[name] = value
        return value

    return __getattr__
