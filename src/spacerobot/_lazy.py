"""Names of a package imported on first use (PEP 562), so that importing it stays cheap.

A package lists ``name -> module`` (or ``name -> "module:attribute"`` where the package's name
differs from the module's; a submodule listed under its own name is the module itself) and sets ``__getattr__ = lazy(__name__, exports)``: the first access
imports the module, takes the name from it and keeps it in the package.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any

from spacerobot._errors import shown

__all__ = ["lazy"]


def lazy(package: str, exports: Mapping[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``package`` that imports ``exports[name]`` on first use."""

    def __getattr__(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {shown(package)} has no attribute {shown(name)}")
        path, _, attribute = module.partition(":")
        found = importlib.import_module(path)
        # a submodule exported under its own name is the module itself
        own = not attribute and path.rpartition(".")[2] == name
        value = found if own else getattr(found, attribute or name)
        setattr(sys.modules[package], name, value)
        return value

    return __getattr__
