"""Free-floating dynamics of any robot: one set of functions, the robot's type picks the engine.

Each function takes a :class:`~spacerobot.planar.model.PlanarRobot` or a
:class:`~spacerobot.spatial.model.SpatialRobot` and states of one robot or of a batch (a
leading dimension N), and calls :mod:`spacerobot.planar.dynamics` or
:mod:`spacerobot.spatial.dynamics`; see those modules for the conventions (planar
``q = [x0, y0, theta0, q_m]``, ``qd = dq/dt``; spatial ``q = [p0, quat0 (x, y, z, w), q_m]``,
``qd = v = [v0, w0, qd_m]`` with the base twist in the base frame, as Pinocchio's free flyer).
Options that only a spatial robot has (a named ``frame``, a Jacobian ``reference``) are refused
for a planar robot, which has one end-effector.

Glossary
--------
H, c  : generalized inertia, and Coriolis/centrifugal (and gyroscopic) terms; no gravity.
J*    : generalized Jacobian (Umetani & Yoshida 1989);  H*, c*: the zero-momentum reduced model.
P, L  : linear momentum and angular momentum about the world origin.

References
----------
Design specification, sections 1.2 to 1.8; Featherstone (2008) for the spatial algorithms.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot.planar.model import PlanarRobot

__all__ = [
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
#: The dynamics module of each robot class seen so far (one dict lookup per call).
_BY_TYPE: dict[type, ModuleType] = {}


def _engine(robot: Any, **spatial_options: Any) -> ModuleType:
    """The dynamics module of ``robot``'s engine; planar robots refuse spatial options."""
    module = _BY_TYPE.get(type(robot)) or _resolve(robot)
    if spatial_options and isinstance(robot, PlanarRobot):
        for name, (value, default) in spatial_options.items():
            if value != default:
                raise ValueError(
                    f"{name}: applies to spatial robots only (a planar robot has one "
                    "end-effector); leave it out"
                )
    return module


def _resolve(robot: Any) -> ModuleType:
    """Import the engine of ``robot``'s class and remember it."""
    if isinstance(robot, PlanarRobot):
        kind = "planar"
    else:
        from spacerobot.spatial.model import SpatialRobot

        if not isinstance(robot, SpatialRobot):
            raise ValueError(f"robot: expected a PlanarRobot or a SpatialRobot, got {robot!r}")
        kind = "spatial"
    module = _BY_TYPE[type(robot)] = importlib.import_module(f"spacerobot.{kind}.dynamics")
    return module


def end_effector(robot: Any, q: ArrayLike, *, frame: str | None = None) -> Array:
    """End-effector (or ``frame``) position in the world frame, (2,) or (3,) per state."""
    if frame is None:
        out: Array = (_BY_TYPE.get(type(robot)) or _resolve(robot)).end_effector(robot, q)
        return out
    return _engine(robot, frame=(frame, None)).end_effector(robot, q, frame=frame)


def end_effector_pose(robot: Any, q: ArrayLike, *, frame: str | None = None) -> Array:
    """Homogeneous pose (4, 4) of the end-effector (or ``frame``) per state; planar robots
    turn about the world z axis in the z = 0 plane."""
    if frame is None:
        out: Array = (_BY_TYPE.get(type(robot)) or _resolve(robot)).end_effector_pose(robot, q)
        return out
    return _engine(robot, frame=(frame, None)).end_effector_pose(robot, q, frame=frame)


def end_effector_jacobian(
    robot: Any, q: ArrayLike, *, frame: str | None = None, reference: str = "local_world_aligned"
) -> Array:
    """Jacobian ``[J_b | J_m]`` of the end-effector: planar (2, 3+n) of its position with
    respect to q; spatial (6, 6+n) of its twist with respect to v (see
    :func:`spacerobot.spatial.dynamics.end_effector_jacobian`)."""
    engine = _engine(robot, frame=(frame, None), reference=(reference, "local_world_aligned"))
    if isinstance(robot, PlanarRobot):
        out: Array = engine.end_effector_jacobian(robot, q)
        return out
    return engine.end_effector_jacobian(robot, q, frame=frame, reference=reference)


def mass_matrix(robot: Any, q: ArrayLike) -> Array:
    """Generalized inertia H(q), symmetric positive definite, (nv, nv) per state."""
    out: Array = (_BY_TYPE.get(type(robot)) or _resolve(robot)).mass_matrix(robot, q)
    return out


def nonlinear_terms(robot: Any, q: ArrayLike, qd: ArrayLike) -> Array:
    """Coriolis, centrifugal (and gyroscopic) terms c(q, qd), (nv,) per state; no gravity."""
    out: Array = (_BY_TYPE.get(type(robot)) or _resolve(robot)).nonlinear_terms(robot, q, qd)
    return out


def forward_dynamics(robot: Any, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> Array:
    """Accelerations under joint torques tau (n,), base unactuated: ``H qdd + c = [0, tau]``."""
    out: Array = (_BY_TYPE.get(type(robot)) or _resolve(robot)).forward_dynamics(robot, q, qd, tau)
    return out


def generalized_jacobian(
    robot: Any, q: ArrayLike, *, frame: str | None = None, position_only: bool = False
) -> Array:
    """Generalized Jacobian ``J* = J_m - J_b H_b^-1 H_bm``: at zero momentum the end-effector
    moves with ``J* qd_m``. Planar (2, n); spatial (6, n), or (3, n) with ``position_only``."""
    engine = _engine(robot, frame=(frame, None), position_only=(position_only, False))
    if isinstance(robot, PlanarRobot):
        out: Array = engine.generalized_jacobian(robot, q)
        return out
    return engine.generalized_jacobian(robot, q, frame=frame, position_only=position_only)


def reduced_inertia(robot: Any, q: ArrayLike) -> Array:
    """Reduced (zero-momentum) inertia ``H* = H_m - H_bm^T H_b^-1 H_bm``, (n, n) per state."""
    out: Array = (_BY_TYPE.get(type(robot)) or _resolve(robot)).reduced_inertia(robot, q)
    return out


def reduced_nonlinear_terms(robot: Any, q: ArrayLike, qd_m: ArrayLike) -> Array:
    """Reduced bias ``c* = c_m - H_bm^T H_b^-1 c_b`` at the zero-momentum base rates, (n,)."""
    out: Array = (_BY_TYPE.get(type(robot)) or _resolve(robot)).reduced_nonlinear_terms(
        robot, q, qd_m
    )
    return out


def zero_momentum_base_velocity(robot: Any, q: ArrayLike, qd_m: ArrayLike) -> Array:
    """Base velocity that makes the total momentum zero for joint rates qd_m: planar (3,)
    ``[x0', y0', theta0']``, spatial (6,) base twist in the base frame."""
    out: Array = (_BY_TYPE.get(type(robot)) or _resolve(robot)).zero_momentum_base_velocity(
        robot, q, qd_m
    )
    return out


def momentum(robot: Any, q: ArrayLike, qd: ArrayLike) -> tuple[Array, Array]:
    """Linear momentum P and angular momentum L about the world origin: planar (2,) and ();
    spatial (3,) and (3,), per state."""
    out: tuple[Array, Array] = (_BY_TYPE.get(type(robot)) or _resolve(robot)).momentum(robot, q, qd)
    return out


def center_of_mass(robot: Any, q: ArrayLike) -> Array:
    """System centre of mass r_G, (2,) or (3,) per state."""
    out: Array = (_BY_TYPE.get(type(robot)) or _resolve(robot)).center_of_mass(robot, q)
    return out


def kinetic_energy(robot: Any, q: ArrayLike, qd: ArrayLike) -> Array:
    """Kinetic energy ``T = 1/2 qd^T H qd`` in J, () per state."""
    out: Array = (_BY_TYPE.get(type(robot)) or _resolve(robot)).kinetic_energy(robot, q, qd)
    return out


def configuration_derivative(robot: Any, q: ArrayLike, qd: ArrayLike) -> Array:
    """dq/dt for the velocity qd: planar robots qd itself; spatial ones map the base twist and
    the quaternion rate (see :func:`spacerobot.spatial.dynamics.configuration_derivative`)."""
    out: Array = (_BY_TYPE.get(type(robot)) or _resolve(robot)).configuration_derivative(
        robot, q, qd
    )
    return out
