"""Spatial plant simulator: the free-floating tree integrated open loop under joint torques.

The state is ``x = [q, v]`` of length ``(7+n) + (6+n)`` and obeys ``dq/dt = G(q) v``
(:func:`~spacerobot.spatial.configuration_derivative`) and ``dv/dt = ABA(q, v, tau)``.
Classic fixed-step RK4 on x, the torque evaluated at every stage, then the base quaternion is
renormalised after every step. The exact flow keeps ``|quat0|`` constant, so the
renormalisation only removes RK4's truncation error and round-off (measured over 10 s at
dt = 1e-3 without it: ``max | |quat0| - 1 |`` = 3e-15 on ``satellite_7dof`` and 8e-15 on
``satellite_two_arms`` under random torques, 6e-15 tumbling freely; with it, 2e-16). The
projection keeps RK4's fourth order (tested). With no torque or a
constant torque the whole loop is one compiled function; with a torque function a Python loop
calls the compiled stages.

Glossary
--------
q, v  : configuration ``[p0, quat0 (x, y, z, w), q_m]`` and velocity ``[v0, w0, qd_m]`` (base
        velocity in the base frame).
tau   : joint torques (N m) or forces (N).
P, L  : linear momentum and angular momentum about the world origin, world frame.
r_G, T: system centre of mass and kinetic energy.

References
----------
Design specification, section 1.10 (the planar simulator, the same scheme).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from spacerobot.simulation._shared import freeze, vector
from spacerobot.spatial import _kernels as _k
from spacerobot.spatial.dynamics import zero_momentum_base_velocity
from spacerobot.spatial.model import SpatialRobot, tree_states

__all__ = ["SpatialResult", "SpatialTorqueFunction", "simulate_spatial"]

Array = NDArray[np.float64]
SpatialTorqueFunction = Callable[[float, Array, Array], ArrayLike]
"""``tau(t, q, v) -> (n,)``: joint torques from time and state (must not modify q, v)."""

_STEP_TOL = 1e-9
_jit = njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)


@dataclasses.dataclass(frozen=True, eq=False)
class SpatialResult:
    """Time series and invariants of one spatial plant run (read-only arrays, T samples).

    Parameters
    ----------
    t : ndarray, shape (T,)
        Sample times in s.
    q : ndarray, shape (T, 7+n)
        Configurations (unit base quaternion).
    v : ndarray, shape (T, 6+n)
        Velocities.
    tau : ndarray, shape (T, n)
        Joint torques at the samples.
    linear_momentum, angular_momentum : ndarray, shape (T, 3)
        P (kg m/s) and L_O about the world origin (kg m^2/s), world frame.
    center_of_mass : ndarray, shape (T, 3)
        r_G (m).
    center_of_mass_velocity : ndarray, shape (3,)
        ``P(0) / M``, the constant CoM velocity of the exact motion (m/s).
    kinetic_energy : ndarray, shape (T,)
        T (J).
    quaternion_norm : ndarray, shape (T,)
        ``|quat0|`` of the stored configurations.
    status : int
        0: reached ``t_final``; -1: stopped at a non-finite state (arrays end at the last
        good sample).
    message : str
        What happened, in words.
    nfev : int
        Number of evaluations of the dynamics.
    """

    t: Array
    q: Array
    v: Array
    tau: Array
    linear_momentum: Array
    angular_momentum: Array
    center_of_mass: Array
    center_of_mass_velocity: Array
    kinetic_energy: Array
    quaternion_norm: Array
    status: int
    message: str
    nfev: int

    @property
    def success(self) -> bool:
        """Whether the run reached ``t_final``."""
        return self.status == 0

    @property
    def momentum_drift(self) -> float:
        """``max_t max(|P(t) - P(0)|, |L_O(t) - L_O(0)|)``, mixed units."""
        dp = np.linalg.norm(self.linear_momentum - self.linear_momentum[0], axis=1)
        dl = np.linalg.norm(self.angular_momentum - self.angular_momentum[0], axis=1)
        return float(max(dp.max(), dl.max()))

    @property
    def com_drift(self) -> float:
        """``max_t |r_G(t) - r_G(0) - P(0) t / M|`` in m (zero for exact dynamics)."""
        line = self.center_of_mass[0] + np.outer(self.t, self.center_of_mass_velocity)
        return float(np.linalg.norm(self.center_of_mass - line, axis=1).max())

    @property
    def energy_drift(self) -> float:
        """``max_t |T(t) - T(0)|`` in J (conserved only when no torque acts)."""
        return float(np.abs(self.kinetic_energy - self.kinetic_energy[0]).max())

    @property
    def quaternion_drift(self) -> float:
        """``max_t | |quat0(t)| - 1 |``."""
        return float(np.abs(self.quaternion_norm - 1.0).max())


# --------------------------------------------------------------------------- compiled stages


@_jit
def _derivative_into(tree, geom, cpl, x, tau, dx, ws):  # type: ignore[no-untyped-def]
    """dx = [dq/dt, dv/dt] of the state x under torque tau (cpl: the coupling table, empty
    for a robot without followers)."""
    nq = _k.n_coordinates(tree, cpl) + 7
    if cpl.shape[0] == 0:
        _k.aba_into(tree, geom, x[:nq], x[nq:], tau, dx[nq:], ws)
    else:
        _k.coupled_aba_into(tree, geom, cpl, x[:nq], x[nq:], tau, dx[nq:], ws)
    _k.configuration_rate_into(x[:nq], x[nq:], dx[:nq], ws[0])


@_jit
def _derivative(tree, geom, cpl, x, tau, dx):  # type: ignore[no-untyped-def]
    _derivative_into(tree, geom, cpl, x, tau, dx, _k.workspace(tree))


@_jit
def _axpy(x, a, k, out):  # type: ignore[no-untyped-def]
    for i in range(x.shape[0]):
        out[i] = x[i] + a * k[i]


@_jit
def _combine(x, h, k1, k2, k3, k4, out, renorm):  # type: ignore[no-untyped-def]
    """out = x + h/6 (k1 + 2 k2 + 2 k3 + k4), quaternion renormalised; returns finiteness."""
    h6 = h / 6.0
    finite = True
    for i in range(x.shape[0]):
        out[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        finite = finite and np.isfinite(out[i])
    if renorm:
        s = 1.0 / np.sqrt(out[3] * out[3] + out[4] * out[4] + out[5] * out[5] + out[6] * out[6])
        for i in range(3, 7):
            out[i] *= s
    return finite


@_jit
def _rk4_constant(tree, geom, cpl, x0, tau, h, steps, X, renorm):  # type: ignore[no-untyped-def]
    """RK4 under a constant torque; logs x at ``steps`` into X; returns the steps done."""
    ws = _k.workspace(tree)
    m = x0.shape[0]
    x = x0.copy()
    xs, xn = np.empty(m), np.empty(m)
    k1, k2, k3, k4 = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    j = 0
    for k in range(steps[-1]):
        if k == steps[j]:
            X[j] = x
            j += 1
        _derivative_into(tree, geom, cpl, x, tau, k1, ws)
        _axpy(x, 0.5 * h, k1, xs)
        _derivative_into(tree, geom, cpl, xs, tau, k2, ws)
        _axpy(x, 0.5 * h, k2, xs)
        _derivative_into(tree, geom, cpl, xs, tau, k3, ws)
        _axpy(x, h, k3, xs)
        _derivative_into(tree, geom, cpl, xs, tau, k4, ws)
        if not _combine(x, h, k1, k2, k3, k4, xn, renorm):
            return k
        x[:] = xn
    X[j] = x
    return steps[-1]


# --------------------------------------------------------------------------- Python loop


def _torque_at(fn: SpatialTorqueFunction, t: float, x: Array, nq: int, n: int) -> Array:
    u = np.asarray(fn(t, x[:nq], x[nq:]), dtype=np.float64)
    if u.shape != (n,):
        raise ValueError(f"tau: the torque function returned shape {u.shape}, expected ({n},)")
    return u


def _rk4_python(
    robot: SpatialRobot,
    fn: SpatialTorqueFunction,
    x0: Array,
    h: float,
    steps: NDArray[np.int64],
    renorm: bool,
) -> tuple[Array, Array, int]:
    """RK4 under a torque function; returns logged states, torques and the steps done."""
    tree, geom, _ = robot.packed
    cpl = robot.coupling
    nq, n = robot.nq, robot.n_joints
    X = np.empty((steps.shape[0], x0.shape[0]))
    U = np.empty((steps.shape[0], n))
    x, j = x0.copy(), 0
    ks = [np.empty_like(x0) for _ in range(4)]
    xs, xn = np.empty_like(x0), np.empty_like(x0)
    for k in range(int(steps[-1])):
        t = k * h
        u = _torque_at(fn, t, x, nq, n)
        if k == steps[j]:
            X[j], U[j], j = x, u, j + 1
        _derivative(tree, geom, cpl, x, u, ks[0])
        for s, (a, dt) in enumerate(((0.5 * h, 0.5 * h), (0.5 * h, 0.5 * h), (h, h)), start=1):
            _axpy(x, a, ks[s - 1], xs)
            _derivative(tree, geom, cpl, xs, _torque_at(fn, t + dt, xs, nq, n), ks[s])
        if not _combine(x, h, ks[0], ks[1], ks[2], ks[3], xn, renorm):
            return X[:j], U[:j], k
        x[:] = xn
    X[j], U[j] = x, _torque_at(fn, int(steps[-1]) * h, x, nq, n)
    return X, U, int(steps[-1])


# --------------------------------------------------------------------------- arguments


def _initial_state(
    robot: SpatialRobot, q0: ArrayLike, v0: ArrayLike | None, v_m0: ArrayLike | None
) -> Array:
    """x0 = [q0 (quaternion renormalised), v0]; without v0 the base is at zero momentum."""
    q = vector("q0", q0, robot.nq)
    norm = float(np.linalg.norm(q[3:7]))
    if norm < 1e-12:
        raise ValueError("q0: the base quaternion q0[3:7] is zero")
    q[3:7] /= norm
    if v0 is not None:
        if v_m0 is not None:
            raise ValueError("v_m0: give v0 (all velocities) or v_m0 (joint rates), not both")
        return np.concatenate([q, vector("v0", v0, robot.nv)])
    v_m = np.zeros(robot.n_joints) if v_m0 is None else vector("v_m0", v_m0, robot.n_joints)
    return np.concatenate([q, zero_momentum_base_velocity(robot, q, v_m), v_m])


def _grid(t_final: float, dt: float, log_every: int) -> NDArray[np.int64]:
    """Logged step indices: every log_every-th step and the last one."""
    for name, value in (("dt", dt), ("t_final", t_final)):
        if not (math.isfinite(float(value)) and float(value) > 0):
            raise ValueError(f"{name}: must be positive and finite, got {value}")
    n_steps = round(t_final / dt)
    if n_steps < 1 or abs(n_steps * dt - t_final) > _STEP_TOL * t_final:
        raise ValueError(f"dt: t_final = {t_final!r} is not a whole number of steps of {dt!r}")
    if isinstance(log_every, bool) or not isinstance(log_every, int | np.integer) or log_every < 1:
        raise ValueError(f"log_every: expected a positive integer, got {log_every!r}")
    steps = np.arange(0, n_steps + 1, int(log_every), dtype=np.int64)
    return steps if steps[-1] == n_steps else np.append(steps, np.int64(n_steps))


def _result(
    robot: SpatialRobot, t: Array, X: Array, U: Array, info: tuple[int, str, int]
) -> SpatialResult:
    """Split the logged states, compute the invariants and freeze everything."""
    tree, geom, _ = robot.packed
    q, v = np.ascontiguousarray(X[:, : robot.nq]), np.ascontiguousarray(X[:, robot.nq :])
    qt, vt = (np.ascontiguousarray(a) for a in tree_states(robot, q, v))
    inv = np.empty((q.shape[0], 10))
    _k.batch_invariants(tree, geom, qt, vt, inv)
    res = SpatialResult(
        t=t,
        q=q,
        v=v,
        tau=U,
        linear_momentum=inv[:, 0:3].copy(),
        angular_momentum=inv[:, 3:6].copy(),
        center_of_mass=inv[:, 6:9].copy(),
        center_of_mass_velocity=inv[0, 0:3] / robot.total_mass,
        kinetic_energy=inv[:, 9].copy(),
        quaternion_norm=np.linalg.norm(q[:, 3:7], axis=1),
        status=info[0],
        message=info[1],
        nfev=info[2],
    )
    freeze(res)
    return res


def simulate_spatial(
    robot: SpatialRobot,
    tau: ArrayLike | SpatialTorqueFunction | None,
    *,
    q0: ArrayLike,
    v0: ArrayLike | None = None,
    v_m0: ArrayLike | None = None,
    t_final: float,
    dt: float = 1e-3,
    log_every: int = 1,
    renormalize: bool = True,
) -> SpatialResult:
    """Simulate the spatial free-floating robot (base unactuated) under joint torques.

    Parameters
    ----------
    robot : SpatialRobot
    tau : None, array_like of shape (n,), or callable
        Joint torques: None for zero, a constant, or ``tau(t, q, v) -> (n,)`` evaluated at
        every Runge-Kutta stage.
    q0 : array_like, shape (7+n,)
        Initial configuration; its quaternion is renormalised.
    v0 : array_like, shape (6+n,), optional
        Initial velocity (base part in the base frame).
    v_m0 : array_like, shape (n,), optional
        Initial joint rates with the zero-momentum base velocity (default when ``v0`` is not
        given; zero rates if neither is).
    t_final : float
        End time in s, a whole number of steps.
    dt : float, optional
        RK4 step in s.
    log_every : int, optional
        Store every ``log_every``-th step (and the last).
    renormalize : bool, optional
        Renormalise the base quaternion after every step (default). False shows RK4's drift.

    Returns
    -------
    SpatialResult
        A run that meets a non-finite state returns ``status = -1`` and the samples so far.

    Raises
    ------
    ValueError
        For arguments of the wrong shape or value; the message names the argument.
    """
    x0 = _initial_state(robot, q0, v0, v_m0)
    steps = _grid(t_final, dt, log_every)
    h = float(dt)
    tree, geom, _ = robot.packed
    if callable(tau):
        X, U, done = _rk4_python(robot, tau, x0, h, steps, renormalize)
    else:
        u = np.zeros(robot.n_joints) if tau is None else vector("tau", tau, robot.n_joints)
        X = np.empty((steps.shape[0], x0.shape[0]))
        done = int(_rk4_constant(tree, geom, robot.coupling, x0, u, h, steps, X, renormalize))
        X = X[: np.searchsorted(steps, done, side="right")]
        U = np.broadcast_to(u, (X.shape[0], robot.n_joints)).copy()
    if done < steps[-1]:
        info = (-1, f"non-finite state in the step from t = {done * h:.9g} s", 4 * (done + 1))
    else:
        info = (0, "reached t_final", 4 * done)
    t = steps[: X.shape[0]].astype(np.float64) * h
    return _result(robot, t, X, U, info)
