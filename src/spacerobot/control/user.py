"""Controllers written by the user: :class:`PythonController` (any Python code, called once per
control period) and :func:`compiled_controller` (a function compiled by numba, called inside
the compiled loop).

Both run in the same loop as the built-in controllers, with the scenario's reference, metrics,
sampling (period, delay, noise, quantisation), studies and CLI.

A Python controller
-------------------
Any object with ``step(m) -> tau`` (and optionally ``reset(scenario)``, called once before each
run), or a plain function ``f(m) -> tau``, wrapped as ``PythonController(obj_or_fn, name=...)``.
``m`` is a :class:`~spacerobot.simulation.sampling.Measurement` (``t``, ``q``, ``qd``, ``x``,
``xd``, ``x_d``, ``xd_d``, ``xdd_d``, ``robot``); ``tau`` the joint torques, shape (n,). It runs
at the scenario's sampling period (10 ms when ``sampling`` is None); the plant between two
calls stays compiled. A torque of the wrong shape or with a non-finite value, or an exception
raised by the code, stops the run with status ``"controller_error"`` and a message naming
the shape, or the exception and the line of the user's code that raised it.

A compiled controller
---------------------
``compiled_controller(fn, params=..., n_states=...)`` compiles ``fn`` (plain Python in
numba's subset; an ``@njit`` function is taken by its Python source) as a C callback of the
signature

``fn(t, q, qd, x, xd, ref, J, M, c, params, state, tau) -> None``

with ``t`` the time (s); ``q``, ``qd`` the measured generalized coordinates and velocities
(float64, 1-D); ``x``, ``xd`` the tool position and velocity (m,); ``ref`` (3, m) the rows
``x_d``, ``xd_d``, ``xdd_d``; ``J`` (m, n) the nominal task Jacobian at zero momentum (J0, the
generalized Jacobian), ``M`` (n, n) and ``c`` (n,) the nominal reduced model (H*, c*);
``params`` (p,) the parameters; ``state`` (s,) the controller's own states, kept from one
update to the next (sampled runs only); ``tau`` (n,) the output, zero on entry. All arrays are
C-contiguous float64. It runs at every update of a sampled scenario, or at every RK4 stage of
a continuous one. Example (a joint-space PD toward ``q_home``, the example file
``examples/controllers/joint_pd_compiled.py``)::

    import spacerobot as sr

    def joint_pd(t, q, qd, x, xd, ref, J, M, c, params, state, tau):
        kp, kd = params[0], params[1]
        n = tau.shape[0]
        nb = q.shape[0] - n            # base coordinates (3 planar, 7 spatial)
        nv = qd.shape[0] - n
        for i in range(n):
            tau[i] = -kp * (q[nb + i] - params[2 + i]) - kd * qd[nv + i]

    controller = sr.compiled_controller(joint_pd, params=[50.0, 10.0, 0.8, 2.0])

References
----------
Design notes (``docs/design.md``), section 2.9 (sampled-data control).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.util
import inspect
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from spacerobot import _validate
from spacerobot.control.controllers import Controller

__all__ = [
    "CompiledController",
    "PythonController",
    "compiled_controller",
    "describe",
    "load_python_controller",
    "signature",
]


def signature() -> Any:
    """The numba signature of a compiled controller's function (both engines): ``void(float64
    t, q, qd, x, xd (1-D), ref, J, M (2-D), c, params, state, tau (1-D))``, C-contiguous."""
    from numba import types

    v, m = types.float64[::1], types.float64[:, ::1]
    return types.void(types.float64, v, v, v, v, m, m, m, v, v, v, v)


@dataclasses.dataclass(frozen=True, eq=False)
class PythonController(Controller):
    """A controller written in Python, called once per control period.

    Parameters
    ----------
    law : object or callable
        An object with ``step(m) -> tau`` (and optionally ``reset(scenario)``), or a function
        ``f(m) -> tau`` of a :class:`~spacerobot.simulation.sampling.Measurement`.
    name : str, optional
        A label for reports (default "python").
    source : str, optional
        The file it was loaded from (a scenario file's ``[controller] file``), absolute.

    The same object serves every run it is given to: ``reset(scenario)`` is called before
    each, and runs of it are made one after the other.
    """

    law: Any
    # an instance's label, not the class's registry key (keyword-only: after ``law``)
    name: str = dataclasses.field(default="python", kw_only=True)  # type: ignore[misc]
    source: str | None = dataclasses.field(default=None, kw_only=True)
    kind: ClassVar[str] = "python"

    def __post_init__(self) -> None:
        step = getattr(self.law, "step", None)
        if not callable(step) and not callable(self.law):
            raise ValueError(
                "controller: a PythonController needs an object with step(m) -> tau or a "
                f"function f(m) -> tau, got {_validate.shown(self.law)}"
            )
        if not isinstance(self.name, str):
            raise ValueError(
                f"controller.name: expected a string, got {_validate.shown(self.name)}"
            )

    @property
    def step(self) -> Callable[[Any], Any]:
        """The callable of one update: ``law.step``, or ``law`` itself."""
        step = getattr(self.law, "step", None)
        out: Callable[[Any], Any] = step if callable(step) else self.law
        return out

    def reset(self, scenario: Any) -> None:
        """Call ``law.reset(scenario)`` where the law has one."""
        reset = getattr(self.law, "reset", None)
        if callable(reset):
            reset(scenario)

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.kind, "name": self.name}


@dataclasses.dataclass(frozen=True, eq=False)
class CompiledController(Controller):
    """A compiled user controller (make one with :func:`compiled_controller`).

    Attributes
    ----------
    function : numba CFunc
        The compiled callback (signature in the module docstring).
    params : tuple of float
        Its parameters.
    n_states : int
        The size of its state vector.
    initial_state : tuple of float
        The state at the start of each run.
    name : str
    source : callable
        The Python function it was compiled from.
    """

    function: Any
    params: tuple[float, ...] = ()
    n_states: int = 0
    initial_state: tuple[float, ...] = ()
    source: Any = None
    name: str = dataclasses.field(default="compiled", kw_only=True)  # type: ignore[misc]
    kind: ClassVar[str] = "compiled"

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.kind, "name": self.name, "params": list(self.params)}

    @property
    def arrays(self) -> tuple[Any, Any]:
        """``(params, initial state)`` as float64 arrays."""
        return (
            np.array(self.params, dtype=np.float64).reshape(-1),
            np.array(self.initial_state, dtype=np.float64).reshape(-1),
        )


def compiled_controller(
    fn: Callable[..., Any],
    *,
    params: Sequence[float] = (),
    n_states: int = 0,
    initial_state: Sequence[float] | None = None,
    name: str | None = None,
) -> CompiledController:
    """A controller that runs inside the compiled loop, with no Python per step.

    Parameters
    ----------
    fn : function
        ``fn(t, q, qd, x, xd, ref, J, M, c, params, state, tau)`` writing ``tau`` (see the
        module docstring); plain Python in numba's subset, or an ``@njit`` function.
    params : sequence of float
        Its parameters, passed as the float64 array ``params``.
    n_states : int
        The size of its state vector ``state`` (kept between updates of a sampled run).
    initial_state : sequence of float, optional
        The state at the start of each run (default zeros).
    name : str, optional
        A label (default the function's name).

    Returns
    -------
    CompiledController

    Raises
    ------
    ValueError
        If ``fn`` is not a function, a parameter is not a number, or the function does not
        compile with the signature (the message gives numba's first line).
    """
    from numba import cfunc
    from numba.core.errors import NumbaError

    py = getattr(fn, "py_func", fn)
    if not inspect.isfunction(py):
        raise ValueError(f"controller: expected a Python function, got {_validate.shown(fn)}")
    values = tuple(_validate.finite("controller.params", v) for v in params)
    states = _validate.index("controller.n_states", n_states)
    start = (
        (0.0,) * states
        if initial_state is None
        else tuple(_validate.finite("controller.initial_state", v) for v in initial_state)
    )
    if len(start) != states:
        raise ValueError(
            f"controller.initial_state: expected {states} numbers (n_states), got {len(start)}"
        )
    try:
        compiled = cfunc(signature())(py)
    except NumbaError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(
            f"controller: {py.__name__} does not compile with the controller signature "
            f"(t, q, qd, x, xd, ref, J, M, c, params, state, tau): {first}"
        ) from None
    return CompiledController(
        function=compiled, params=values, n_states=states, initial_state=start,
        name=py.__name__ if name is None else name, source=py,
    )  # fmt: skip


def describe(exc: BaseException) -> str:
    """An exception in one line with where the user's code raised it: ``ZeroDivisionError:
    division by zero (my_controller.py, line 12, in step)``. The frame named is the innermost
    one outside spacerobot, numpy and the standard library (else the innermost)."""
    import os
    import sysconfig
    import traceback

    import numpy

    ours = {
        os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
        os.path.dirname(numpy.__file__),
        sysconfig.get_paths()["stdlib"],
    }
    frames = traceback.extract_tb(exc.__traceback__)
    mine = [f for f in frames if not any(f.filename.startswith(p) for p in ours)]
    where = ""
    if mine or frames:
        f = (mine or frames)[-1]
        where = f" ({os.path.basename(f.filename)}, line {f.lineno}, in {f.name})"
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ") + where


#: Python controller files imported so far: absolute path -> (modification time, module).
_MODULES: dict[str, tuple[int, Any]] = {}


def load_python_controller(
    file: str | Path, name: str, params: Mapping[str, Any] | None = None, *,
    base_dir: str | Path | None = None,
) -> PythonController:  # fmt: skip
    """A :class:`PythonController` from a Python file of the user's (``[controller] type =
    "python"`` of a scenario file).

    Parameters
    ----------
    file : path
        The Python file; a relative path is taken from ``base_dir`` (the scenario file's
        folder). It is imported once per process (again if it changes) and runs with the
        user's rights.
    name : str
        The object in the file: a class, made with ``params`` as keyword arguments, or a
        function ``f(m, **params) -> tau``.
    params : mapping, optional
        Keyword arguments of the class or the function.

    Raises
    ------
    ValueError
        One line naming the file, the object and, for an exception of the user's code, the
        line that raised it.
    """
    path = Path(file)
    if not path.is_absolute():
        path = Path(base_dir if base_dir is not None else Path.cwd()) / path
    if not path.is_file():
        raise ValueError(
            f"controller.file: no Python file at {path.absolute()} (a relative path is taken from the "
            "scenario file's folder); check the path"
        )
    module = _module(path.resolve())
    obj = getattr(module, name, None)
    if obj is None:
        found = [k for k, v in vars(module).items() if not k.startswith("_") and callable(v)]
        raise ValueError(
            f"controller.object: {path.name} has no {_validate.shown(name)} (it defines "
            f"{', '.join(found[:8]) or 'nothing callable'})"
        )
    kwargs = dict(params or {})
    if isinstance(obj, type):
        try:
            law = obj(**kwargs)
        except Exception as exc:
            raise ValueError(
                f"controller.params: {name}(**params) in {path.name} raised {describe(exc)}"
            ) from None
    elif callable(obj):
        law = functools.partial(obj, **kwargs) if kwargs else obj
    else:
        raise ValueError(
            f"controller.object: {_validate.shown(name)} in {path.name} is not a class or a function"
        )
    return PythonController(law, name=name, source=str(path.resolve()))


def _module(path: Path) -> Any:
    """The module of a user's file, imported once per process (and again once changed)."""
    key = str(path)
    stamp = path.stat().st_mtime_ns
    cached = _MODULES.get(key)
    if cached is not None and cached[0] == stamp:
        return cached[1]
    digest = hashlib.sha256(key.encode()).hexdigest()[:12]
    spec = importlib.util.spec_from_file_location(f"spacerobot_user_{digest}", path)
    if spec is None or spec.loader is None:
        raise ValueError(f"controller.file: {path} is not a Python module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as exc:
        sys.modules.pop(spec.name, None)
        raise ValueError(f"controller.file: importing {path.name} raised {describe(exc)}") from None
    _MODULES[key] = (stamp, module)
    return module
