"""Base actuation and base control, as data: what acts on the spacecraft body, and how it is held.

Actuators (one of them is a scenario's base actuation; :class:`FreeFloating` is today's
behaviour, nothing acts on the base):

* :class:`BaseWrench`: an ideal force and torque on the base body (the SPART and SpaceDyn model),
  limited in magnitude.
* :class:`ReactionWheels`: rotors on the base spinning about fixed axes, with their spin
  inertias and torque and speed limits (their speeds are states of the plant).
* :class:`Thrusters`: unilateral forces ``0 <= f_i <= max_force_i`` at fixed points of the base,
  along fixed directions; :meth:`Thrusters.matrix` is the allocation matrix B.

Base controllers (None: the base is not held): :class:`AttitudeHold` holds the base attitude at
its start through whichever actuator is present, :class:`PoseHold` holds position and attitude
(thrusters or a wrench).

Conventions. Every vector is in the base frame (body 0): for a spacecraft from
:func:`~spacerobot.mount`, the spacecraft frame, origin at the spacecraft's CoM; for a planar
robot, the base frame at the base CoM. A base wrench is ``w = [F (3), T (3)]``, the force and
the torque about the base frame's origin, in base axes (planar: ``[F_x, F_y, T_z]``). Thruster i
at ``p_i`` pushing along the unit ``d_i`` with force f_i gives ``B[:, i] f_i``, ``B[:, i] =
[d_i, p_i x d_i]`` (planar ``[d_x, d_y, p_x d_y - p_y d_x]``).

Validation: each class checks its fields when built, one line naming the field (and the index:
``axes[1]``) and the fix. A zero axis or thrust direction is refused; any other is normalised
(written [1, 1, 0] means the unit vector along it). :func:`check_base` checks a pair (actuation,
controller) for a robot kind: that the controller has something to act through, that wheels
span the attitude they hold, and that thrusters positively span the wrench components they are
asked to hold (:func:`positive_span`).

Gains. The holds' ``kp`` (1/s^2) and ``kd`` (1/s) are acceleration-level gains, meant as the
commanded base acceleration ``-kp e - kd de/dt`` (e the attitude error, and the position error
for a pose hold), which the law scales by the base's inertia: the same gains give the same
response (natural frequency sqrt(kp), damping ratio kd / (2 sqrt(kp))) on any spacecraft.

Glossary
--------
k       : the number of wheels or thrusters.
B       : allocation matrix (6, k), or (3, k) in the plane: column i is the wrench of a unit
          force of thruster i.
held    : the wrench components a controller asks for (attitude: the torque rows; pose: all).

References
----------
Regis (2016), "On the properties of positive spanning sets and positive bases", Optim. Eng. 17
(the characterisation used by :func:`positive_span`); Wie (2008), *Space Vehicle Dynamics and
Control*, ch. 7 (wheels) and sec. 7.9 (thruster allocation).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from spacerobot._validate import finite, positive, set_field, shown

__all__ = [
    "ACTUATIONS",
    "BASE_CONTROLLERS",
    "AttitudeHold",
    "BaseActuation",
    "BaseController",
    "BaseWrench",
    "FreeFloating",
    "PoseHold",
    "ReactionWheels",
    "Thrusters",
    "check_base",
    "held_components",
    "positive_span",
]

Array = NDArray[np.float64]
_ZERO = 1e-12  # a vector shorter than this is zero
_RANK_TOL = 1e-9  # singular values below this (relative to the largest) are rank deficiency


def _vectors(field: str, value: Any, dims: tuple[int, ...]) -> tuple[tuple[float, ...], ...]:
    """A non-empty list of vectors of one length in ``dims``, each finite."""
    try:
        rows = [list(v) for v in value]
    except TypeError:
        raise ValueError(f"{field}: expected a list of vectors, got {shown(value)}") from None
    if not rows:
        raise ValueError(f"{field}: give at least one")
    size = len(rows[0])
    if size not in dims:
        want = " or ".join(str(d) for d in dims)
        raise ValueError(f"{field}[0]: expected {want} numbers, got {size}")
    out = []
    for i, row in enumerate(rows):
        if len(row) != size:
            raise ValueError(
                f"{field}[{i}]: expected {size} numbers like {field}[0], got {len(row)}"
            )
        out.append(tuple(finite(f"{field}[{i}]", v) for v in row))
    return tuple(out)


def _units(
    field: str, vectors: tuple[tuple[float, ...], ...], what: str
) -> tuple[tuple[float, ...], ...]:
    """Each vector normalised; a zero one refused."""
    out = []
    for i, v in enumerate(vectors):
        norm = math.sqrt(sum(x * x for x in v))
        if not norm > _ZERO:
            raise ValueError(f"{field}[{i}]: the {what} is zero; give its direction")
        out.append(tuple(x / norm for x in v))
    return tuple(out)


def _per_item(field: str, value: Any, k: int, unit: str) -> tuple[float, ...]:
    """One positive number for all k items, or k of them."""
    if isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool):
        return (positive(field, value),) * k
    try:
        items = list(value)
    except TypeError:
        raise ValueError(f"{field}: expected a positive number ({unit}) or {k} of them") from None
    if len(items) != k:
        raise ValueError(f"{field}: expected one positive number ({unit}) or {k}, got {len(items)}")
    return tuple(positive(f"{field}[{i}]", v) for i, v in enumerate(items))


# --------------------------------------------------------------------------- actuators


@dataclasses.dataclass(frozen=True)
class FreeFloating:
    """Nothing acts on the base: the free-floating robot (the default, today's behaviour)."""

    name: ClassVar[str] = "free_floating"


@dataclasses.dataclass(frozen=True)
class BaseWrench:
    """An ideal force and torque on the base body (the SPART and SpaceDyn model).

    Parameters
    ----------
    max_force : float
        The largest force magnitude |F|, N (> 0); a larger command is scaled down, its
        direction kept.
    max_torque : float
        The largest torque magnitude |T| about the base frame's origin, N m (> 0), likewise.
    """

    max_force: float
    max_torque: float
    name: ClassVar[str] = "wrench"

    def __post_init__(self) -> None:
        set_field(self, "max_force", positive("max_force", self.max_force))
        set_field(self, "max_torque", positive("max_torque", self.max_torque))


@dataclasses.dataclass(frozen=True)
class ReactionWheels:
    """Reaction wheels: rotors on the base about fixed axes, their speeds states of the plant.

    Parameters
    ----------
    axes : sequence of k vectors of 3 floats
        Spin axes in the base frame (normalised here; a zero axis is refused). A planar robot
        has one wheel about z.
    inertia : float or sequence of k floats
        Each wheel's spin inertia about its axis, kg m^2 (> 0).
    max_torque : float or sequence of k floats
        The largest motor torque of each wheel, N m (> 0).
    max_speed : float or sequence of k floats
        The largest wheel speed relative to the base, rad/s (> 0).
    """

    axes: tuple[tuple[float, ...], ...]
    inertia: tuple[float, ...] | float
    max_torque: tuple[float, ...] | float
    max_speed: tuple[float, ...] | float
    name: ClassVar[str] = "reaction_wheels"

    def __post_init__(self) -> None:
        axes = _units("axes", _vectors("axes", self.axes, (3,)), "axis")
        k = len(axes)
        set_field(self, "axes", axes)
        set_field(self, "inertia", _per_item("inertia", self.inertia, k, "kg m^2"))
        set_field(self, "max_torque", _per_item("max_torque", self.max_torque, k, "N m"))
        set_field(self, "max_speed", _per_item("max_speed", self.max_speed, k, "rad/s"))

    @property
    def count(self) -> int:
        """k, the number of wheels."""
        return len(self.axes)

    @property
    def axis_matrix(self) -> Array:
        """The unit axes as columns, (3, k)."""
        return np.array(self.axes, dtype=np.float64).T


@dataclasses.dataclass(frozen=True)
class Thrusters:
    """Thrusters on the base: unilateral forces 0 <= f_i <= max_force_i.

    Parameters
    ----------
    positions : sequence of k vectors of 3 floats (planar: 2)
        p_i, where thruster i's force acts, in the base frame, m.
    directions : sequence of k vectors of 3 floats (planar: 2)
        d_i, the direction of the force it exerts on the base (normalised here; a zero one is
        refused).
    max_force : float or sequence of k floats
        Each thruster's largest force, N (> 0).
    """

    positions: tuple[tuple[float, ...], ...]
    directions: tuple[tuple[float, ...], ...]
    max_force: tuple[float, ...] | float
    name: ClassVar[str] = "thrusters"

    def __post_init__(self) -> None:
        positions = _vectors("positions", self.positions, (2, 3))
        directions = _units(
            "directions", _vectors("directions", self.directions, (2, 3)), "direction"
        )
        if len(directions) != len(positions):
            raise ValueError(f"directions: expected one per position ({len(positions)}), "
                             f"got {len(directions)}")  # fmt: skip
        if len(directions[0]) != len(positions[0]):
            raise ValueError(f"directions: expected {len(positions[0])} numbers each, like "
                             "positions (2 in the plane, 3 in space)")  # fmt: skip
        set_field(self, "positions", positions)
        set_field(self, "directions", directions)
        set_field(self, "max_force", _per_item("max_force", self.max_force, len(positions), "N"))

    @property
    def count(self) -> int:
        """k, the number of thrusters."""
        return len(self.positions)

    @property
    def planar(self) -> bool:
        """Whether positions and directions are 2-D (a planar robot's thrusters)."""
        return len(self.positions[0]) == 2

    def matrix(self) -> Array:
        """B, (6, k) (planar: (3, k)): column i is the wrench ``[d_i, p_i x d_i]`` of a unit
        force of thruster i about the base frame's origin."""
        P = np.array(self.positions, dtype=np.float64)
        D = np.array(self.directions, dtype=np.float64)
        if self.planar:
            return np.vstack([D.T, (P[:, 0] * D[:, 1] - P[:, 1] * D[:, 0])[None, :]])
        return np.vstack([D.T, np.cross(P, D).T])


BaseActuation = FreeFloating | BaseWrench | ReactionWheels | Thrusters
ACTUATIONS: dict[str, type] = {
    c.name: c for c in (FreeFloating, BaseWrench, ReactionWheels, Thrusters)
}
"""Registry: the TOML ``[base_actuation] type`` -> class."""


# --------------------------------------------------------------------------- controllers


@dataclasses.dataclass(frozen=True)
class AttitudeHold:
    """Hold the base attitude at its start, through whichever actuator is present.

    Parameters
    ----------
    kp : float, optional
        Stiffness, 1/s^2 (> 0; default 1): the commanded angular acceleration per rad of
        attitude error (see the module docstring).
    kd : float, optional
        Damping, 1/s (> 0; default 2, critical damping with kp = 1).
    """

    kp: float = 1.0
    kd: float = 2.0
    name: ClassVar[str] = "attitude_hold"

    def __post_init__(self) -> None:
        set_field(self, "kp", positive("kp", self.kp))
        set_field(self, "kd", positive("kd", self.kd))


@dataclasses.dataclass(frozen=True)
class PoseHold:
    """Hold the base position and attitude at their start (thrusters or a wrench).

    Parameters
    ----------
    kp : float, optional
        Stiffness, 1/s^2 (> 0; default 1), on the position (per m) and attitude (per rad) error.
    kd : float, optional
        Damping, 1/s (> 0; default 2).
    """

    kp: float = 1.0
    kd: float = 2.0
    name: ClassVar[str] = "pose_hold"

    def __post_init__(self) -> None:
        set_field(self, "kp", positive("kp", self.kp))
        set_field(self, "kd", positive("kd", self.kd))


BaseController = AttitudeHold | PoseHold
BASE_CONTROLLERS: dict[str, type] = {c.name: c for c in (AttitudeHold, PoseHold)}
"""Registry: the TOML ``[base_controller] type`` -> class."""


# --------------------------------------------------------------------------- checks


def held_components(controller: BaseController | None, kind: str) -> tuple[int, ...]:
    """The rows of the base wrench a controller asks for: ``()`` without one; the torque rows
    for :class:`AttitudeHold` (spatial ``(3, 4, 5)``, planar ``(2,)``); all of them for
    :class:`PoseHold` (spatial ``0..5``, planar ``0..2``)."""
    if controller is None:
        return ()
    if isinstance(controller, AttitudeHold):
        return (3, 4, 5) if kind == "spatial" else (2,)
    return tuple(range(6)) if kind == "spatial" else (0, 1, 2)


def positive_span(vectors: Array) -> tuple[bool, str]:
    """Whether the columns of ``vectors`` (h, k) positively span R^h, and if not, why.

    A set positively spans R^h iff it spans R^h linearly and some strictly positive
    combination of it is zero (Regis 2016, Thm 3.7): then every x = V mu (linear) is also
    V (mu + t lambda) with all coefficients positive for t large. The rank is judged on the
    unit columns (singular values below 1e-9 of the largest are deficiency); the positive
    combination by a linear programme (find lambda >= 1 with V lambda = 0; HiGHS).

    Returns
    -------
    (ok, reason) : (bool, str)
        ``reason`` is "" when ok, else a phrase: "they span only r of the h directions" or "no
        positive combination of them gives every direction (some direction needs a negative
        force)".
    """
    V = np.asarray(vectors, dtype=np.float64)
    h = V.shape[0]
    norms = np.linalg.norm(V, axis=0)
    keep = norms > _ZERO * max(1.0, float(norms.max(initial=0.0)))
    U = V[:, keep] / norms[keep]
    rank = (
        0
        if U.shape[1] == 0
        else int(np.sum(np.linalg.svd(U, compute_uv=False) > _RANK_TOL * np.sqrt(U.shape[1])))
    )
    if rank < h:
        return False, f"they span only {rank} of the {h} directions"
    from scipy.optimize import linprog

    lp = linprog(np.zeros(U.shape[1]), A_eq=U, b_eq=np.zeros(h), bounds=(1.0, None), method="highs")
    if lp.status != 0:
        return False, ("no positive combination of them gives every direction (some direction "
                       "needs a negative force)")  # fmt: skip
    return True, ""


_ROWS = {"spatial": ("F_x", "F_y", "F_z", "T_x", "T_y", "T_z"), "planar": ("F_x", "F_y", "T_z")}


def check_base(actuation: BaseActuation, controller: BaseController | None, kind: str) -> None:
    """Check a base actuation and controller together for a robot kind ("planar" or
    "spatial").

    Raises
    ------
    ValueError
        One line naming the field: ``base_controller`` without an actuator to act through (or
        a pose hold with wheels only); ``axes`` of planar wheels that are not one about z, or
        spatial wheels that do not span the three axes an attitude hold needs; ``positions``
        of thrusters of the other kind's dimension; ``directions`` of thrusters that do not
        positively span the wrench components the controller holds.
    """
    if isinstance(actuation, ReactionWheels):
        _check_wheels(actuation, controller, kind)
    if isinstance(actuation, Thrusters):
        _check_thrusters(actuation, controller, kind)
    if controller is None:
        return
    if isinstance(actuation, FreeFloating):
        raise ValueError(f"base_controller: {controller.name} needs an actuator on the base; set "
                         "base_actuation (wrench, reaction_wheels or thrusters)")  # fmt: skip
    if isinstance(controller, PoseHold) and isinstance(actuation, ReactionWheels):
        raise ValueError("base_controller: pose_hold holds the position too, which wheels cannot "
                         "move; use thrusters or a wrench, or attitude_hold")  # fmt: skip


def _check_wheels(wheels: ReactionWheels, controller: BaseController | None, kind: str) -> None:
    A = wheels.axis_matrix
    if kind == "planar":
        if wheels.count != 1 or abs(abs(A[2, 0]) - 1.0) > 1e-12:
            raise ValueError("axes: a planar robot has one wheel about z; give axes = [[0, 0, 1]]")
        return
    rank = int(np.sum(np.linalg.svd(A, compute_uv=False) > _RANK_TOL * np.sqrt(wheels.count)))
    if controller is not None and rank < 3:
        raise ValueError(f"axes: the wheels span {rank} of the 3 rotation axes; holding the "
                         "attitude needs three independent axes")  # fmt: skip


def _check_thrusters(thrusters: Thrusters, controller: BaseController | None, kind: str) -> None:
    want = 2 if kind == "planar" else 3
    if len(thrusters.positions[0]) != want:
        raise ValueError(f"positions: a {kind} robot's thrusters need {want} numbers each "
                         f"(positions and directions), got {len(thrusters.positions[0])}")  # fmt: skip
    held = held_components(controller, kind)
    if controller is None or not held:
        return
    ok, reason = positive_span(thrusters.matrix()[list(held)])
    if not ok:
        rows = ", ".join(_ROWS[kind][i] for i in held)
        raise ValueError(f"directions: the {thrusters.count} thrusters cannot hold what "
                         f"{controller.name} asks ({rows}): {reason}; add or turn "
                         "thrusters")  # fmt: skip
