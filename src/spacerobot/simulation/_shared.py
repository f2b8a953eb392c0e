"""Private bookkeeping that the planar and the spatial simulators share.

The plant simulators (:mod:`spacerobot.simulation.plant`, :mod:`spacerobot.spatial.simulation`)
check their vector arguments alike and freeze their results alike. Both compiled closed loops
(:mod:`spacerobot.simulation._closed_loop` and :mod:`spacerobot.spatial._closed_loop`) read the
same stop options (``SO_*`` slots), stop with the same status codes and write one flat log row
per sample; the helpers below pack the options, word the status and cut the log into series.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Collection, Mapping
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def vector(name: str, value: ArrayLike, size: int) -> Array:
    """value as a finite float64 (size,) array, else ValueError naming the argument."""
    arr = np.array(value, dtype=np.float64)
    if arr.shape != (size,):
        raise ValueError(f"{name}: expected shape ({size},), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: must be finite, got {arr}")
    return arr


def freeze(result: Any) -> None:
    """Make every array field of a (frozen) dataclass ``result`` read-only."""
    for field in dataclasses.fields(result):
        value = getattr(result, field.name)
        if isinstance(value, np.ndarray):
            value.setflags(write=False)


def stop_options(cl: ModuleType, s: Any) -> Array:
    """The ``SO_*`` vector of compiled loop ``cl`` for scenario ``s`` (dt, limits, thresholds)."""
    so = np.zeros(cl.SO_SIZE)
    so[cl.SO_DT] = s.dt
    so[cl.SO_TAU_LIMIT] = np.inf if s.torque_limit is None else s.torque_limit
    so[cl.SO_LIMIT_ABORT] = 1.0 if s.torque_limit_mode == "abort" else 0.0
    so[cl.SO_SING] = s.singularity_threshold
    so[cl.SO_DIV_Z1] = s.divergence_limit
    so[cl.SO_DIV_STATE] = 1e8
    return so


def stop_messages(*, singularity: str, diverged: str) -> dict[str, str]:
    """Message templates by status; the loops word a singularity and a divergence their way."""
    return {
        "success": "finished at t = {t:.3f} s",
        "singularity": singularity,
        "nan": "stopped at t = {t:.3f} s: the state became NaN or infinite",
        "diverged": diverged,
        "torque_limit": "stopped at t = {t:.3f} s: a joint torque exceeded the limit {lim:g} N m",
    }


def stop_message(templates: Mapping[str, str], status: str, s: Any, k: int) -> str:
    """The one-line message for ``status`` after ``k`` steps of scenario ``s``."""
    return templates[status].format(
        t=k * s.dt, thr=s.singularity_threshold, div=s.divergence_limit, lim=s.torque_limit or 0.0
    )


def unpack_log(
    log: Array,
    spans: Mapping[str, tuple[int, int]],
    scalars: Collection[str],
    shapes: Mapping[str, tuple[int, ...]] | None = None,
) -> dict[str, Array]:
    """Copies of the log's column groups by name: (T,) for ``scalars``, ``(T, *shapes[name])``
    for the reshaped ones, (T, width) for the others."""
    shapes = {} if shapes is None else shapes
    data: dict[str, Array] = {}
    for name, (o, w) in spans.items():
        block = log[:, o : o + w]
        if name in scalars:
            data[name] = block[:, 0].copy()
        elif name in shapes:
            data[name] = block.reshape(-1, *shapes[name]).copy()
        else:
            data[name] = block.copy()
    return data
