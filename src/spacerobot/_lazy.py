"""Names of a package imported on first use (PEP 562), so that importing it stays cheap.

A package lists ``name -> module`` and sets ``__getattr__ = lazy(__name__, exports)``: the
first access imports the module, takes the name from it and keeps it in the package.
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
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)
        return value

    return __getattr__
