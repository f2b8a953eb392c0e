"""Public planar free-floating dynamics: kinematics, inertia, bias terms, reduced model.

Every function takes a :class:`~spacerobot.planar.model.PlanarRobot` and states either of one robot
(``q`` of shape ``(3+n,)``) or of a batch (``q`` of shape ``(N, 3+n)``, other arguments
broadcast to it); outputs gain the same leading dimension. The work is done by the compiled
kernels of :mod:`spacerobot.planar._kernels`, one algorithm for every n.

Glossary
--------
q    : ``[x0, y0, theta0, q1..qn]``: base CoM (m), base angle and joint angles (rad).
qd   : dq/dt;  qd_m: the joint rates alone;  tau: joint torques (N m).
H    : generalized inertia;  c: Coriolis and centrifugal terms (no gravity in orbit).
J*   : generalized Jacobian (Umetani & Yoshida 1989);  H*, c*: zero-momentum reduced model.

References
----------
Design notes (``docs/design.md``), sections 1.2 to 1.8; Zhang et al. (2015), eqs. (1) to (4).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot._arrays import as_states
from spacerobot._arrays import out as _out
from spacerobot._arrays import rows as _rows
from spacerobot.planar import _kernels as _k
from spacerobot.planar.model import PlanarRobot

__all__ = [
    "base_actuated_dynamics",
    "center_of_mass",
    "configuration_derivative",
    "end_effector",
    "end_effector_jacobian",
    "end_effector_pose",
    "forward_dynamics",
    "generalized_jacobian",
    "kinetic_energy",
    "mass_matrix",
    "momentum",
    "nonlinear_terms",
    "reduced_inertia",
    "reduced_nonlinear_terms",
    "zero_momentum_base_velocity",
]

Array = NDArray[np.float64]
_NDARRAY = np.ndarray
_FLOAT64 = np.dtype(np.float64)


def _one_end_effector(**options: tuple[Any, Any]) -> None:
    """Refuse the spatial-only options (``name=(value, default)``) a caller set: a planar
    robot has one end-effector."""
    for name, (value, default) in options.items():
        if value != default:
            raise ValueError(
                f"{name}: applies to spatial robots only (a planar robot has one "
                "end-effector); leave it out"
            )


def _states(robot: PlanarRobot, q: ArrayLike) -> tuple[Array, bool]:
    """q as a C-contiguous (N, 3+n) array, and whether the caller gave a single state."""
    return as_states(q, robot.n_coordinates)


def end_effector(robot: PlanarRobot, q: ArrayLike, *, frame: str | None = None) -> Array:
    """End-effector position r_e in the world frame.

    Parameters
    ----------
    robot : PlanarRobot
    q : array_like, shape (3+n,) or (N, 3+n)
    frame : None
        Spatial robots only (refused otherwise): the planar robot has one end-effector.

    Returns
    -------
    ndarray, shape (2,) or (N, 2)

    References
    ----------
    Design notes section 1.2 (x = r_e).
    """
    if frame is not None:
        _one_end_effector(frame=(frame, None))
    Q, single = _states(robot, q)
    X = np.empty((Q.shape[0], 2))
    _k.batch_points(robot.packed, Q, X, np.empty((Q.shape[0], 2)))
    return _out(X, single)


def end_effector_pose(robot: PlanarRobot, q: ArrayLike, *, frame: str | None = None) -> Array:
    """End-effector pose as a homogeneous transform in the z = 0 plane of the world.

    The rotation is about the world z axis by the absolute angle of the last link,
    ``phi_n = theta0 + alpha + q1 + .. + qn``.

    Returns
    -------
    ndarray, shape (4, 4) or (N, 4, 4)
    """
    _one_end_effector(frame=(frame, None))
    Q, single = _states(robot, q)
    x = end_effector(robot, Q)
    phi = Q[:, 2] + robot.mount_angle + Q[:, 3:].sum(axis=1)
    T = np.zeros((Q.shape[0], 4, 4))
    c, s = np.cos(phi), np.sin(phi)
    T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -s, s, c
    T[:, 2, 2] = T[:, 3, 3] = 1.0
    T[:, :2, 3] = x
    return _out(T, single)


def configuration_derivative(robot: PlanarRobot, q: ArrayLike, qd: ArrayLike) -> Array:
    """dq/dt for the rates qd: qd itself in the plane (a copy, broadcast to q's states).

    Returns
    -------
    ndarray, shape (3+n,) or (N, 3+n)
    """
    Q, single = _states(robot, q)
    return _out(_rows("qd", qd, Q.shape[0], robot.n_coordinates).copy(), single)


def end_effector_jacobian(
    robot: PlanarRobot,
    q: ArrayLike,
    *,
    frame: str | None = None,
    reference: str = "local_world_aligned",
) -> Array:
    """Jacobian of the end-effector position with respect to q, ``[J_b | J_m]``.

    ``frame`` and ``reference`` are spatial options, refused unless left at their defaults.

    Returns
    -------
    ndarray, shape (2, 3+n) or (N, 2, 3+n)

    References
    ----------
    Design notes section 1.2.
    """
    _one_end_effector(frame=(frame, None), reference=(reference, "local_world_aligned"))
    Q, single = _states(robot, q)
    J = np.empty((Q.shape[0], 2, robot.n_coordinates))
    _k.batch_end_effector_jacobian(robot.packed, Q, J)
    return _out(J, single)


def mass_matrix(robot: PlanarRobot, q: ArrayLike) -> Array:
    """Generalized inertia H(q), symmetric positive definite.

    Returns
    -------
    ndarray, shape (3+n, 3+n) or (N, 3+n, 3+n)

    References
    ----------
    Design notes section 1.3 (closed form for n = 2).
    """
    Q, single = _states(robot, q)
    d = robot.n_coordinates
    H = np.empty((Q.shape[0], d, d))
    _k.batch_mass_matrix(robot.packed, Q, H)
    return _out(H, single)


def nonlinear_terms(robot: PlanarRobot, q: ArrayLike, qd: ArrayLike) -> Array:
    """Coriolis and centrifugal vector c(q, qd); no gravity.

    Returns
    -------
    ndarray, shape (3+n,) or (N, 3+n)

    References
    ----------
    Design notes section 1.4.
    """
    Q, single = _states(robot, q)
    d = robot.n_coordinates
    QD = _rows("qd", qd, Q.shape[0], d)
    C = np.empty((Q.shape[0], d))
    _k.batch_nonlinear_terms(robot.packed, Q, QD, C)
    return _out(C, single)


def forward_dynamics(
    robot: PlanarRobot,
    q: ArrayLike,
    qd: ArrayLike,
    tau: ArrayLike,
    *,
    base_wrench: ArrayLike | None = None,
) -> Array:
    """Accelerations of the robot under joint torques, and a base wrench if given.

    Solves ``H(q) qdd + c(q, qd) = [R(theta0) F, T, tau]``; without ``base_wrench`` the base
    is free-floating (F = 0, T = 0).

    Parameters
    ----------
    tau : array_like, shape (n,) or (N, n)
        Joint torques in N m (any joint-space disturbance already added).
    base_wrench : array_like, shape (3,) or (N, 3), optional
        ``[F_x, F_y, T_z]`` on the base at its CoM, in base axes (N, N m).

    Returns
    -------
    ndarray, shape (3+n,) or (N, 3+n)

    References
    ----------
    Design notes section 1.5; Zhang et al. (2015), eq. (1).
    """
    # Single-state fast path: float64 vectors go straight to the kernel, which checks their
    # lengths (cheaper there than here) and returns 1 if one is wrong; anything else, and a
    # wrong length, takes the general path below, which broadcasts or raises.
    if base_wrench is not None:
        return _with_base_wrench(robot, q, qd, tau, base_wrench)
    if (
        type(q) is _NDARRAY and type(qd) is _NDARRAY and type(tau) is _NDARRAY
        and q.dtype is _FLOAT64 and qd.dtype is _FLOAT64 and tau.dtype is _FLOAT64
        and q.ndim == 1 and qd.ndim == 1 and tau.ndim == 1
    ):  # fmt: skip
        out = np.empty(robot._n + 3)  # type: ignore[attr-defined]
        if _k.forward_dynamics_one(robot._packed, q, qd, tau, out) == 0:  # type: ignore[attr-defined]
            return out
    Q, single = _states(robot, q)
    d = robot.n_coordinates
    QD = _rows("qd", qd, Q.shape[0], d)
    TAU = _rows("tau", tau, Q.shape[0], robot.n_joints)
    OUT = np.empty((Q.shape[0], d))
    _k.batch_forward_dynamics(robot.packed, Q, QD, TAU, OUT)
    return _out(OUT, single)


def _with_base_wrench(
    robot: PlanarRobot, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, wrench: ArrayLike
) -> Array:
    """:func:`forward_dynamics` plus ``H^-1 [R F, T, 0]`` (the equations are linear in it)."""
    Q, single = _states(robot, q)
    W = _rows("base_wrench", wrench, Q.shape[0], 3)
    free = np.atleast_2d(forward_dynamics(robot, Q, qd, tau))
    H = np.atleast_3d(mass_matrix(robot, Q)).reshape(Q.shape[0], robot.n_coordinates, -1)
    c, s = np.cos(Q[:, 2]), np.sin(Q[:, 2])
    B = np.zeros((Q.shape[0], robot.n_coordinates))
    B[:, 0] = c * W[:, 0] - s * W[:, 1]
    B[:, 1] = s * W[:, 0] + c * W[:, 1]
    B[:, 2] = W[:, 2]
    OUT = free + np.linalg.solve(H, B[..., None])[..., 0]
    return _out(np.ascontiguousarray(OUT), single)


def base_actuated_dynamics(
    robot: PlanarRobot,
    actuation: Any,
    q: ArrayLike,
    qd: ArrayLike,
    tau: ArrayLike,
    command: ArrayLike,
    *,
    wheel_speeds: ArrayLike | None = None,
) -> tuple[Array, Array, Array]:
    """Accelerations under joint torques and a base actuator's command, the simulator's own
    kernel (:func:`spacerobot.planar._base.actuated_rate`), limits applied.

    Parameters
    ----------
    actuation : BaseWrench, ReactionWheels or Thrusters
    command : array_like, shape (3,) or (k,) (or (N, ...))
        A wrench's ``[F_x, F_y, T_z]`` (base axes), the wheel's motor torque (N m) or the
        thrusters' forces (N).
    wheel_speeds : array_like, shape (1,) or (N, 1)
        With a wheel: its speed relative to the base, rad/s.

    Returns
    -------
    qdd : ndarray, shape (3+n,) or (N, 3+n)
    wheel_accelerations : ndarray, shape (k,) or (N, k)
        dOmega/dt (empty but for a wheel).
    base_wrench : ndarray, shape (3,) or (N, 3)
        The wrench the actuators put on the base (base axes).
    """
    from spacerobot.control.base import pack_base
    from spacerobot.planar import _base

    if actuation.name == "free_floating":
        raise ValueError("actuation: free-floating has no command; use forward_dynamics")
    Q, single = _states(robot, q)
    N = Q.shape[0]
    d = robot.n_coordinates
    QD = _rows("qd", qd, N, d)
    TAU = _rows("tau", tau, N, robot.n_joints)
    k = actuation.count if actuation.name != "wrench" else 3
    CMD = _rows("command", command, N, k).copy()
    wheels = actuation.name == "reaction_wheels"
    if wheels and wheel_speeds is None:
        raise ValueError("wheel_speeds: give the wheel's speed with a reaction wheel")
    XB = np.zeros((N, (actuation.count if wheels else 0) + 2))
    if wheels and wheel_speeds is not None:
        XB[:, : actuation.count] = _rows("wheel_speeds", wheel_speeds, N, actuation.count)
    ba = pack_base(actuation, None, "planar", np.zeros(3), robot.packed)
    QDD, DXB, W = np.empty((N, d)), np.zeros_like(XB), np.empty((N, 3))
    _base.batch_actuated(robot.packed, ba, Q, QD, TAU, CMD, XB, QDD, DXB, W)
    wa = DXB[:, : actuation.count] if wheels else DXB[:, :0]
    return _out(QDD, single), _out(np.ascontiguousarray(wa), single), _out(W, single)


_NO_RATES: Any = object()  # J* and H* do not depend on the rates: zero them internally


def _reduced(robot: PlanarRobot, q: ArrayLike, qd_m: ArrayLike) -> tuple[Array, ...]:
    Q, single = _states(robot, q)
    n = robot.n_joints
    N = Q.shape[0]
    QDM = np.zeros((N, n)) if qd_m is _NO_RATES else _rows("qd_m", qd_m, N, n)
    JS = np.empty((N, 2, n))
    HS = np.empty((N, n, n))
    CS = np.empty((N, n))
    QDB = np.empty((N, 3))
    _k.batch_reduced(robot.packed, Q, QDM, JS, HS, CS, QDB)
    return tuple(_out(a, single) for a in (JS, HS, CS, QDB))


def generalized_jacobian(
    robot: PlanarRobot, q: ArrayLike, *, frame: str | None = None, position_only: bool = False
) -> Array:
    """Generalized Jacobian ``J* = J_m - J_b H_b^-1 H_bm`` (zero momentum: xdot = J* qd_m).

    ``frame`` and ``position_only`` are spatial options, refused unless left at their defaults
    (the planar J* is the position's already).

    Returns
    -------
    ndarray, shape (2, n) or (N, 2, n)

    References
    ----------
    Umetani & Yoshida (1989); design notes section 1.7; the paper's J_G, eq. (3).
    """
    _one_end_effector(frame=(frame, None), position_only=(position_only, False))
    return _reduced(robot, q, _NO_RATES)[0]


def reduced_inertia(robot: PlanarRobot, q: ArrayLike) -> Array:
    """Reduced (zero-momentum) inertia ``H* = H_m - H_bm^T H_b^-1 H_bm``.

    Returns
    -------
    ndarray, shape (n, n) or (N, n, n)

    References
    ----------
    Design notes section 1.8; the paper's M, eq. (4).
    """
    return _reduced(robot, q, _NO_RATES)[1]


def reduced_nonlinear_terms(robot: PlanarRobot, q: ArrayLike, qd_m: ArrayLike) -> Array:
    """Reduced bias ``c* = c_m - H_bm^T H_b^-1 c_b``, c at the zero-momentum base rates.

    Parameters
    ----------
    qd_m : array_like, shape (n,) or (N, n)
        Joint rates (rad/s).

    Returns
    -------
    ndarray, shape (n,) or (N, n)

    References
    ----------
    Design notes section 1.8; the paper's C q_m-dot, eq. (4).
    """
    return _reduced(robot, q, qd_m)[2]


def zero_momentum_base_velocity(robot: PlanarRobot, q: ArrayLike, qd_m: ArrayLike) -> Array:
    """Base rates ``qd_b = -H_b^-1 H_bm qd_m`` that make the total momentum zero.

    Returns
    -------
    ndarray, shape (3,) or (N, 3)
        ``[x0_dot, y0_dot, theta0_dot]``.

    References
    ----------
    Design notes section 1.6.
    """
    return _reduced(robot, q, qd_m)[3]


def momentum(
    robot: PlanarRobot,
    q: ArrayLike,
    qd: ArrayLike,
    *,
    wheels: Any = None,
    wheel_speeds: ArrayLike | None = None,
) -> tuple[Array, Array]:
    """Linear momentum and angular momentum about the world origin.

    Parameters
    ----------
    wheels : ReactionWheels, optional
        A reaction wheel about z: its spin momentum ``a_z I (a_z theta0' + Omega)`` joins the
        angular momentum.
    wheel_speeds : array_like, shape (1,) or (N, 1)
        Omega, the wheel's speed relative to the base (rad/s); needed with ``wheels``.

    Returns
    -------
    linear : ndarray, shape (2,) or (N, 2)
        P in kg m/s.
    angular : float ndarray, shape () or (N,)
        L_O = L_r0 + (r0 x P)_z in kg m^2/s (plus the wheel's).

    References
    ----------
    Design notes section 1.6; :mod:`spacerobot.planar._base` (the wheel).
    """
    Q, single = _states(robot, q)
    QD = _rows("qd", qd, Q.shape[0], robot.n_coordinates)
    OUT = np.empty((Q.shape[0], 3))
    _k.batch_momentum(robot.packed, Q, QD, OUT)
    if wheels is not None:
        if wheel_speeds is None:
            raise ValueError("wheel_speeds: give the wheel's speed with wheels")
        S = _rows("wheel_speeds", wheel_speeds, Q.shape[0], wheels.count)
        az = np.array([a[2] for a in wheels.axes])
        OUT[:, 2] += ((S + QD[:, 2:3] * az) * np.asarray(wheels.inertia) * az).sum(axis=1)
    res = _out(OUT, single)
    return res[..., :2], res[..., 2]


def center_of_mass(robot: PlanarRobot, q: ArrayLike) -> Array:
    """System centre of mass r_G.

    Returns
    -------
    ndarray, shape (2,) or (N, 2)

    References
    ----------
    Design notes section 1.6.
    """
    Q, single = _states(robot, q)
    OUT = np.empty((Q.shape[0], 2))
    _k.batch_points(robot.packed, Q, np.empty((Q.shape[0], 2)), OUT)
    return _out(OUT, single)


def kinetic_energy(robot: PlanarRobot, q: ArrayLike, qd: ArrayLike) -> Array:
    """Kinetic energy ``T = 1/2 qd^T H qd`` in J.

    Returns
    -------
    float ndarray, shape () or (N,)
    """
    Q, single = _states(robot, q)
    QD = _rows("qd", qd, Q.shape[0], robot.n_coordinates)
    OUT = np.empty(Q.shape[0])
    _k.batch_kinetic_energy(robot.packed, Q, QD, OUT)
    return _out(OUT, single)
