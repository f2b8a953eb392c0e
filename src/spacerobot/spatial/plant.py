"""The spatial plant: the free-floating tree integrated open loop under joint torques.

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
Design notes (``docs/design.md``), section 1.10 (the planar simulator, the same scheme).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from spacerobot._arrays import MIN_QUATERNION_NORM
from spacerobot.plant import TorqueFunction, sample_steps
from spacerobot.simulation._shared import vector
from spacerobot.simulation.result import PlantResult
from spacerobot.spatial import _kernels as _k
from spacerobot.spatial.dynamics import zero_momentum_base_velocity
from spacerobot.spatial.model import SpatialRobot, tree_states

__all__ = ["simulate_plant"]

Array = NDArray[np.float64]
_jit = njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)


# --------------------------------------------------------------------------- compiled stages


@_jit
def _derivative_into(tree, geom, cpl, x, tau, dx, ws):  # type: ignore[no-untyped-def]
    """dx = [dq/dt, dv/dt] of the state x under torque tau (cpl: the coupling table, empty
    for a robot without followers)."""
    nq = _k.n_coordinates(tree, cpl) + 7
    none = np.zeros(0)  # no base wrench
    if cpl.shape[0] == 0:
        _k.aba_into(tree, geom, x[:nq], x[nq:], tau, none, dx[nq:], ws)
    else:
        _k.coupled_aba_into(tree, geom, cpl, x[:nq], x[nq:], tau, none, dx[nq:], ws)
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


def _torque_at(fn: TorqueFunction, t: float, x: Array, nq: int, n: int) -> Array:
    u = np.asarray(fn(t, x[:nq], x[nq:]), dtype=np.float64)
    if u.shape != (n,):
        raise ValueError(f"tau: the torque function returned shape {u.shape}, expected ({n},)")
    return u


def _rk4_python(
    robot: SpatialRobot,
    fn: TorqueFunction,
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
    robot: SpatialRobot, q0: ArrayLike, qd0: ArrayLike | None, qd_m0: ArrayLike | None
) -> Array:
    """x0 = [q0 (quaternion renormalised), v0]; without qd0 the base is at zero momentum."""
    q = vector("q0", q0, robot.nq)
    norm = float(np.linalg.norm(q[3:7]))
    if not norm >= MIN_QUATERNION_NORM:
        raise ValueError(
            f"q0: the base quaternion q0[3:7] is zero (norm {norm:.3g}); give a unit "
            "quaternion (x, y, z, w), e.g. [0, 0, 0, 1]"
        )
    q[3:7] /= norm
    if qd0 is not None:
        if qd_m0 is not None:
            raise ValueError("qd_m0: give qd0 (all velocities) or qd_m0 (joint rates), not both")
        return np.concatenate([q, vector("qd0", qd0, robot.nv)])
    v_m = np.zeros(robot.n_joints) if qd_m0 is None else vector("qd_m0", qd_m0, robot.n_joints)
    return np.concatenate([q, zero_momentum_base_velocity(robot, q, v_m), v_m])


def _result(
    robot: SpatialRobot, t: Array, X: Array, U: Array, info: tuple[int, str, int]
) -> PlantResult:
    """Split the logged states, compute the invariants and freeze everything."""
    tree, geom, _ = robot.packed
    q, v = np.ascontiguousarray(X[:, : robot.nq]), np.ascontiguousarray(X[:, robot.nq :])
    qt, vt = (np.ascontiguousarray(a) for a in tree_states(robot, q, v))
    inv = np.empty((q.shape[0], 10))
    _k.batch_invariants(tree, geom, qt, vt, inv)
    return PlantResult(
        t=t,
        q=q,
        qd=v,
        tau=U,
        linear_momentum=inv[:, 0:3].copy(),
        angular_momentum=inv[:, 3:6].copy(),
        center_of_mass=inv[:, 6:9].copy(),
        kinetic_energy=inv[:, 9].copy(),
        total_mass=robot.total_mass,
        quaternion_norm=np.linalg.norm(q[:, 3:7], axis=1),
        status=info[0],
        message=info[1],
        nfev=info[2],
    )


def simulate_plant(
    robot: SpatialRobot,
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
    """Simulate the spatial free-floating robot (base unactuated) under joint torques.

    Parameters
    ----------
    robot : SpatialRobot
    tau : None, array_like of shape (n,), or callable
        Joint torques: None for zero, a constant, or ``tau(t, q, v) -> (n,)`` evaluated at
        every Runge-Kutta stage.
    q0 : array_like, shape (7+n,)
        Initial configuration; its quaternion is renormalised (a zero one is refused).
    qd_m0 : array_like, shape (n,), optional
        Initial joint rates with the zero-momentum base velocity (default when ``qd0`` is not
        given; zero rates if neither is).
    qd0 : array_like, shape (6+n,), optional
        Initial velocity v (base part in the base frame).
    t_final : float
        End time in s, a whole number of steps.
    dt : float, optional
        RK4 step in s.
    log_every : int, optional
        Store every ``log_every``-th step (and the last).
    **options
        ``renormalize``: renormalise the base quaternion after every step (default True;
        False shows RK4's drift). Any other is refused.

    Returns
    -------
    PlantResult
        A run that meets a non-finite state returns ``status = -1`` and the samples so far.

    Raises
    ------
    ValueError
        For arguments of the wrong shape or value; the message names the argument.
    """
    unknown = sorted(set(options) - {"renormalize"})
    if unknown:
        raise ValueError(f"{unknown[0]}: not an option of a spatial robot's plant (renormalize)")
    renormalize = bool(options.get("renormalize", True))
    x0 = _initial_state(robot, q0, qd0, qd_m0)
    steps = sample_steps(t_final, dt, log_every)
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
