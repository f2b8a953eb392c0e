"""Closed-loop simulation of spatial free-floating robots: one verb, :func:`simulate_closed_loop`.

A :class:`SpatialScenario` is immutable data: the controller's nominal robot, the true plant
(:func:`spatial_true_robot`), a controller of :mod:`spacerobot.spatial.control`, a reference
(:class:`SpatialCircle`, :class:`SpatialPoint`), the task (tool frame, position or pose, the
task joints, the null-space home) and the integration settings. The simulator tabulates the
reference and the disturbance on the RK4 stage grid, integrates the augmented state
``[q (7+n), v (6+n), vec(W1), vec(W2), alpha]`` with fixed-step RK4 in one compiled loop
(:mod:`spacerobot.spatial._closed_loop`), the controller evaluated at every stage and the base
quaternion renormalised after every step, and returns a frozen
:class:`SpatialClosedLoopResult`. Singularities (sigma_min(J0) below the threshold), NaNs,
divergence and an aborting torque limit come back as a status; nothing raises at run time.

The plant is the TRUE model's forward dynamics (articulated-body algorithm, base unactuated)
started at zero total momentum (:func:`~spacerobot.spatial.zero_momentum_base_velocity` with
the true model), so momentum is conserved and the CoM fixed, up to the integration error.

Glossary
--------
q, v        : ``[p0, quat0 (x, y, z, w), q_m]`` and ``[v0, w0 (base frame), qd_m]``.
x, x_d      : tool position and the reference (m);  z1 = x - x_d (m,) (attitude rows e_R).
phi_0(t)    : base attitude change ``2 acos(|quat0(0) . quat0(t)|)``, the angle of the rotation
              from the initial base attitude to the current one (rad).

References
----------
Design specification, sections 2.4 to 2.8 and 5.3 (initial conditions).
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Mapping
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot.analysis.metrics import tracking_metrics
from spacerobot.simulation._shared import stop_message, stop_messages, stop_options, unpack_log
from spacerobot.spatial import _closed_loop as _cl
from spacerobot.spatial.control import (
    SPATIAL_CONTROLLERS,
    TASKS,
    SpatialCNNL2Controller,
    SpatialController,
    SpatialInputMap,
)
from spacerobot.spatial.dynamics import (
    center_of_mass,
    end_effector_pose,
    momentum,
    zero_momentum_base_velocity,
)
from spacerobot.spatial.model import SpatialRobot
from spacerobot.spatial.urdf import satellite_7dof, satellite_two_arms

__all__ = [
    "SATELLITE_7DOF_HOME",
    "SATELLITE_TWO_ARMS_HOME",
    "SPATIAL_REFERENCES",
    "SPATIAL_ROBOTS",
    "SPATIAL_UNCERTAINTY_PRESETS",
    "JointDisturbance",
    "SpatialCircle",
    "SpatialClosedLoopResult",
    "SpatialInitialCondition",
    "SpatialPoint",
    "SpatialReference",
    "SpatialScenario",
    "base_attitude_angle",
    "circle_scenario",
    "control_signals",
    "initial_state",
    "simulate_closed_loop",
    "simulate_spatial_dict",
    "spatial_scenario_from_dict",
    "spatial_scenario_to_dict",
    "spatial_true_robot",
    "task_jacobian",
]

Array = NDArray[np.float64]

#: Most RK4 steps of one run.
MAX_STEPS = 4_000_000

SATELLITE_7DOF_HOME = (0.0, 0.7, 0.0, 1.6, 0.0, 0.9, 0.0)
"""A comfortable elbow-bent configuration of ``satellite_7dof`` (rad): tool at about
(2.31, 0, 0.28) m, sigma(J*_position) = (1.03, 0.66, 0.34)."""

SATELLITE_TWO_ARMS_HOME = (0.0, 0.6, -1.2, 0.0, 0.0, 0.0, 0.0,
                           0.0, 0.6, 0.0, 1.5, 0.0, 0.8)  # fmt: skip
"""A comfortable configuration of ``satellite_two_arms`` (rad): both arms bent, boom level."""


# --------------------------------------------------------------------------- uncertainty

SPATIAL_UNCERTAINTY_PRESETS = ("paper", "pert30", "random", "ideal")


def spatial_true_robot(
    nominal: SpatialRobot, preset: str = "paper", *, delta: float = 0.3, seed: int = 0
) -> SpatialRobot:
    """The true plant: every body's mass and inertia scaled (geometry and CoMs exact).

    Parameters
    ----------
    nominal : SpatialRobot
        The controller's model.
    preset : {"paper", "pert30", "random", "ideal"}
        "paper": base x 0.9, body 1 x 1.1, bodies 2..n x 1.3 (spec 2.7 carried to a tree);
        "pert30": base x 0.7, every other body x 1.3; "random": every mass and every inertia
        x U(1 - delta, 1 + delta), independently, seeded; "ideal": the nominal model itself.
    delta : float
        Relative half-width of "random", in [0, 1).
    seed : int
        Seed of ``numpy.random.SeedSequence`` for "random".

    Returns
    -------
    SpatialRobot
        Named ``<nominal>-<preset>``.

    References
    ----------
    Design specification, section 2.7 (the planar presets).
    """
    nb = nominal.n_bodies
    if preset == "ideal":
        return nominal
    if preset == "paper":
        fm = fi = np.array([0.9, 1.1] + [1.3] * (nb - 2))
    elif preset == "pert30":
        fm = fi = np.array([0.7] + [1.3] * (nb - 1))
    elif preset == "random":
        if not 0.0 <= delta < 1.0:
            raise ValueError(f"delta: must lie in [0, 1), got {delta}")
        rng = np.random.default_rng(np.random.SeedSequence(seed))
        fm = rng.uniform(1 - delta, 1 + delta, nb)
        fi = rng.uniform(1 - delta, 1 + delta, nb)
    else:
        raise ValueError(
            f"uncertainty: unknown preset {preset!r}; choose one of "
            f"{', '.join(SPATIAL_UNCERTAINTY_PRESETS)}"
        )
    return dataclasses.replace(
        nominal,
        masses=nominal.masses * fm,
        inertias=nominal.inertias * fi[:, None, None],
        name=f"{nominal.name}-{preset}",
    )


# --------------------------------------------------------------------------- references


class SpatialReference(abc.ABC):
    """A desired tool position ``t -> [x_d, xdot_d, xddot_d, xdddot_d]`` in 3-D."""

    name: ClassVar[str]

    @abc.abstractmethod
    def evaluate(self, t: ArrayLike) -> Array:
        """The desired position and its first three time derivatives.

        Parameters
        ----------
        t : array_like, shape (T,)
            Times in s.

        Returns
        -------
        ndarray, shape (T, 4, 3)
            ``[x_d, xdot_d, xddot_d, xdddot_d]`` in m, m/s, m/s^2, m/s^3.
        """

    @property
    @abc.abstractmethod
    def scale(self) -> tuple[Array, float, float]:
        """``(c (3,), R, R omega)``: centre (m), size (m) and speed (m/s) of the network input."""

    def to_dict(self) -> dict[str, Any]:
        """Plain numbers with a 'type' key."""
        d: dict[str, Any] = {"type": self.name}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if value is not None:
                d[f.name] = list(value) if isinstance(value, tuple) else value
        return d


def _vec3(field: str, value: ArrayLike) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=np.float64).reshape(-1)
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise ValueError(f"{field}: expected 3 finite numbers, got {value!r}")
    return float(arr[0]), float(arr[1]), float(arr[2])


def _finite(field: str, value: float, positive: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v) or (positive and v <= 0):
        raise ValueError(f"{field}: must be a {'positive' if positive else 'finite'} number")
    return v


@dataclasses.dataclass(frozen=True)
class SpatialCircle(SpatialReference):
    """Uniform circular motion in a plane of any orientation.

    ``x_d = c + R (cos(omega t + phi0) u + sin(omega t + phi0) w)``, ``w = n x u``, with exact
    derivatives (``xdddot_d = -omega^2 xdot_d``): counter-clockwise about the normal n for
    omega > 0.

    Parameters
    ----------
    centre : tuple of 3 floats
        c, m.
    radius : float
        R > 0, m.
    normal : tuple of 3 floats
        n, the plane's normal (normalised here).
    omega : float
        Angular rate, rad/s.
    phase : float
        phi0, rad: ``x_d(0) = c + R (cos phi0 u + sin phi0 w)``.
    axis : tuple of 3 floats, optional
        Direction whose projection on the plane is u (phi0 = 0); default world x, or world y
        when n is within 30 degrees of x.
    """

    centre: tuple[float, float, float]
    radius: float = 0.15
    normal: tuple[float, float, float] = (1.0, 0.0, 0.0)
    omega: float = 2 * math.pi / 5
    phase: float = 0.0
    axis: tuple[float, float, float] | None = None
    name: ClassVar[str] = "circle"

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _vec3("reference.centre", self.centre))
        object.__setattr__(self, "radius", _finite("reference.radius", self.radius, True))
        object.__setattr__(self, "omega", _finite("reference.omega", self.omega))
        object.__setattr__(self, "phase", _finite("reference.phase", self.phase))
        nrm = np.array(_vec3("reference.normal", self.normal))
        if np.linalg.norm(nrm) < 1e-12:
            raise ValueError("reference.normal: must not be zero")
        object.__setattr__(self, "normal", _vec3("normal", nrm / np.linalg.norm(nrm)))
        if self.axis is not None:
            object.__setattr__(self, "axis", _vec3("reference.axis", self.axis))
        if np.linalg.norm(self._frame()[0]) < 1e-9:
            raise ValueError("reference.axis: must not be parallel to the normal")

    def _frame(self) -> tuple[Array, Array]:
        n = np.array(self.normal)
        a = np.array(
            self.axis
            if self.axis is not None
            else ((1.0, 0.0, 0.0) if abs(n[0]) < math.cos(math.pi / 6) else (0.0, 1.0, 0.0))
        )
        u = a - np.dot(a, n) * n
        nu = np.linalg.norm(u)
        u = u / nu if nu > 1e-9 else u
        return u, np.cross(n, u)

    @property
    def in_plane_axes(self) -> tuple[Array, Array]:
        """(u, w), the orthonormal in-plane axes (each (3,))."""
        return self._frame()

    def evaluate(self, t: ArrayLike) -> Array:
        ts = np.atleast_1d(np.asarray(t, dtype=np.float64))
        u, w = self._frame()
        ang = self.omega * ts + self.phase
        c, s = np.cos(ang)[:, None], np.sin(ang)[:, None]
        R, om = self.radius, self.omega
        out = np.empty((ts.size, 4, 3))
        out[:, 0] = np.array(self.centre) + R * (c * u + s * w)
        out[:, 1] = R * om * (-s * u + c * w)
        out[:, 2] = -R * om**2 * (c * u + s * w)
        out[:, 3] = -(om**2) * out[:, 1]
        return out

    @property
    def scale(self) -> tuple[Array, float, float]:
        return np.array(self.centre), self.radius, max(abs(self.radius * self.omega), 1e-3)


@dataclasses.dataclass(frozen=True)
class SpatialPoint(SpatialReference):
    """A fixed desired position (set-point regulation).

    Parameters
    ----------
    position : tuple of 3 floats
        x_d, m.
    size : float
        R of the network input scaling, m.
    """

    position: tuple[float, float, float]
    size: float = 0.2
    name: ClassVar[str] = "point"

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec3("reference.position", self.position))
        object.__setattr__(self, "size", _finite("reference.size", self.size, True))

    def evaluate(self, t: ArrayLike) -> Array:
        ts = np.atleast_1d(np.asarray(t, dtype=np.float64))
        out = np.zeros((ts.size, 4, 3))
        out[:, 0] = self.position
        return out

    @property
    def scale(self) -> tuple[Array, float, float]:
        return np.array(self.position), self.size, self.size


SPATIAL_REFERENCES: dict[str, type[SpatialReference]] = {
    "circle": SpatialCircle,
    "point": SpatialPoint,
}
"""Registry: reference type name -> class."""


# --------------------------------------------------------------------------- scenario


class JointDisturbance(Protocol):
    """Anything with ``evaluate(t (T,), n_joints) -> (T, n_joints)`` joint torques in N m, such
    as the classes of :mod:`spacerobot.disturbances`."""

    def evaluate(self, t: ArrayLike, n_joints: int) -> Array: ...


@dataclasses.dataclass(frozen=True)
class SpatialInitialCondition:
    """Initial configuration and joint rates; the base velocity always gives zero total
    momentum with the TRUE model.

    Parameters
    ----------
    kind : {"matched", "rest", "explicit"}
        "matched" (default): ``qdot_m(0) = q_bar(0)`` with W = 0 (z2(0) = 0; spec 5.3), with
        the controller's k1 (10 for the baselines); "rest": zero rates; "explicit": ``v_m0``.
    q0 : tuple of float, length 7 + n, optional
        ``[p0, quat0 (x, y, z, w), q_m]``; default the base at the origin with identity
        attitude and the robot's home joints (the scenario's ``home``, else zeros).
    v_m0 : tuple of float, length n, optional
        Joint rates for "explicit", rad/s.
    """

    kind: str = "matched"
    q0: tuple[float, ...] | None = None
    v_m0: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("matched", "rest", "explicit"):
            raise ValueError(
                f"initial_condition.kind: unknown {self.kind!r}; choose matched, rest or explicit"
            )
        for field in ("q0", "v_m0"):
            value = getattr(self, field)
            if value is not None:
                tup = tuple(float(v) for v in value)
                if not all(math.isfinite(v) for v in tup):
                    raise ValueError(f"initial_condition.{field}: must be finite numbers")
                object.__setattr__(self, field, tup)
        if self.kind == "explicit" and self.v_m0 is None:
            raise ValueError("initial_condition.v_m0: required when kind = 'explicit'")


@dataclasses.dataclass(frozen=True)
class SpatialScenario:
    """Everything one spatial closed-loop run needs; vary it with ``dataclasses.replace``.

    Parameters
    ----------
    robot : SpatialRobot
        The nominal model of the controller.
    true_robot : SpatialRobot
        The simulated plant (same tree; see :func:`spatial_true_robot`).
    controller : SpatialController
    reference : SpatialReference
    frame : str, optional
        The tracked tool frame; default the robot's first end-effector.
    task : {"position", "pose"}
        Track the tool position (m = 3), or position and attitude (m = 6, attitude error e_R
        to ``desired_attitude``; see :mod:`spacerobot.spatial.control`).
    task_joints : tuple of int, optional
        Joint indices (0-based) that serve the task; the others are held at ``home`` by the
        null-space term. Default all joints.
    home : tuple of float, length n, optional
        q_home of the null-space term (rad); default the initial joint angles.
    desired_attitude : tuple of 9 floats, optional
        R_d row-major; default the initial tool attitude.
    disturbance : object with ``evaluate(t, n_joints) -> (T, n)``, optional
        A joint disturbance torque (e.g. :mod:`spacerobot.disturbances`), N m.
    initial_condition : SpatialInitialCondition
    t_final, dt : float
        Duration and RK4 step, s.
    log_every : int
        Log every this many steps.
    torque_limit : float, optional
        |tau_j| limit in N m; None for none.
    torque_limit_mode : {"saturate", "abort"}
    singularity_threshold : float
        Stop with status "singularity" when sigma_min(J0) falls below it.
    divergence_limit : float
        Stop with status "diverged" when |x - x_d| exceeds it, m.
    name : str
    """

    robot: SpatialRobot
    true_robot: SpatialRobot
    controller: SpatialController
    reference: SpatialReference
    frame: str | None = None
    task: str = "position"
    task_joints: tuple[int, ...] | None = None
    home: tuple[float, ...] | None = None
    desired_attitude: tuple[float, ...] | None = None
    disturbance: JointDisturbance | None = None
    initial_condition: SpatialInitialCondition = dataclasses.field(
        default_factory=SpatialInitialCondition
    )
    t_final: float = 10.0
    dt: float = 1e-3
    log_every: int = 10
    torque_limit: float | None = None
    torque_limit_mode: str = "saturate"
    singularity_threshold: float = 1e-3
    divergence_limit: float = 5.0
    name: str = "spatial"

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def n_steps(self) -> int:
        """Number of RK4 steps."""
        return round(self.t_final / self.dt)

    @property
    def task_dim(self) -> int:
        """m, 3 or 6."""
        return TASKS[self.task]


def _validate(s: SpatialScenario) -> None:
    n = s.robot.n_joints
    if (
        s.true_robot.n_joints != n
        or s.true_robot.parents != s.robot.parents
        or s.true_robot.mimic != s.robot.mimic
    ):
        raise ValueError("true_robot: must have the nominal robot's tree (and its mimic joints)")
    s.robot.frame_id(s.frame)
    if s.task not in TASKS:
        raise ValueError(f"task: unknown {s.task!r}; choose one of {tuple(TASKS)}")
    if s.task_joints is not None:
        tj = tuple(int(j) for j in s.task_joints)
        if not tj or len(set(tj)) != len(tj) or not all(0 <= j < n for j in tj):
            raise ValueError(f"task_joints: expected distinct joint indices in 0..{n - 1}")
        if len(tj) < s.task_dim:
            raise ValueError(f"task_joints: the {s.task} task needs at least {s.task_dim} joints")
        object.__setattr__(s, "task_joints", tj)
    for field, size in (("home", n), ("desired_attitude", 9)):
        value = getattr(s, field)
        if value is not None:
            tup = tuple(float(v) for v in value)
            if len(tup) != size or not all(math.isfinite(v) for v in tup):
                raise ValueError(f"{field}: expected {size} finite numbers")
            object.__setattr__(s, field, tup)
    for field in ("t_final", "dt", "singularity_threshold", "divergence_limit"):
        v = getattr(s, field)
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"{field}: must be a positive finite number, got {v!r}")
    ratio = s.t_final / s.dt
    if not 1 <= ratio <= MAX_STEPS or abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ValueError(f"dt: t_final = {s.t_final} s must be 1 to {MAX_STEPS:,} whole steps")
    if isinstance(s.log_every, bool) or not isinstance(s.log_every, int) or s.log_every < 1:
        raise ValueError(f"log_every: expected a positive integer, got {s.log_every!r}")
    if s.torque_limit is not None and not s.torque_limit > 0:
        raise ValueError(f"torque_limit: must be positive (or None), got {s.torque_limit}")
    if s.torque_limit_mode not in ("saturate", "abort"):
        raise ValueError(
            f"torque_limit_mode: choose 'saturate' or 'abort', got {s.torque_limit_mode!r}"
        )
    ic = s.initial_condition
    if ic.q0 is not None and len(ic.q0) != s.robot.nq:
        raise ValueError(f"initial_condition.q0: needs {s.robot.nq} values, got {len(ic.q0)}")
    if ic.v_m0 is not None and len(ic.v_m0) != n:
        raise ValueError(f"initial_condition.v_m0: needs {n} joint rates, got {len(ic.v_m0)}")


# --------------------------------------------------------------------------- packing


def _q0(s: SpatialScenario) -> Array:
    ic = s.initial_condition
    if ic.q0 is not None:
        q = np.array(ic.q0)
        norm = np.linalg.norm(q[3:7])
        if norm < 1e-12:
            raise ValueError("initial_condition.q0: the base quaternion is zero")
        q[3:7] /= norm
        return q
    q = s.robot.neutral_configuration()
    if s.home is not None:
        q[7:] = s.home
    return q


def _task_vector(s: SpatialScenario, q0: Array) -> Array:
    """tk = [frame row, m, R_d (9), mask (n), q_home (n)]."""
    n = s.robot.n_joints
    tk = np.zeros(_cl.TK_MASK + 2 * n)
    tk[_cl.TK_FRAME] = s.robot.frame_id(s.frame)
    tk[_cl.TK_DIM] = s.task_dim
    if s.desired_attitude is not None:
        Rd = np.array(s.desired_attitude)
    else:
        Rd = end_effector_pose(s.robot, q0, frame=s.frame)[:3, :3].ravel()
    tk[_cl.TK_RD : _cl.TK_RD + 9] = Rd
    mask = np.ones(n) if s.task_joints is None else np.isin(np.arange(n), s.task_joints) * 1.0
    tk[_cl.TK_MASK : _cl.TK_MASK + n] = mask
    tk[_cl.TK_MASK + n :] = q0[7:] if s.home is None else s.home
    return tk


def task_jacobian(scenario: SpatialScenario, q: ArrayLike) -> tuple[Array, Array]:
    """The task value and the controller's (nominal, masked) task Jacobian J0 at q.

    Parameters
    ----------
    scenario : SpatialScenario
    q : array_like, shape (7+n,)

    Returns
    -------
    x : ndarray, shape (m,)
        Tool position (and e_R for a pose task).
    J0 : ndarray, shape (m, n)
        At zero momentum ``dx/dt = J0 qdot_m`` when only task joints move.
    """
    tk = _task_vector(scenario, _q0(scenario))
    pn = _packed(scenario.robot)
    x, J, _, _, _ = _cl.task_jacobian(pn, tk, np.array(q, dtype=np.float64))
    return x, J


def _matched_rates(s: SpatialScenario, q0: Array, tk: Array, ref0: Array) -> Array:
    """q_bar(0) with W = 0: J0^+ (-k1 z1 + xdot_d) + N q_null(0)."""
    x, J, _, _, _ = _cl.task_jacobian(_packed(s.robot), tk, q0)
    m = s.task_dim
    xd0, xd1 = np.zeros(m), np.zeros(m)
    xd0[:3], xd1[:3] = ref0[0], ref0[1]
    v = -s.controller.matched_k1() * (x - xd0) + xd1
    k_null = getattr(s.controller, "k_null", 0.0)
    qn = -k_null * (q0[7:] - tk[_cl.TK_MASK + s.robot.n_joints :])
    out: Array = np.linalg.lstsq(J, v - J @ qn, rcond=None)[0] + qn  # J^+ b, also if singular
    return out


def initial_state(scenario: SpatialScenario) -> Array:
    """The augmented initial state ``[q0, v0, W1 = 0, W2 = 0, alpha = q_bar(0)]``.

    Returns
    -------
    ndarray, shape (13 + 2n + controller states,)
        The base velocity gives zero total momentum with the true model.
    """
    s = scenario
    n, m = s.robot.n_joints, s.task_dim
    q0 = _q0(s)
    tk = _task_vector(s, q0)
    ref0 = s.reference.evaluate(np.zeros(1))[0]
    ic = s.initial_condition
    if ic.kind == "rest":
        v_m = np.zeros(n)
    elif ic.kind == "explicit":
        v_m = np.array(ic.v_m0, dtype=np.float64)
    else:
        v_m = _matched_rates(s, q0, tk, ref0)
    x0 = np.zeros(s.robot.nq + s.robot.nv + s.controller.n_states(n, m))
    x0[: s.robot.nq] = q0
    x0[s.robot.nq : s.robot.nq + 6] = zero_momentum_base_velocity(s.true_robot, q0, v_m)
    x0[s.robot.nq + 6 : s.robot.nq + s.robot.nv] = v_m
    c = s.controller
    if isinstance(c, SpatialCNNL2Controller) and c.derivative == "filter":
        x0[-n:] = _matched_rates(s, q0, tk, ref0)  # alpha(0) = q_bar(0), W = 0
    return x0


def _log_layout(n: int, m: int) -> tuple[NDArray[np.int64], dict[str, tuple[int, int]], int]:
    widths = {
        "t": 1, "q": 7 + n, "v": 6 + n, "x": 3, "xdot": 3, "x_d": 3, "xd_dot": 3, "z1": m,
        "z2": n, "tau": n, "tau_d": n, "qbar": n, "qbar_dot": n, "s_hat": m, "f1": m,
        "f1_hat": m, "f2_hat": n, "W1_fro": 1, "W2_fro": 1, "sigma_min": 1, "attitude_error": 3,
    }  # fmt: skip
    offsets = np.zeros(len(_cl.LOG_GROUPS), dtype=np.int64)
    spans: dict[str, tuple[int, int]] = {}
    o = 0
    for g, name in enumerate(_cl.LOG_GROUPS):
        offsets[g] = o
        spans[name] = (o, widths[name])
        o += widths[name]
    return offsets, spans, o


def _packed(robot: SpatialRobot) -> tuple[Any, Any, Any, Any]:
    """The loop's robot input ``(tree, geom, frames, coupling)``."""
    return (*robot.packed, robot.coupling)


@dataclasses.dataclass(frozen=True)
class _Prepared:
    pt: tuple[Any, Any, Any, Any]
    pn: tuple[Any, Any, Any, Any]
    tk: Array
    cp: Array
    ip: Array
    so: Array
    ref: Array
    taud: Array
    x0: Array
    L: int
    offsets: NDArray[np.int64]
    spans: dict[str, tuple[int, int]]
    width: int


def _prepare(s: SpatialScenario, *, tables: bool = True) -> _Prepared:
    n, m = s.robot.n_joints, s.task_dim
    tj = np.arange(2 * s.n_steps + 1 if tables else 1) * (0.5 * s.dt)
    ref = np.ascontiguousarray(s.reference.evaluate(tj), dtype=np.float64)
    if s.disturbance is None:
        taud = np.zeros((tj.size, n))
    else:
        taud = np.ascontiguousarray(s.disturbance.evaluate(tj, n), dtype=np.float64)
        if taud.shape != (tj.size, n):
            raise ValueError(f"disturbance: evaluate returned shape {taud.shape}")
    c = s.controller
    ip = (
        c.input_map.pack(s.reference.scale)
        if isinstance(c, SpatialCNNL2Controller)
        else SpatialInputMap().pack(s.reference.scale)
    )
    so = stop_options(_cl, s)
    offsets, spans, width = _log_layout(n, m)
    q0 = _q0(s)
    return _Prepared(
        pt=_packed(s.true_robot), pn=_packed(s.robot), tk=_task_vector(s, q0), cp=c.pack(), ip=ip,
        so=so, ref=ref, taud=taud, x0=initial_state(s), L=c.network_size(n, m),
        offsets=offsets, spans=spans, width=width,
    )  # fmt: skip


# --------------------------------------------------------------------------- result


def base_attitude_angle(quaternions: ArrayLike) -> Array:
    """Angle of the base rotation since the first sample, ``2 acos(|quat(0) . quat(t)|)``.

    Parameters
    ----------
    quaternions : array_like, shape (T, 4)
        Unit base quaternions (x, y, z, w).

    Returns
    -------
    ndarray, shape (T,)
        In rad, in [0, pi].
    """
    Q = np.asarray(quaternions, dtype=np.float64)
    Q = Q / np.linalg.norm(Q, axis=1, keepdims=True)
    dots = np.clip(np.abs(Q @ Q[0]), 0.0, 1.0)
    out: Array = 2.0 * np.arccos(dots)
    return out


@dataclasses.dataclass(frozen=True)
class SpatialClosedLoopResult:
    """Outcome of :func:`simulate_closed_loop`: the logged series, the metrics, a status.

    Attributes
    ----------
    scenario : SpatialScenario
    status : str
        "success", "singularity", "nan", "diverged" or "torque_limit".
    message : str
        One line for people.
    data : dict of str to ndarray
        Every ``log_every`` steps (T samples): t; q (T, 7+n); v (T, 6+n); x, xdot, x_d,
        xd_dot (T, 3); z1, s_hat, f1 (= xdot - J0 qdot_m), f1_hat (T, m); z2, tau (after
        saturation), tau_d, qbar, qbar_dot, f2_hat (T, n); W1_fro, W2_fro, sigma_min (T,);
        attitude_error (T, 3), the tool's e_R to R_d; base_quaternion (T, 4);
        base_attitude_angle (T,) in rad; quaternion_norm (T,); linear_momentum,
        angular_momentum, center_of_mass (T, 3) of the true model.
    metrics : dict
        :func:`~spacerobot.analysis.metrics.tracking_metrics` of the position error (its
        keys), plus ``rms_z1_second_half`` (m), ``max_base_attitude_deg``,
        ``final_base_attitude_deg``, ``max_tool_attitude_error_deg``, ``min_sigma_min``,
        ``quaternion_norm_drift``, ``final_time`` and ``status``.
    final_state : ndarray
        The augmented state when the run ended.
    """

    scenario: SpatialScenario
    status: str
    message: str
    data: dict[str, Array]
    metrics: dict[str, Any]
    final_state: Array

    @property
    def t(self) -> Array:
        """Time, s, (T,)."""
        return self.data["t"]

    @property
    def z1(self) -> Array:
        """Task error, (T, m); columns 0..2 are ``x - x_d`` in m."""
        return self.data["z1"]

    @property
    def tau(self) -> Array:
        """Commanded joint torques, N m, (T, n)."""
        return self.data["tau"]

    @property
    def q(self) -> Array:
        """Configurations, (T, 7+n)."""
        return self.data["q"]

    @property
    def v(self) -> Array:
        """Velocities, (T, 6+n)."""
        return self.data["v"]

    @property
    def ok(self) -> bool:
        """Whether the run finished with status "success"."""
        return self.status == "success"


_MESSAGES = stop_messages(
    singularity="stopped at t = {t:.3f} s: sigma_min(J0) fell below {thr:g} (singularity)",
    diverged="stopped at t = {t:.3f} s: |x - x_d| exceeded {div:g} m or the state blew up",
)


def _series(s: SpatialScenario, log: Array, spans: dict[str, tuple[int, int]]) -> dict[str, Array]:
    data = unpack_log(log, spans, ("t", "W1_fro", "W2_fro", "sigma_min"))
    q, v = np.ascontiguousarray(data["q"]), np.ascontiguousarray(data["v"])
    data["base_quaternion"] = q[:, 3:7].copy()
    data["quaternion_norm"] = np.linalg.norm(q[:, 3:7], axis=1)
    data["base_attitude_angle"] = base_attitude_angle(q[:, 3:7]) if len(q) else np.zeros(0)
    if len(q):
        P, Lm = momentum(s.true_robot, q, v)
        data["linear_momentum"], data["angular_momentum"] = P, Lm
        data["center_of_mass"] = center_of_mass(s.true_robot, q)
    return data


def _metrics(s: SpatialScenario, d: dict[str, Array], status: str) -> dict[str, Any]:
    t = d["t"]
    out: dict[str, Any]
    if t.size < 2:
        out = {"rms_z1_second_half": None, "max_base_attitude_deg": None}
        out["final_time"] = float(t[-1]) if t.size else 0.0
        out["status"] = status
        return out
    out = dict(
        tracking_metrics(
            t, d["z1"][:, :3], d["tau"], W1_fro=d["W1_fro"], W2_fro=d["W2_fro"],
            linear_momentum=d["linear_momentum"], angular_momentum=d["angular_momentum"],
            com=d["center_of_mass"],
        )
    )  # fmt: skip
    half = t >= 0.5 * s.t_final
    e = np.linalg.norm(d["z1"][:, :3], axis=1)
    out["rms_z1_second_half"] = float(np.sqrt(np.mean(e[half] ** 2))) if half.any() else None
    out["max_base_attitude_deg"] = float(np.degrees(d["base_attitude_angle"].max()))
    out["final_base_attitude_deg"] = float(np.degrees(d["base_attitude_angle"][-1]))
    att = np.clip(np.linalg.norm(d["attitude_error"], axis=1), 0.0, 1.0)
    out["max_tool_attitude_error_deg"] = float(np.degrees(np.arcsin(att).max()))
    out["min_sigma_min"] = float(d["sigma_min"].min())
    out["quaternion_norm_drift"] = float(np.abs(d["quaternion_norm"] - 1.0).max())
    out["final_time"] = float(t[-1])
    out["status"] = status
    return out


def simulate_closed_loop(scenario: SpatialScenario) -> SpatialClosedLoopResult:
    """Run one spatial closed-loop scenario with fixed-step RK4 (compiled).

    Parameters
    ----------
    scenario : SpatialScenario

    Returns
    -------
    SpatialClosedLoopResult
        Never raises for run-time faults: a singularity, a NaN, divergence or an aborting
        torque limit is a status, with the data up to that point.
    """
    s = scenario
    p = _prepare(s)
    log = np.zeros((s.n_steps // s.log_every + 1, p.width))
    code, n_log, k, x = _cl.run(
        p.pt, p.pn, p.tk, p.cp, p.ip, p.so, p.ref, p.taud, p.x0, s.n_steps, s.log_every, p.L,
        p.offsets, log,
    )  # fmt: skip
    status = _cl.STATUS[int(code)]
    data = _series(s, log[: int(n_log)], p.spans)
    message = stop_message(_MESSAGES, status, s, int(k))
    for value in data.values():
        value.setflags(write=False)
    return SpatialClosedLoopResult(s, status, message, data, _metrics(s, data, status), x)


def control_signals(
    scenario: SpatialScenario, state: ArrayLike | None = None, t: float = 0.0
) -> dict[str, Array]:
    """One evaluation of the closed-loop right-hand side (the simulator's own code).

    Parameters
    ----------
    scenario : SpatialScenario
    state : array_like, optional
        An augmented state; default :func:`initial_state`.
    t : float
        Time (s) of the reference and the disturbance.

    Returns
    -------
    dict of str to ndarray
        The log groups of :class:`SpatialClosedLoopResult` ``data`` at this state (without the
        momentum series) and ``"rate"``, the augmented-state derivative.
    """
    s = scenario
    p = _prepare(s, tables=False)
    x = p.x0 if state is None else np.array(state, dtype=np.float64)
    ref = np.ascontiguousarray(s.reference.evaluate(np.array([t])))[0]
    taud = (
        np.zeros(s.robot.n_joints)
        if s.disturbance is None
        else np.asarray(s.disturbance.evaluate(np.array([t]), s.robot.n_joints))[0]
    )
    dx = np.zeros_like(x)
    row = np.zeros(p.width)
    _cl.rhs(p.pt, p.pn, p.tk, p.cp, p.ip, p.so, ref, np.ascontiguousarray(taud, dtype=np.float64),
            float(t), x, dx, p.L, p.offsets, row, True)  # fmt: skip
    out = {name: row[o : o + w].copy() for name, (o, w) in p.spans.items()}
    out["rate"] = dx
    return out


# --------------------------------------------------------------------------- presets


def _robot_presets() -> dict[str, tuple[Any, tuple[float, ...], str, tuple[int, ...] | None]]:
    return {
        "satellite_7dof": (satellite_7dof, SATELLITE_7DOF_HOME, "tool", None),
        "satellite_two_arms": (
            satellite_two_arms, SATELLITE_TWO_ARMS_HOME, "right_tool", tuple(range(7, 13)),
        ),
    }  # fmt: skip


SPATIAL_ROBOTS = tuple(_robot_presets())
"""Robot names of :func:`circle_scenario` and the scenario dictionaries."""


def circle_scenario(
    robot: str = "satellite_7dof",
    controller: SpatialController | None = None,
    *,
    uncertainty: str = "paper",
    delta: float = 0.3,
    seed: int = 0,
    radius: float = 0.15,
    normal: tuple[float, float, float] = (1.0, 0.5, 0.5),
    omega: float = 2 * math.pi / 5,
    initial_error: float = 0.05,
    **options: Any,
) -> SpatialScenario:
    """A 3-D circle in the comfortable workspace of a shipped robot, started near the tool.

    The arm starts at its home configuration (base at the origin, identity attitude); the
    circle has the given radius and normal, and its first point lies ``initial_error`` from
    the tool along the in-plane axis u (a radial start error, as in spec 5.3):
    ``c = x(q_home) - (R - initial_error) u``, phi0 = 0.

    Parameters
    ----------
    robot : {"satellite_7dof", "satellite_two_arms"}
        For the two-arm tree the right arm's tool is tracked by the right arm's joints, and the
        left arm and boom are held at home.
    controller : SpatialController, optional
        Default :class:`~spacerobot.spatial.control.SpatialCNNL2Controller`.
    uncertainty, delta, seed
        The true plant, see :func:`spatial_true_robot`.
    radius : float
        R, m.
    normal : tuple of 3 floats
        The plane's normal (default tilted, so the circle moves in x, y and z).
    omega : float
        rad/s (default one lap in 5 s).
    initial_error : float
        |x_d(0) - x(0)|, m.
    **options
        Any other :class:`SpatialScenario` field (t_final, dt, task, ...).

    Returns
    -------
    SpatialScenario
    """
    presets = _robot_presets()
    if robot not in presets:
        raise ValueError(f"robot: unknown {robot!r}; choose one of {', '.join(presets)}")
    factory, home, frame, joints = presets[robot]
    nominal: SpatialRobot = factory()
    q0 = nominal.neutral_configuration()
    q0[7:] = home
    probe = SpatialCircle(centre=(0.0, 0.0, 0.0), radius=radius, normal=normal, omega=omega)
    u = probe.in_plane_axes[0]
    x0 = end_effector_pose(nominal, q0, frame=frame)[:3, 3]
    centre = x0 - (radius - initial_error) * u
    reference = dataclasses.replace(probe, centre=_vec3("centre", centre))
    kwargs: dict[str, Any] = {"frame": frame, "task_joints": joints, "name": f"{robot}-circle"}
    kwargs.update(options)
    kwargs.setdefault("initial_condition", SpatialInitialCondition(q0=tuple(q0)))
    return SpatialScenario(
        robot=nominal,
        true_robot=spatial_true_robot(nominal, uncertainty, delta=delta, seed=seed),
        controller=controller or SpatialCNNL2Controller(),
        reference=reference,
        **kwargs,
    )


# --------------------------------------------------------------------------- studies hook

_TOP_KEYS = {
    "kind", "name", "robot", "controller", "true_robot", "reference", "disturbance", "task",
    "frame", "task_joints", "home", "initial_condition", "t_final", "dt", "log_every", "torque_limit",
    "torque_limit_mode", "singularity_threshold", "divergence_limit",
}  # fmt: skip


def _input_error(message: str) -> Exception:
    from spacerobot.config import InputError

    return InputError(message)


def _controller_from(d: Mapping[str, Any]) -> SpatialController:
    c = dict(d)
    kind = c.pop("type", "cnn_l2")
    if kind not in SPATIAL_CONTROLLERS:
        raise ValueError(
            f"controller.type: unknown {kind!r}; choose one of {tuple(SPATIAL_CONTROLLERS)}"
        )
    if kind in ("cnn_l2", "backstepping"):
        if "input_map" in c:
            c["input_map"] = SpatialInputMap(**c["input_map"])
        if kind == "backstepping":
            c.pop("networks", None)
    controller: SpatialController = SPATIAL_CONTROLLERS[kind](**c)
    return controller


def _reference_from(d: Mapping[str, Any], default: SpatialReference) -> SpatialReference:
    r = dict(d)
    kind = r.pop("type", default.name)
    if kind not in SPATIAL_REFERENCES:
        raise ValueError(
            f"reference.type: unknown {kind!r}; choose one of {tuple(SPATIAL_REFERENCES)}"
        )
    if kind == default.name:
        return dataclasses.replace(default, **r)  # type: ignore[type-var]
    return SPATIAL_REFERENCES[kind](**r)


def _disturbance_from(terms: Any, n: int) -> Any:
    """The joint disturbance of a list of term mappings (the scenario files' schema).

    A ``paper``/``visible`` term without ``components`` drives joints 1-3 with the paper's
    three components and no other joint.
    """
    import pydantic

    from spacerobot.config import DisturbanceSpec
    from spacerobot.disturbances import Sum

    if not isinstance(terms, list):
        raise ValueError("disturbance: expected a list of terms")
    items = []
    for term in terms:
        t = dict(term)
        if t.get("type") in ("paper", "visible") and "components" not in t:
            t["components"] = [0, 1, 2, *([-1] * (n - 3))][:n]
        items.append(t)
    try:
        specs = pydantic.TypeAdapter(list[DisturbanceSpec]).validate_python(items)
    except pydantic.ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(x) for x in err["loc"])
        raise ValueError(f"disturbance.{where}: {err['msg']}") from None
    built = [spec.build() for spec in specs]
    for i, d in enumerate(built):
        if np.asarray(d.evaluate(np.zeros(1), n)).shape != (1, n):
            raise ValueError(f"disturbance[{i}]: does not give {n} joint torques")
    return None if not built else built[0] if len(built) == 1 else Sum(terms=tuple(built))


def _plant(nominal: SpatialRobot, spec: Mapping[str, Any]) -> SpatialRobot:
    """The nominal robot with per-body factors or explicit masses and inertias."""
    fm = np.asarray(spec.get("mass_factors", np.ones(nominal.n_bodies)), dtype=float)
    fi = np.asarray(spec.get("inertia_factors", fm), dtype=float)
    for name, f in (("mass_factors", fm), ("inertia_factors", fi)):
        if f.shape != (nominal.n_bodies,) or not (np.isfinite(f).all() and (f > 0).all()):
            raise ValueError(f"true_robot.{name}: expected {nominal.n_bodies} positive numbers")
    masses = np.asarray(spec.get("masses", nominal.masses * fm), dtype=float)
    inertias = np.asarray(spec.get("inertias", nominal.inertias * fi[:, None, None]), dtype=float)
    return dataclasses.replace(
        nominal, masses=masses, inertias=inertias.reshape(nominal.n_bodies, 3, 3)
    )


def spatial_scenario_from_dict(d: Mapping[str, Any]) -> SpatialScenario:
    """Build a :class:`SpatialScenario` from a scenario mapping (as read from TOML).

    The mapping has ``kind = "spatial"`` and optionally: ``robot`` (one of
    :data:`SPATIAL_ROBOTS`, default "satellite_7dof"), ``[controller]`` (``type`` of
    :data:`~spacerobot.spatial.control.SPATIAL_CONTROLLERS` and its gains), ``[true_robot]``
    (``uncertainty``, ``delta``, ``seed``: :func:`spatial_true_robot`; a study writes its run
    seed into ``true_robot.seed``; or per-body ``mass_factors`` and ``inertia_factors``, or
    explicit ``masses`` (n + 1) and ``inertias`` (n + 1 rows of 9)), ``[reference]`` (fields of the robot's default circle of
    :func:`circle_scenario`, or ``type = "point"`` with ``position``), ``[initial_condition]``
    (:class:`SpatialInitialCondition` fields), ``disturbance`` (a list of the scenario files'
    terms: paper, visible, step, sinusoid, noise; a paper term without ``components`` drives
    joints 1 to 3) and the scalar :class:`SpatialScenario` fields.

    Raises
    ------
    spacerobot.config.InputError
        One line naming the field, for any invalid entry.
    """
    unknown = set(d) - _TOP_KEYS
    if unknown:
        raise _input_error(
            f"{sorted(unknown)[0]}: unknown field; allowed: {', '.join(sorted(_TOP_KEYS))}"
        )
    if d.get("kind", "spatial") != "spatial":
        raise _input_error(f"kind: expected 'spatial', got {d.get('kind')!r}")
    try:
        opts = {k: v for k, v in d.items() if k in _TOP_KEYS - {"kind", "robot", "controller",
                "true_robot", "reference", "initial_condition"}}  # fmt: skip
        for key in ("task_joints", "home"):
            if key in opts:
                opts[key] = tuple(opts[key])
        tr = dict(d.get("true_robot", {}))
        keys = ("mass_factors", "inertia_factors", "masses", "inertias")
        factors = {k: tr.pop(k) for k in keys if k in tr}
        base = circle_scenario(
            str(d.get("robot", "satellite_7dof")),
            _controller_from(d.get("controller", {})),
            uncertainty=tr.pop("uncertainty", "ideal" if factors else "paper"),
            delta=float(tr.pop("delta", 0.3)),
            seed=int(tr.pop("seed", 0)),
            **opts,
        )
        if tr:
            raise ValueError(f"true_robot.{sorted(tr)[0]}: unknown field")
        if factors:
            base = dataclasses.replace(base, true_robot=_plant(base.robot, factors))
        ic = d.get("initial_condition")
        changes: dict[str, Any] = {
            "reference": _reference_from(d.get("reference", {}), base.reference),
            "disturbance": _disturbance_from(d.get("disturbance", []), base.robot.n_joints),
        }
        if ic is not None:
            ic_d = dict(ic)
            ic_d.setdefault("q0", base.initial_condition.q0)
            changes["initial_condition"] = SpatialInitialCondition(**ic_d)
        return dataclasses.replace(base, **changes)
    except (TypeError, ValueError) as exc:
        raise _input_error(str(exc).splitlines()[0]) from None


def simulate_spatial_dict(
    d: Mapping[str, Any],
) -> tuple[SpatialClosedLoopResult, dict[str, Any]]:
    """Build, run and describe one spatial scenario mapping: the studies-engine hook.

    Parameters
    ----------
    d : mapping
        A scenario mapping with ``kind = "spatial"`` (see :func:`spatial_scenario_from_dict`).

    Returns
    -------
    result : SpatialClosedLoopResult
        Its ``status``, ``message`` and ``metrics`` are what a study row stores.
    resolved : dict
        :func:`spatial_scenario_to_dict` of the scenario that ran.

    Raises
    ------
    spacerobot.config.InputError
        For an invalid mapping (a study records the run as "invalid").
    """
    scenario = spatial_scenario_from_dict(d)
    return simulate_closed_loop(scenario), spatial_scenario_to_dict(scenario)


def spatial_scenario_to_dict(scenario: SpatialScenario) -> dict[str, Any]:
    """The scenario as plain data (TOML-writable), every default explicit.

    The robot appears by name and the true plant by its masses and inertias, so
    :func:`spatial_scenario_from_dict` of the result builds the same scenario (for the robots
    of :data:`SPATIAL_ROBOTS`).
    """
    s = scenario
    d: dict[str, Any] = {"kind": "spatial", "name": s.name, "robot": s.robot.name}
    d["controller"] = s.controller.to_dict()
    d["true_robot"] = {
        "masses": s.true_robot.masses.tolist(),
        "inertias": s.true_robot.inertias.reshape(-1, 9).tolist(),
    }
    d["reference"] = s.reference.to_dict()
    dist = s.disturbance
    if dist is not None and hasattr(dist, "to_dict"):
        terms = getattr(dist, "terms", (dist,))
        d["disturbance"] = [term.to_dict() for term in terms]
    for field in ("frame", "task", "task_joints", "home", "t_final", "dt", "log_every",
                  "torque_limit", "torque_limit_mode", "singularity_threshold", "divergence_limit"):  # fmt: skip
        value = getattr(s, field)
        if value is not None:
            d[field] = list(value) if isinstance(value, tuple) else value
    ic = s.initial_condition
    d["initial_condition"] = {k: list(v) if isinstance(v, tuple) else v
                              for k, v in dataclasses.asdict(ic).items() if v is not None}  # fmt: skip
    return d
