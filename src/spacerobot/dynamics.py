"""Free-floating dynamics of any robot: one set of functions, the robot's type picks the engine.

Each function takes a :class:`~spacerobot.planar.model.PlanarRobot` or a
:class:`~spacerobot.spatial.model.SpatialRobot` and states of one robot or of a batch (a
leading dimension N), and calls the robot's engine (:func:`spacerobot.engines.engine_for`);
see the engines' ``dynamics`` modules for the conventions (planar
``q = [x0, y0, theta0, q_m]``, ``qd = dq/dt``; spatial ``q = [p0, quat0 (x, y, z, w), q_m]``,
``qd = v = [v0, w0, qd_m]`` with the base twist in the base frame, as Pinocchio's free flyer).
Options that only a spatial robot has (a named ``frame``, a Jacobian ``reference``) are refused
by the planar engine, whose robots have one end-effector.

Glossary
--------
H, c  : generalized inertia, and Coriolis/centrifugal (and gyroscopic) terms; no gravity.
J*    : generalized Jacobian (Umetani & Yoshida 1989);  H*, c*: the zero-momentum reduced model.
P, L  : linear momentum and angular momentum about the world origin.

References
----------
Design notes (``docs/design.md``), sections 1.2 to 1.8; Featherstone (2008) for the spatial algorithms.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot.engines import BY_TYPE, engine_for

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


def end_effector(robot: Any, q: ArrayLike, *, frame: str | None = None) -> Array:
    """End-effector (or ``frame``) position in the world frame, (2,) or (3,) per state."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).end_effector(robot, q, frame=frame)


def end_effector_pose(robot: Any, q: ArrayLike, *, frame: str | None = None) -> Array:
    """Homogeneous pose (4, 4) of the end-effector (or ``frame``) per state; planar robots
    turn about the world z axis in the z = 0 plane."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).end_effector_pose(robot, q, frame=frame)


def end_effector_jacobian(
    robot: Any, q: ArrayLike, *, frame: str | None = None, reference: str = "local_world_aligned"
) -> Array:
    """Jacobian ``[J_b | J_m]`` of the end-effector: planar (2, 3+n) of its position with
    respect to q; spatial (6, 6+n) of its twist with respect to v (see
    :func:`spacerobot.spatial.dynamics.end_effector_jacobian`)."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).end_effector_jacobian(
        robot, q, frame=frame, reference=reference
    )


def mass_matrix(robot: Any, q: ArrayLike) -> Array:
    """Generalized inertia H(q), symmetric positive definite, (nv, nv) per state."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).mass_matrix(robot, q)


def nonlinear_terms(robot: Any, q: ArrayLike, qd: ArrayLike) -> Array:
    """Coriolis, centrifugal (and gyroscopic) terms c(q, qd), (nv,) per state; no gravity."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).nonlinear_terms(robot, q, qd)


def forward_dynamics(
    robot: Any, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, *, base_wrench: ArrayLike | None = None
) -> Array:
    """Accelerations under joint torques tau (n,): ``H qdd + c = [Q_b, tau]``, with Q_b the
    generalized force of ``base_wrench`` (base axes: spatial ``[F (3), T (3)]`` about the base
    origin, planar ``[F_x, F_y, T_z]`` at the base CoM), or none: the base unactuated."""
    eng = BY_TYPE.get(type(robot)) or engine_for(robot)
    if base_wrench is None:
        return eng.forward_dynamics(robot, q, qd, tau)
    return eng.forward_dynamics(robot, q, qd, tau, base_wrench=base_wrench)


def base_actuated_dynamics(
    robot: Any,
    actuation: Any,
    q: ArrayLike,
    qd: ArrayLike,
    tau: ArrayLike,
    command: ArrayLike,
    *,
    wheel_speeds: ArrayLike | None = None,
) -> tuple[Array, Array, Array]:
    """Accelerations under joint torques and a base actuator's command (a wrench, wheel
    torques or thruster forces), limits applied: ``(qdd, wheel accelerations, base wrench)``,
    the simulator's own kernel (see the engines' ``base_actuated_dynamics``)."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).base_actuated_dynamics(
        robot, actuation, q, qd, tau, command, wheel_speeds=wheel_speeds
    )


def generalized_jacobian(
    robot: Any, q: ArrayLike, *, frame: str | None = None, position_only: bool = False
) -> Array:
    """Generalized Jacobian ``J* = J_m - J_b H_b^-1 H_bm``: at zero momentum the end-effector
    moves with ``J* qd_m``. Planar (2, n); spatial (6, n), or (3, n) with ``position_only``."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).generalized_jacobian(
        robot, q, frame=frame, position_only=position_only
    )


def reduced_inertia(robot: Any, q: ArrayLike) -> Array:
    """Reduced (zero-momentum) inertia ``H* = H_m - H_bm^T H_b^-1 H_bm``, (n, n) per state."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).reduced_inertia(robot, q)


def reduced_nonlinear_terms(robot: Any, q: ArrayLike, qd_m: ArrayLike) -> Array:
    """Reduced bias ``c* = c_m - H_bm^T H_b^-1 c_b`` at the zero-momentum base rates, (n,)."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).reduced_nonlinear_terms(robot, q, qd_m)


def zero_momentum_base_velocity(robot: Any, q: ArrayLike, qd_m: ArrayLike) -> Array:
    """Base velocity that makes the total momentum zero for joint rates qd_m: planar (3,)
    ``[x0', y0', theta0']``, spatial (6,) base twist in the base frame."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).zero_momentum_base_velocity(
        robot, q, qd_m
    )


def momentum(
    robot: Any,
    q: ArrayLike,
    qd: ArrayLike,
    *,
    wheels: Any = None,
    wheel_speeds: ArrayLike | None = None,
) -> tuple[Array, Array]:
    """Linear momentum P and angular momentum L about the world origin: planar (2,) and ();
    spatial (3,) and (3,), per state; with ``wheels`` (ReactionWheels) and their
    ``wheel_speeds`` relative to the base, L includes their spin momentum."""
    eng = BY_TYPE.get(type(robot)) or engine_for(robot)
    if wheels is None:
        return eng.momentum(robot, q, qd)
    return eng.momentum(robot, q, qd, wheels=wheels, wheel_speeds=wheel_speeds)


def center_of_mass(robot: Any, q: ArrayLike) -> Array:
    """System centre of mass r_G, (2,) or (3,) per state."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).center_of_mass(robot, q)


def kinetic_energy(robot: Any, q: ArrayLike, qd: ArrayLike) -> Array:
    """Kinetic energy ``T = 1/2 qd^T H qd`` in J, () per state."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).kinetic_energy(robot, q, qd)


def configuration_derivative(robot: Any, q: ArrayLike, qd: ArrayLike) -> Array:
    """dq/dt for the velocity qd: planar robots qd itself; spatial ones map the base twist and
    the quaternion rate (see :func:`spacerobot.spatial.dynamics.configuration_derivative`)."""
    return (BY_TYPE.get(type(robot)) or engine_for(robot)).configuration_derivative(robot, q, qd)
