"""Private helpers that the time-function modules share: argument checks and time vectors.

:mod:`spacerobot.references` and :mod:`spacerobot.disturbances` are frozen dataclasses of
numbers, evaluated on a vector of times; these functions check their fields (each message
names the field) and their times, and hand results back in the caller's shape.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def times(t: ArrayLike) -> tuple[Array, bool]:
    """t as a finite float64 vector (T,), and whether the caller gave a scalar."""
    arr = np.asarray(t, dtype=np.float64)
    if arr.ndim > 1:
        raise ValueError(f"t: expected a scalar or shape (T,), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("t: times must be finite")
    return arr.reshape(-1), arr.ndim == 0


def result(out: Array, scalar: bool) -> Array:
    """``out`` (T, ...) as given, or its only row for a scalar time."""
    return out[0] if scalar else out


#: The most characters of a value that an error message shows.
SHOWN_CHARACTERS = 200


def shown(value: Any, limit: int = SHOWN_CHARACTERS) -> str:
    """``repr(value)`` for an error message, cut to ``limit`` characters (with "...")."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def set_field(obj: object, field: str, value: Any) -> None:
    """Set a field of a frozen dataclass (from ``__post_init__`` or ``__init__``)."""
    object.__setattr__(obj, field, value)


def number(field: str, value: Any, *, refuse_nan: bool = False) -> float:
    """``float(value)``; with ``refuse_nan``, a NaN is refused as 'must not be NaN'.

    A boolean is not a number (``True`` is refused, not read as 1.0), nor is None.
    """
    if isinstance(value, bool | np.bool_) or value is None:
        raise ValueError(f"{field}: expected a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{field}: expected a number, got {value!r}") from None
    if refuse_nan and math.isnan(x):
        raise ValueError(f"{field}: must not be NaN")
    return x


def finite(field: str, value: Any, *, refuse_nan: bool = False) -> float:
    """A finite float; ``refuse_nan`` as for :func:`number` (else NaN is 'must be finite')."""
    x = number(field, value, refuse_nan=refuse_nan)
    if not math.isfinite(x):
        raise ValueError(f"{field}: must be finite, got {x}")
    return x


def positive(field: str, value: Any, *, refuse_nan: bool = False) -> float:
    """A finite float > 0; ``refuse_nan`` as for :func:`number`."""
    x = finite(field, value, refuse_nan=refuse_nan)
    if x <= 0:
        raise ValueError(f"{field}: must be positive, got {x}")
    return x


def numbers(field: str, value: Any, count: int) -> tuple[float, ...]:
    """Exactly ``count`` finite numbers (booleans and None refused), naming ``field``."""
    words = {2: "two", 3: "3"}.get(count, str(count))
    try:
        items = list(value)
    except TypeError:
        raise ValueError(f"{field}: expected {words} numbers, got {value!r}") from None
    if len(items) != count:
        raise ValueError(f"{field}: expected {words} numbers, got {len(items)}")
    return tuple(finite(field, v) for v in items)


def index(field: str, value: Any) -> int:
    """A non-negative integer (a boolean or a float such as 1.5 is refused), naming ``field``."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ValueError(f"{field}: expected a non-negative integer, got {value!r}")
    if value < 0:
        raise ValueError(f"{field}: expected a non-negative integer, got {value!r}")
    return int(value)


def called(kind: str, fn: Callable[[float], ArrayLike], t: float, shape: tuple[int, ...]) -> Array:
    """``fn(t)`` as float64, checked to have ``shape`` and finite values (messages name kind)."""
    value = np.asarray(fn(t), dtype=np.float64)
    if value.shape != shape:
        raise ValueError(f"{kind}: fn({t}) returned shape {value.shape}, expected {shape}")
    if not np.all(np.isfinite(value)):
        raise ValueError(f"{kind}: fn({t}) returned a non-finite value {value.tolist()}")
    return value


def plain(obj: Any) -> dict[str, Any]:
    """A registered dataclass's fields as plain numbers and lists, with ``'type'`` first.

    Tuples, nested ones included, become lists.
    """
    return {"type": obj.name, **{k: _listify(v) for k, v in dataclasses.asdict(obj).items()}}


def _listify(v: Any) -> Any:
    return [_listify(x) for x in v] if isinstance(v, tuple | list) else v
