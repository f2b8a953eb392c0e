"""Private argument handling that every dynamics and plant function shares.

Public functions accept states of one robot, ``(d,)``, or of a batch, ``(N, d)``, in any real
dtype and byte order; the compiled kernels want C-contiguous native float64. These helpers
convert, check shapes, and refuse what is not a real number (None, booleans, complex numbers,
objects) with a message naming the argument, instead of reading it as zeros or dropping an
imaginary part.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot._errors import shown

Array = NDArray[np.float64]

#: Smallest norm of a base quaternion that is renormalised rather than refused as zero.
MIN_QUATERNION_NORM = 1e-9

__all__ = ["as_real", "as_states", "freeze", "out", "rows"]


def as_real(name: str, value: ArrayLike) -> Array:
    """``value`` as a C-contiguous native float64 array.

    Raises
    ------
    ValueError
        For None, booleans, complex numbers and anything else that is not a real number, naming
        ``name``.
    """
    if value is None:
        raise ValueError(f"{name}: expected real numbers, got None")
    arr = np.asarray(value)
    if arr.dtype.kind == "O":  # mixed entries: each must be a real number (None is not 0 or NaN)
        bad = [x for x in arr.ravel() if x is None or isinstance(x, bool | np.bool_ | complex)]
        if bad:
            raise ValueError(f"{name}: expected real numbers, got {shown(bad[0])}")
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"{name}: expected real numbers, got {shown(value)}") from None
    elif arr.dtype.kind not in "fiu":
        what = {"b": "booleans", "c": "complex numbers"}.get(arr.dtype.kind, str(arr.dtype))
        raise ValueError(f"{name}: expected real numbers, got {what}")
    return np.ascontiguousarray(arr, dtype=np.float64)


def as_states(q: ArrayLike, d: int, name: str = "q") -> tuple[Array, bool]:
    """q as a C-contiguous (N, d) array, and whether the caller gave a single state (d,)."""
    arr = as_real(name, q)
    if arr.shape[-1:] != (d,) or arr.ndim not in (1, 2):
        raise ValueError(
            f"{name}: expected shape ({d},) or (N, {d}) for this robot, got {arr.shape}"
        )
    single = arr.ndim == 1
    return (arr.reshape(1, d) if single else arr), single


def rows(name: str, x: ArrayLike, n_rows: int, width: int) -> Array:
    """x broadcast to a C-contiguous (n_rows, width) array.

    Accepted: ``(width,)``, ``(1, width)`` and ``(n_rows, width)``, and a scalar when
    ``width == 1``; anything else raises a ValueError naming the argument.
    """
    arr = as_real(name, x)
    if arr.shape == (n_rows, width):
        return arr
    if arr.shape == (width,) and n_rows == 1:
        return arr.reshape(1, width)
    if arr.ndim > 2 or (arr.ndim > 0 and arr.shape[-1] != width) or (arr.ndim == 0 and width != 1):
        raise ValueError(f"{name}: expected shape ({width},) or (N, {width}), got {arr.shape}")
    if arr.ndim == 2 and arr.shape[0] != 1:
        raise ValueError(
            f"{name}: expected shape ({width},) or ({n_rows}, {width}), got {arr.shape}"
        )
    return np.broadcast_to(arr, (n_rows, width)).copy()  # a writable array, as the others


def out(arr: Array, single: bool) -> Array:
    """The first row for a single-state call, else the batch."""
    return arr[0] if single else arr


def freeze(result: Any) -> None:
    """Make every array field of a (frozen) dataclass ``result`` read-only."""
    for field in dataclasses.fields(result):
        value = getattr(result, field.name)
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
