"""The planar plant: the full free-floating model, integrated open loop under joint torques.

The state is ``x = [q, qd]`` of length ``2 (3+n)`` and obeys ``xdot = [qd, qdd(q, qd, tau)]``
with ``H(q) qdd + c(q, qd) = [0, 0, 0, tau]`` (design notes section 1.5). Two integrators share one grid of
``t_k = k dt``:

* ``"rk4"``: fixed-step classic Runge-Kutta, the workhorse. The torque is evaluated at every
  stage. With no torque or a constant torque the whole loop runs in one compiled function;
  with a torque function a Python loop calls the compiled stage kernels.
* ``"adaptive"``: :func:`scipy.integrate.solve_ivp` with DOP853 at ``rtol``/``atol``, the
  accuracy reference, sampled on the same grid.

Glossary
--------
q, qd    : ``[x0, y0, theta0, q1..qn]`` (m, rad) and its rate.
qd_m, qd_b : joint rates ``qd[3:]`` and base rates ``qd[:3]``.
tau      : joint torques (N m), any joint-space disturbance included.
P, L_O   : linear momentum (kg m/s) and angular momentum about the world origin (kg m^2/s).
r_G, T   : system centre of mass (m) and kinetic energy (J).

References
----------
Design notes (``docs/design.md``), sections 1.5, 1.6 and 1.10; Zhang et al. (2015), eq. (1).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from spacerobot._errors import shown
from spacerobot.planar import _kernels as _k
from spacerobot.planar.dynamics import (
    center_of_mass,
    kinetic_energy,
    momentum,
    zero_momentum_base_velocity,
)
from spacerobot.planar.model import PlanarRobot
from spacerobot.plant import TorqueFunction, sample_steps
from spacerobot.simulation._shared import vector
from spacerobot.simulation.result import PlantResult

__all__ = ["simulate_plant"]

Array = NDArray[np.float64]

_METHODS = ("rk4", "adaptive")
_jit = njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)


# --------------------------------------------------------------------------- compiled stages


@_jit
def _derivative_into(p, x, tau, dx, ws):  # type: ignore[no-untyped-def]
    """dx = [qd, qdd] of the state x under torque tau."""
    d = x.shape[0] // 2
    for i in range(d):
        dx[i] = x[d + i]
    _k.forward_dynamics_into(p, x[:d], x[d:], tau, dx[d:], ws)


@_jit
def _derivative(p, x, tau, dx):  # type: ignore[no-untyped-def]
    """dx = [qd, qdd] with its own workspace (cheaper to call from Python)."""
    _derivative_into(p, x, tau, dx, _k.workspace(_k.n_of(p)))


@_jit
def _axpy(x, a, k, out):  # type: ignore[no-untyped-def]
    """out = x + a k, the state of an intermediate RK4 stage."""
    for i in range(x.shape[0]):
        out[i] = x[i] + a * k[i]


@_jit
def _combine(x, h, k1, k2, k3, k4, out):  # type: ignore[no-untyped-def]
    """out = x + h/6 (k1 + 2 k2 + 2 k3 + k4); returns whether out is finite."""
    h6 = h / 6.0
    finite = True
    for i in range(x.shape[0]):
        out[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        finite = finite and np.isfinite(out[i])
    return finite


@_jit
def _rk4_constant(p, x0, tau, h, steps, X):  # type: ignore[no-untyped-def]
    """RK4 under a constant torque; logs x at ``steps`` into X; returns the steps done."""
    ws = _k.workspace(_k.n_of(p))
    m = x0.shape[0]
    x = x0.copy()
    xs = np.empty(m)
    xn = np.empty(m)
    k1, k2, k3, k4 = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    j = 0
    n_steps = steps[-1]
    for k in range(n_steps):
        if k == steps[j]:
            X[j] = x
            j += 1
        _derivative_into(p, x, tau, k1, ws)
        _axpy(x, 0.5 * h, k1, xs)
        _derivative_into(p, xs, tau, k2, ws)
        _axpy(x, 0.5 * h, k2, xs)
        _derivative_into(p, xs, tau, k3, ws)
        _axpy(x, h, k3, xs)
        _derivative_into(p, xs, tau, k4, ws)
        if not _combine(x, h, k1, k2, k3, k4, xn):
            return k
        x[:] = xn
    X[j] = x
    return n_steps


# --------------------------------------------------------------------------- drivers


def _torque_at(fn: TorqueFunction, t: float, x: Array, n: int) -> Array:
    """fn(t, q, qd) as a float64 (n,) array."""
    d = x.shape[0] // 2
    u = np.asarray(fn(t, x[:d], x[d:]), dtype=np.float64)
    if u.shape != (n,):
        raise ValueError(f"tau: the torque function returned shape {u.shape}, expected ({n},)")
    return u


def _stage(p: Array, fn: TorqueFunction, t: float, x: Array, a: float, k: Array, n: int) -> Array:
    """Derivative at the stage state ``x + a k`` and time t (torque evaluated there)."""
    xs = np.empty_like(x)
    _axpy(x, a, k, xs)
    dx = np.empty_like(x)
    _derivative(p, xs, _torque_at(fn, t, xs, n), dx)
    return dx


def _rk4_step(
    p: Array, fn: TorqueFunction, t: float, x: Array, h: float, u1: Array
) -> tuple[Array, bool]:
    """One classic RK4 step from (t, x) whose first-stage torque u1 is given."""
    n = u1.shape[0]
    k1 = np.empty_like(x)
    _derivative(p, x, u1, k1)
    k2 = _stage(p, fn, t + 0.5 * h, x, 0.5 * h, k1, n)
    k3 = _stage(p, fn, t + 0.5 * h, x, 0.5 * h, k2, n)
    k4 = _stage(p, fn, t + h, x, h, k3, n)
    xn = np.empty_like(x)
    return xn, bool(_combine(x, h, k1, k2, k3, k4, xn))


def _rk4_python(
    p: Array, fn: TorqueFunction, x0: Array, h: float, steps: NDArray[np.int64], n: int
) -> tuple[Array, Array, int]:
    """RK4 under a torque function; returns logged states, torques and the steps done."""
    X = np.empty((steps.shape[0], x0.shape[0]))
    U = np.empty((steps.shape[0], n))
    x, j = x0.copy(), 0
    for k in range(int(steps[-1])):
        u1 = _torque_at(fn, k * h, x, n)
        if k == steps[j]:
            X[j], U[j], j = x, u1, j + 1
        x, finite = _rk4_step(p, fn, k * h, x, h, u1)
        if not finite:
            return X[:j], U[:j], k
    X[j], U[j] = x, _torque_at(fn, int(steps[-1]) * h, x, n)
    return X, U, int(steps[-1])


def _run_rk4(
    p: Array, torque: Array | TorqueFunction, x0: Array, h: float, steps: NDArray[np.int64]
) -> tuple[Array, Array, int, str]:
    """Dispatch to the compiled or the Python RK4 loop; returns X, U, nfev and a message."""
    n = x0.shape[0] // 2 - 3
    if callable(torque):
        X, U, done = _rk4_python(p, torque, x0, h, steps, n)
    else:
        X = np.empty((steps.shape[0], x0.shape[0]))
        done = int(_rk4_constant(p, x0, torque, h, steps, X))
        X = X[: np.searchsorted(steps, done, side="right")]
        U = np.broadcast_to(torque, (X.shape[0], n)).copy()
    if done < steps[-1]:
        return X, U, 4 * (done + 1), f"non-finite state in the step from t = {done * h:.9g} s"
    return X, U, 4 * done, "reached t_final"


def _run_adaptive(
    p: Array, fn: TorqueFunction, x0: Array, t_eval: Array, rtol: float, atol: float
) -> tuple[Array, Array, int, str, bool]:
    """DOP853 sampled at t_eval; returns X, U, nfev, the solver's message and success."""
    n = x0.shape[0] // 2 - 3

    def rhs(t: float, x: Array) -> Array:
        x = np.ascontiguousarray(x, dtype=np.float64)
        dx = np.empty_like(x)
        _derivative(p, x, _torque_at(fn, t, x, n), dx)
        return dx

    import scipy.integrate  # the accuracy reference only: keep it off the start-up path

    sol = scipy.integrate.solve_ivp(
        rhs, (0.0, t_eval[-1]), x0, method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol
    )
    X = np.ascontiguousarray(sol.y.T)
    U = np.array([_torque_at(fn, float(t), x, n) for t, x in zip(sol.t, X, strict=True)])
    return X, U.reshape(X.shape[0], n), int(sol.nfev), str(sol.message), bool(sol.status == 0)


# --------------------------------------------------------------------------- arguments


def _initial_state(
    robot: PlanarRobot, q0: ArrayLike, qd_m0: ArrayLike | None, qd0: ArrayLike | None
) -> Array:
    """x0 = [q0, qd0]; without qd0 the base rates are the zero-momentum ones."""
    d, n = robot.n_coordinates, robot.n_joints
    q = vector("q0", q0, d)
    if qd0 is not None:
        if qd_m0 is not None:
            raise ValueError("qd_m0: give qd0 (all rates) or qd_m0 (joint rates), not both")
        return np.concatenate([q, vector("qd0", qd0, d)])
    qd_m = np.zeros(n) if qd_m0 is None else vector("qd_m0", qd_m0, n)
    qd_b = zero_momentum_base_velocity(robot, q, qd_m)
    return np.concatenate([q, qd_b, qd_m])


def _torque(robot: PlanarRobot, tau: ArrayLike | TorqueFunction | None) -> Array | TorqueFunction:
    """tau as a constant (n,) array or the given function."""
    if tau is None:
        return np.zeros(robot.n_joints)
    if callable(tau):
        return tau
    return vector("tau", tau, robot.n_joints)


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}: must be positive and finite, got {value}")
    return value


# --------------------------------------------------------------------------- entry point


def _result(
    robot: PlanarRobot, t: Array, X: Array, U: Array, method: str, info: tuple[int, str, int]
) -> PlantResult:
    """Split the logged states, compute the invariants and freeze everything."""
    d = robot.n_coordinates
    q, qd = np.ascontiguousarray(X[:, :d]), np.ascontiguousarray(X[:, d:])
    P, L = momentum(robot, q, qd)
    return PlantResult(
        t=t,
        q=q,
        qd=qd,
        tau=U,
        linear_momentum=np.ascontiguousarray(P),
        angular_momentum=np.ascontiguousarray(L),
        center_of_mass=center_of_mass(robot, q),
        kinetic_energy=kinetic_energy(robot, q, qd),
        total_mass=robot.total_mass,
        method=method,
        status=info[0],
        message=info[1],
        nfev=info[2],
    )


def _options(options: dict[str, Any]) -> tuple[str, float, float]:
    """``method``, ``rtol``, ``atol`` of a planar plant run (an unknown option refused)."""
    unknown = sorted(set(options) - {"method", "rtol", "atol"})
    if unknown:
        raise ValueError(
            f"{unknown[0]}: not an option of a planar robot's plant (method, rtol, atol)"
        )
    method = options.get("method", "rk4")
    if method not in _METHODS:
        raise ValueError(f"method: expected one of {_METHODS}, got {shown(method)}")
    return method, options.get("rtol", 1e-10), options.get("atol", 1e-12)


def simulate_plant(
    robot: PlanarRobot,
    tau: ArrayLike | TorqueFunction | None,
    *,
    q0: ArrayLike,
    qd_m0: ArrayLike | None = None,
    qd0: ArrayLike | None = None,
    t_final: float,
    dt: float = 1e-3,
    log_every: int = 1,
    **options: Any,
) -> PlantResult:
    """Simulate the free-floating robot (base unactuated) under joint torques.

    Parameters
    ----------
    robot : PlanarRobot
        The true plant parameters.
    tau : None, array_like of shape (n,), or callable
        Joint torques in N m: None for zero, a constant array, or ``tau(t, q, qd) -> (n,)``
        evaluated at every Runge-Kutta stage (it must not modify its arguments).
    q0 : array_like, shape (3+n,)
        Initial coordinates ``[x0, y0, theta0, q1..qn]``.
    qd_m0 : array_like, shape (n,), optional
        Initial joint rates (default zeros); the base rates are then the zero-momentum ones,
        ``qd_b = -H_b^-1 H_bm qd_m`` (design notes section 1.10). Not together with ``qd0``.
    qd0 : array_like, shape (3+n,), optional
        All initial rates, base included (any momentum).
    t_final : float
        End time in s; a whole number of steps of ``dt`` (1e-9 relative).
    dt : float, optional
        RK4 step and sampling interval in s (default 1e-3).
    log_every : int, optional
        Keep every ``log_every``-th step (the final step is always kept). Default 1.
    **options
        ``method``: "rk4" (fixed-step classic RK4, default) or "adaptive" (DOP853 at
        ``rtol``/``atol``, default 1e-10 and 1e-12: the reference). Any other is refused.

    Returns
    -------
    PlantResult
        Time series, invariants, status and message. A run that meets a non-finite state
        stops there with ``status = -1`` instead of raising.

    Raises
    ------
    ValueError
        For a bad argument; the message names it.

    References
    ----------
    Design notes sections 1.5, 1.6 and 1.10.
    """
    method, rtol, atol = _options(options)
    steps = sample_steps(t_final, dt, log_every)
    x0 = _initial_state(robot, q0, qd_m0, qd0)
    torque = _torque(robot, tau)
    p, t = robot.packed, np.asarray(steps * float(dt), dtype=np.float64)
    if method == "rk4":
        X, U, nfev, message = _run_rk4(p, torque, x0, float(dt), steps)
        status = 0 if X.shape[0] == steps.shape[0] else -1
    else:
        fn = torque if callable(torque) else (lambda t, q, qd, u=torque: u)
        rtol, atol = _positive("rtol", rtol), _positive("atol", atol)
        X, U, nfev, message, ok = _run_adaptive(p, fn, x0, t, rtol, atol)
        status = 0 if ok and X.shape[0] == steps.shape[0] else -1
    return _result(robot, t[: X.shape[0]], X, U, method, (status, message, nfev))
