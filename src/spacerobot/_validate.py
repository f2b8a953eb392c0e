"""Private helpers of the public dataclasses: argument checks and time vectors.

:mod:`spacerobot.references` and :mod:`spacerobot.disturbances` are frozen dataclasses of
numbers, evaluated on a vector of times; these functions check their fields (each message
names the field) and their times, and hand results back in the caller's shape. The
controllers, the scenario and the robots check their numbers here too: :func:`number` (and
:func:`integer`) is the one place that decides what a number is, any real number but a boolean.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from numbers import Integral, Real
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot._errors import shown  # the one helper that shows a value (also as check.shown)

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


def set_field(obj: object, field: str, value: Any) -> None:
    """Set a field of a frozen dataclass (from ``__post_init__`` or ``__init__``)."""
    object.__setattr__(obj, field, value)


def _scalar(value: Any) -> Any:
    """A 0-d numpy array as its scalar (``np.array(3.0)`` is the number 3.0); else ``value``."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value[()]
    return value


def is_real(value: Any) -> bool:
    """Whether ``value`` is a real number: any :class:`numbers.Real` (Python's int and float,
    numpy's integers and floats, fractions) or a 0-d array of one, but not a boolean."""
    value = _scalar(value)
    return isinstance(value, Real) and not isinstance(value, bool | np.bool_)


def number(field: str, value: Any, *, refuse_nan: bool = False) -> float:
    """A real number as a float; with ``refuse_nan``, a NaN is refused as 'must not be NaN'.

    Any real number is taken (:func:`is_real`: ``np.int64(3)``, ``np.float32(0.5)``,
    ``Fraction(1, 3)``); a boolean is not a number (``True`` is refused, not read as 1.0), nor
    is None or a string of digits. This is the one place that decides what a number is.
    """
    if not is_real(value):
        raise ValueError(f"{field}: expected a number, got {shown(value)}")
    try:
        x = float(_scalar(value))
    except OverflowError:  # an int or fraction beyond the floats
        raise ValueError(f"{field}: must be finite, got {shown(value)}") from None
    if refuse_nan and math.isnan(x):
        raise ValueError(f"{field}: must not be NaN")
    return x


def integer(field: str, value: Any, *, minimum: int | None = None) -> int:
    """An integer as an int: any :class:`numbers.Integral` (numpy's too) or a 0-d integer
    array; a boolean, a float (``2.0``) and a string are refused, naming ``field``."""
    value = _scalar(value)
    if isinstance(value, bool | np.bool_) or not isinstance(value, Integral):
        raise ValueError(f"{field}: expected an integer, got {shown(value)}")
    i = int(value)
    if minimum is not None and i < minimum:
        raise ValueError(f"{field}: must be at least {minimum}, got {i}")
    return i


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
        raise ValueError(f"{field}: expected {words} numbers, got {shown(value)}") from None
    if len(items) != count:
        raise ValueError(f"{field}: expected {words} numbers, got {len(items)}")
    return tuple(finite(field, v) for v in items)


def index(field: str, value: Any) -> int:
    """A non-negative integer, naming ``field``: an integer of any type (:func:`integer`), or
    a float of whole value (``1.0``; ``1.5`` and booleans are refused)."""
    value = _scalar(value)
    if isinstance(value, float | np.floating) and value.is_integer():
        value = int(value)
    if isinstance(value, bool | np.bool_) or not isinstance(value, Integral):
        raise ValueError(f"{field}: expected a non-negative integer, got {shown(value)}")
    if value < 0:
        raise ValueError(f"{field}: expected a non-negative integer, got {shown(value)}")
    return int(value)


#: How far R R^T of a rotation may be from the identity (entry by entry): 7 digits written.
ROTATION_TOLERANCE = 1e-6


def rotation(field: str, R: tuple[float, ...]) -> None:
    """Refuse 9 numbers (row-major) that are no rotation: rows not orthonormal to
    :data:`ROTATION_TOLERANCE`, or a reflection (det -1); messages name ``field``."""
    rows = (R[0:3], R[3:6], R[6:9])
    worst = max(
        abs(sum(a * b for a, b in zip(rows[i], rows[j], strict=True)) - (i == j))
        for i in range(3)
        for j in range(3)
    )
    if not worst <= ROTATION_TOLERANCE:
        raise ValueError(
            f"{field}: not a rotation: its rows are not orthonormal (R R^T differs from I by "
            f"{worst:.3g} > {ROTATION_TOLERANCE:g}); give a rotation matrix, row-major, to 7 "
            "digits or more"
        )
    (a, b, c), (d, e, f), (g, h, i) = rows
    if a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) < 0:
        raise ValueError(f"{field}: a reflection (det -1), not a rotation; flip one row's sign")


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
