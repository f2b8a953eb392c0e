"""Private bookkeeping that the planar and the spatial engines share.

Both compiled closed loops (:mod:`spacerobot.planar._loop`, :mod:`spacerobot.spatial._loop`)
read the same stop options (``SO_*`` slots, defined here), stop with the same status codes and
write one flat log row per sample; the helpers below pack the options, word the status and cut
the log into series. The plant simulators check their vector arguments alike.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Collection, Iterator, Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

# simulation options ``so``, the same slots in both compiled loops
SO_DT, SO_TAU_LIMIT, SO_LIMIT_ABORT, SO_SING, SO_DIV_Z1, SO_DIV_STATE = range(6)
SO_SIZE = 6
#: A state entry above this magnitude means the run diverged.
DIVERGED_STATE = 1e8

STATUS = ("success", "singularity", "nan", "diverged", "torque_limit", "controller_error")
ST_OK, ST_SING, ST_NAN, ST_DIV, ST_LIMIT, ST_CONTROLLER = range(6)


@contextlib.contextmanager
def quiet_first_class_functions() -> Iterator[None]:
    """Compile kernels that take a compiled user function (numba's first-class functions)
    without numba's warning that the feature is experimental."""
    from numba.core.errors import NumbaExperimentalFeatureWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
        yield


def cached(dispatcher: Any) -> bool:
    """Whether numba's disk cache holds a compiled version of ``dispatcher`` (a kernel
    compiled with ``cache=True``) for its current source; True where that cannot be told."""
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except Exception:  # numba's private layout changed: assume it is there (no notice)
        return True


#: The loops a first run may compile, in words after the engine's name.
_LOOP_WORDS = {
    "continuous": "closed loop",
    "sampled": "sampled-data loop",
    "python": "plant for Python controllers",
}


def compile_notice(
    scenario: Any, engine: str, kernels: Mapping[str, Any], seconds: Mapping[str, float]
) -> str | None:
    """The line said before an engine's first run of the scenario compiles its loop (once per
    machine), or None where numba's cache holds it already.

    ``kernels`` and ``seconds`` map each loop, "continuous", "sampled" (a sampling, or a
    compiled user controller) and "python" (a Python controller), to the kernel that run
    compiles first and about how long that takes on a 2-core machine.
    """
    from spacerobot.control.user import CompiledController, PythonController

    c = scenario.controller
    if isinstance(c, PythonController):
        what = "python"
    elif scenario.sampling is not None or isinstance(c, CompiledController):
        what = "sampled"
    else:
        what = "continuous"
    if cached(kernels[what]):
        return None
    return (
        f"compiling the {engine} engine's {_LOOP_WORDS[what]} (once for this machine and "
        f"version of spacerobot: about {seconds[what]:.0f} s on a 2-core machine; later runs "
        "load it from numba's cache)"
    )


def vector(name: str, value: ArrayLike, size: int) -> Array:
    """value as a finite float64 (size,) array, else ValueError naming the argument."""
    from spacerobot._arrays import as_real

    arr = as_real(name, value).copy()
    if arr.shape != (size,):
        raise ValueError(f"{name}: expected shape ({size},), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: must be finite, got {arr}")
    return arr


def stage_tables(
    s: Any, rows: int | None = None, cache: dict[Any, Any] | None = None
) -> tuple[Array, Array, Array, Array]:
    """The time-only signals of scenario ``s`` on the RK4 stage grid ``t_j = j dt / 2``:
    the reference (T, 4, dim), the disturbance (T, n) and the actuator-fault effectiveness and
    bias (T, n), for the ``rows`` first stage times (default all ``2 n_steps + 1``).

    ``cache``, optional: tables shared by the scenarios of a batch. A reference, disturbance
    or set of faults equal, field for field and bit for bit, to one already tabulated on the
    same grid reuses that table (the same read-only array) instead of evaluating it again;
    sources that hold anything but numbers, strings and tuples of them are never shared.

    Raises
    ------
    ValueError
        If a disturbance returns a table of the wrong shape.
    """
    from spacerobot.disturbances import fault_tables

    n = s.robot.n_joints
    T = 2 * s.n_steps + 1 if rows is None else rows
    grid = (float(s.dt).hex(), T, n)

    def tj() -> Array:
        return np.arange(T) * (0.5 * s.dt)

    def reference() -> Array:
        return np.ascontiguousarray(s.reference.evaluate(tj()), dtype=np.float64)

    def disturbance() -> Array:
        if s.disturbance is None:
            return np.zeros((T, n))
        taud = np.ascontiguousarray(s.disturbance.evaluate(tj(), n), dtype=np.float64)
        if taud.shape != (T, n):
            raise ValueError(f"disturbance: evaluate returned shape {taud.shape}")
        return taud

    def faults() -> tuple[Array, Array]:
        eff, bias = fault_tables(s.faults, tj(), n)
        return np.ascontiguousarray(eff), np.ascontiguousarray(bias)

    ref = _cached(cache, ("ref", table_key(s.reference), grid), reference)
    taud = _cached(cache, ("taud", table_key(s.disturbance), grid), disturbance)
    eff, bias = _cached(cache, ("faults", table_key(s.faults), grid), faults)
    return ref, taud, eff, bias


def _cached(cache: dict[Any, Any] | None, key: tuple[Any, ...], make: Any) -> Any:
    """``cache[key]``, made once by ``make()`` with its arrays read-only; without a cache or
    for a key that holds None (a source that is not shared), ``make()``."""
    if cache is None or any(part is None for part in key):
        return make()
    if key not in cache:
        value = make()
        for a in value if isinstance(value, tuple) else (value,):
            a.setflags(write=False)
        cache[key] = value
    return cache[key]


def table_key(obj: Any) -> Any:
    """A hashable key of a time-table source ``obj`` (a reference, a disturbance, a tuple of
    faults): its type and fields, floats as exact hex strings (so that -0.0 and 0.0, and NaNs
    of different payloads, differ). None where a field is anything else (an array, a function,
    an object of another kind): such a source is never shared."""
    import dataclasses

    if obj is None or isinstance(obj, bool | int | str):
        return ("v", type(obj).__name__, obj)
    if isinstance(obj, float):
        return ("f", obj.hex())
    if isinstance(obj, tuple):
        items = tuple(table_key(v) for v in obj)
        return None if any(v is None for v in items) else ("t", items)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        fields = tuple(table_key(getattr(obj, f.name)) for f in dataclasses.fields(obj))
        if any(v is None for v in fields):
            return None
        return (type(obj).__module__, type(obj).__qualname__, fields)
    return None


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
        "controller_error": "stopped at t = {t:.3f} s: the controller failed: {why}",
    }


def stop_message(templates: Mapping[str, str], status: str, s: Any, k: int, why: str = "") -> str:
    """The one-line message for ``status`` after ``k`` steps of scenario ``s`` (``why``: what
    a failed controller said)."""
    return templates[status].format(
        t=k * s.dt, thr=s.singularity_threshold, div=s.divergence_limit,
        lim=s.torque_limit or 0.0, why=why,
    )  # fmt: skip


#: Groups a sampled run logs after the others: the torque applied (the command of ``delay``
#: ago), and the measured state the controller saw at its last update.
SAMPLED_GROUPS = ("tau_applied", "q_measured", "qd_measured")


def sampled_layout(
    spans: Mapping[str, tuple[int, int]], width: int, n: int, nq: int, nv: int
) -> tuple[NDArray[np.int64], dict[str, tuple[int, int]], int]:
    """The offsets of :data:`SAMPLED_GROUPS` (n, nq and nv columns) past a log row of
    ``width`` columns, the spans with them, and the wider row's width."""
    out = dict(spans)
    offsets = np.zeros(len(SAMPLED_GROUPS), dtype=np.int64)
    for i, (name, w) in enumerate(zip(SAMPLED_GROUPS, (n, nq, nv), strict=True)):
        offsets[i] = width
        out[name] = (width, w)
        width += w
    return offsets, out, width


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
