"""Private bookkeeping that the planar and the spatial engines share.

Both compiled closed loops (:mod:`spacerobot.planar._loop`, :mod:`spacerobot.spatial._loop`)
read the same stop options (``SO_*`` slots, defined here), stop with the same status codes and
write one flat log row per sample; the helpers below pack the options, word the status and cut
the log into series. The plant simulators check their vector arguments alike.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

# simulation options ``so``, the same slots in both compiled loops
SO_DT, SO_TAU_LIMIT, SO_LIMIT_ABORT, SO_SING, SO_DIV_Z1, SO_DIV_STATE = range(6)
SO_SIZE = 6
#: A state entry above this magnitude means the run diverged.
DIVERGED_STATE = 1e8

STATUS = ("success", "singularity", "nan", "diverged", "torque_limit")
ST_OK, ST_SING, ST_NAN, ST_DIV, ST_LIMIT = range(5)


def vector(name: str, value: ArrayLike, size: int) -> Array:
    """value as a finite float64 (size,) array, else ValueError naming the argument."""
    from spacerobot._arrays import as_real

    arr = as_real(name, value).copy()
    if arr.shape != (size,):
        raise ValueError(f"{name}: expected shape ({size},), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: must be finite, got {arr}")
    return arr


def stage_tables(s: Any, rows: int | None = None) -> tuple[Array, Array, Array, Array]:
    """The time-only signals of scenario ``s`` on the RK4 stage grid ``t_j = j dt / 2``:
    the reference (T, 4, dim), the disturbance (T, n) and the actuator-fault effectiveness and
    bias (T, n), for the ``rows`` first stage times (default all ``2 n_steps + 1``).

    Raises
    ------
    ValueError
        If a disturbance returns a table of the wrong shape.
    """
    from spacerobot.disturbances import fault_tables

    n = s.robot.n_joints
    tj = np.arange(2 * s.n_steps + 1 if rows is None else rows) * (0.5 * s.dt)
    ref = np.ascontiguousarray(s.reference.evaluate(tj), dtype=np.float64)
    if s.disturbance is None:
        taud = np.zeros((tj.size, n))
    else:
        taud = np.ascontiguousarray(s.disturbance.evaluate(tj, n), dtype=np.float64)
        if taud.shape != (tj.size, n):
            raise ValueError(f"disturbance: evaluate returned shape {taud.shape}")
    eff, bias = fault_tables(s.faults, tj, n)
    return ref, taud, np.ascontiguousarray(eff), np.ascontiguousarray(bias)


def stop_options(s: Any) -> Array:
    """The ``SO_*`` vector of scenario ``s`` (dt, limits, thresholds)."""
    so = np.zeros(SO_SIZE)
    so[SO_DT] = s.dt
    so[SO_TAU_LIMIT] = np.inf if s.torque_limit is None else s.torque_limit
    so[SO_LIMIT_ABORT] = 1.0 if s.torque_limit_mode == "abort" else 0.0
    so[SO_SING] = s.singularity_threshold
    so[SO_DIV_Z1] = s.divergence_limit
    so[SO_DIV_STATE] = DIVERGED_STATE
    return so


def stop_messages(*, singularity: str, diverged: str) -> dict[str, str]:
    """Message templates by status; the engines word a singularity and a divergence their way."""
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
