"""What one closed-loop run is: :class:`Scenario` and :class:`InitialCondition`, for any robot.

A scenario is immutable data: the controller's nominal robot, the true plant, the controller,
the reference, the disturbance and actuator faults, the initial condition, the integration
settings and, for a spatial robot, the task (tool frame, position or pose, the task joints, the
null-space home). The type of the robot (:class:`~spacerobot.planar.model.PlanarRobot` or
:class:`~spacerobot.spatial.model.SpatialRobot`) picks the engine that runs it. All checks
happen here, once, when the scenario is made, including the memory the run will need, so a
scenario that exists can run.

References
----------
Design specification, sections 2.8 (integration) and 5.3 (initial conditions).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from spacerobot import _validate as check
from spacerobot._arrays import MIN_QUATERNION_NORM
from spacerobot.control.controllers import Controller
from spacerobot.disturbances import ActuatorFault, Disturbance
from spacerobot.planar.model import PlanarRobot
from spacerobot.references import Reference

__all__ = ["MAX_RUN_BYTES", "MAX_STEPS", "PAPER_Q0", "TASKS", "InitialCondition", "Scenario"]

PAPER_Q0 = (0.0, 0.0, 0.0, math.pi / 4, 2 * math.pi / 3)
"""The paper robot's start ``[x0, y0, theta0, q1, q2]`` (spec section 5.3)."""
#: Most RK4 steps of one run.
MAX_STEPS = 4_000_000
#: Most memory one run may take for its log and its stage tables, bytes (checked up front).
MAX_RUN_BYTES = 4 * 1024**3
TASKS = {"position": 3, "pose": 6}
"""Spatial task names and their dimension m."""
KINDS = ("matched", "rest", "explicit")


@dataclasses.dataclass(frozen=True)
class InitialCondition:
    """Initial configuration and joint rates (spec section 5.3).

    Parameters
    ----------
    kind : {"matched", "rest", "explicit"}
        "matched": ``qdot_m(0) = q_bar(0)``, the virtual command with W_hat = 0, so z2(0) = 0
        (default; with the controller's k1, 10 for the baselines); "rest": ``qdot_m(0) = 0``;
        "explicit": ``qd_m0`` as given.
    q0 : tuple of float, optional
        Planar robots: ``[x0, y0, theta0, q1..qn]`` (m, rad), default ``[0, 0, 0, pi/4,
        2 pi/3]`` for two joints. Spatial robots: ``[p0 (3), quat0 (x, y, z, w), q_m]``,
        default the base at the origin with identity attitude and the joints at the scenario's
        ``home`` (else zero); the quaternion is renormalised (a zero one is refused).
    qd_m0 : tuple of float, optional
        Joint rates for "explicit", rad/s (m/s for prismatic joints).

    The base velocity always follows from zero total momentum with the TRUE parameters.
    """

    kind: str = "matched"
    q0: tuple[float, ...] | None = None
    qd_m0: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(
                f"initial_condition.kind: unknown {check.shown(self.kind)}; choose matched, rest or explicit"
            )
        for field in ("q0", "qd_m0"):
            value = getattr(self, field)
            if value is not None:
                check.set_field(self, field, _numbers(f"initial_condition.{field}", value))
        if self.kind == "explicit" and self.qd_m0 is None:
            raise ValueError("initial_condition.qd_m0: required when kind = 'explicit'")


def _numbers(field: str, value: Any) -> tuple[float, ...]:
    """A tuple of finite floats (booleans, None and NaN refused), naming ``field``."""
    try:
        items = list(value)
    except TypeError:
        raise ValueError(f"{field}: expected a list of numbers, got {check.shown(value)}") from None
    return tuple(check.finite(field, v, refuse_nan=True) for v in items)


@dataclasses.dataclass(frozen=True)
class Scenario:
    """Everything one closed-loop run needs; vary it with ``dataclasses.replace``.

    Parameters
    ----------
    robot : PlanarRobot or SpatialRobot
        The nominal model the controller uses (Table 1 for the paper).
    true_robot : PlanarRobot or SpatialRobot
        The plant that is simulated (spec section 2.7): the same kind and structure.
    controller : Controller
    reference : Reference
        Planar references for planar robots, 3-D ones for spatial robots.
    disturbance : Disturbance or None
        Joint-space disturbance torque tau_d(t), N m.
    faults : tuple of ActuatorFault
        Loss of effectiveness and bias per joint.
    initial_condition : InitialCondition
    t_final : float
        Duration, s (spec: 20).
    dt : float
        The integrator's (RK4) step, s (spec: 1e-3); the controller runs continuously, at
        every integrator stage, whatever dt is.
    log_every : int
        Log every this many steps (spec: 10).
    torque_limit : float or None
        |tau_i| limit in N m; None for no limit.
    torque_limit_mode : {"saturate", "abort"}
        Saturate the command, or stop the run with status "torque_limit".
    singularity_threshold : float
        Stop with status "singularity" when the manipulability of the nominal J0 falls below it:
        |det J_G0| for planar robots (spec 7, item 24), its smallest singular value for
        spatial ones.
    divergence_limit : float
        Stop with status "diverged" when |z1| exceeds it, m.
    log_theta, log_weights : bool
        Planar robots: also log the basis Theta (needed for gamma*_LS) and every weight entry
        (Fig. 4).
    name : str
    frame : str, optional
        Spatial robots: the tracked tool frame; default the robot's first end-effector.
    task : {"position", "pose"}
        Spatial robots: track the tool position (m = 3), or position and attitude (m = 6,
        attitude error e_R to ``desired_attitude``).
    task_joints : tuple of int, optional
        Spatial robots: joint indices (0-based) that serve the task; the others are held at
        ``home`` by the null-space term. Default all joints.
    home : tuple of float, optional
        Spatial robots: q_home of the null-space term (rad); default the initial joints.
    desired_attitude : tuple of 9 floats, optional
        Spatial pose task: R_d row-major; default the initial tool attitude.
    """

    robot: Any
    true_robot: Any
    controller: Controller
    reference: Reference
    disturbance: Disturbance | None = None
    faults: tuple[ActuatorFault, ...] = ()
    initial_condition: InitialCondition = dataclasses.field(default_factory=InitialCondition)
    t_final: float = 20.0
    dt: float = 1e-3
    log_every: int = 10
    torque_limit: float | None = None
    torque_limit_mode: str = "saturate"
    singularity_threshold: float = 1e-3
    divergence_limit: float = 10.0
    log_theta: bool = True
    log_weights: bool = False
    name: str = "scenario"
    frame: str | None = None
    task: str = "position"
    task_joints: tuple[int, ...] | None = None
    home: tuple[float, ...] | None = None
    desired_attitude: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        _validate_common(self)
        if self.kind == "planar":
            _validate_planar(self)
        else:
            _validate_spatial(self)
        _check_memory(self)
        q0 = _start(self)
        if q0 != self.initial_condition.q0:
            check.set_field(
                self, "initial_condition", dataclasses.replace(self.initial_condition, q0=q0)
            )

    @property
    def kind(self) -> str:
        """ "planar" or "spatial", from the type of the robot."""
        return "planar" if isinstance(self.robot, PlanarRobot) else "spatial"

    @property
    def n_steps(self) -> int:
        """Number of RK4 steps."""
        return round(self.t_final / self.dt)

    @property
    def task_dim(self) -> int:
        """m, the task dimension: 2 in the plane, 3 (position) or 6 (pose) in space."""
        return 2 if self.kind == "planar" else TASKS[self.task]


# --------------------------------------------------------------------------- checks


def _validate_common(s: Scenario) -> None:
    from spacerobot.spatial.model import SpatialRobot

    if not isinstance(s.robot, PlanarRobot | SpatialRobot):
        raise ValueError(
            f"robot: expected a PlanarRobot or a SpatialRobot, got {check.shown(s.robot)}"
        )
    if type(s.true_robot) is not type(s.robot):
        raise ValueError("true_robot: must be the same kind of robot as robot")
    if not isinstance(s.controller, Controller):
        raise ValueError(f"controller: expected a controller, got {check.shown(s.controller)}")
    if not isinstance(s.reference, Reference):
        raise ValueError(f"reference: expected a reference, got {check.shown(s.reference)}")
    for field in ("t_final", "dt", "singularity_threshold", "divergence_limit"):
        v = getattr(s, field)
        x = check.finite(field, v, refuse_nan=True)
        if not x > 0:
            raise ValueError(f"{field}: must be a positive finite number, got {check.shown(v)}")
        check.set_field(s, field, x)  # a plain float, whatever number was given
    if s.dt > s.t_final:
        raise ValueError(f"dt: the step {s.dt} s is longer than t_final = {s.t_final} s")
    ratio = s.t_final / s.dt
    if not ratio <= MAX_STEPS:
        raise ValueError(
            f"dt: t_final / dt = {ratio:.3g} steps, more than {MAX_STEPS:,}; "
            "take a larger step or a shorter run"
        )
    steps = round(ratio)
    if abs(ratio - steps) > 1e-9 * ratio:
        raise ValueError(f"dt: t_final = {s.t_final} s is not a whole number of {s.dt} s steps")
    check.set_field(s, "log_every", check.integer("log_every", s.log_every))
    if not 1 <= s.log_every <= max(steps, 1):
        raise ValueError(
            f"log_every: must be an integer from 1 to the number of steps ({steps}), got {check.shown(s.log_every)}"
        )
    if s.torque_limit is not None:
        if not check.finite("torque_limit", s.torque_limit) > 0:
            raise ValueError(f"torque_limit: must be positive (or none), got {s.torque_limit}")
        check.set_field(s, "torque_limit", check.number("torque_limit", s.torque_limit))
    if s.torque_limit_mode not in ("saturate", "abort"):
        raise ValueError(
            f"torque_limit_mode: choose 'saturate' or 'abort', got {check.shown(s.torque_limit_mode)}"
        )
    if not isinstance(s.initial_condition, InitialCondition):
        raise ValueError(
            f"initial_condition: expected an InitialCondition, got {check.shown(s.initial_condition)}"
        )
    n = s.robot.n_joints
    qd_m0 = s.initial_condition.qd_m0
    if qd_m0 is not None and len(qd_m0) != n:
        raise ValueError(f"initial_condition.qd_m0: needs {n} joint rates, got {len(qd_m0)}")
    for i, f in enumerate(s.faults):
        if not isinstance(f, ActuatorFault):
            raise ValueError(f"faults[{i}]: expected an ActuatorFault, got {check.shown(f)}")
        if not 0 <= f.joint < n:
            raise ValueError(f"faults[{i}].joint: {f.joint} is not a joint index in 0..{n - 1}")


def _validate_planar(s: Scenario) -> None:
    from spacerobot.planar.layout import check_controller

    n = s.robot.n_joints
    if s.true_robot.n_joints != n:
        raise ValueError(f"true_robot: has {s.true_robot.n_joints} joints, robot has {n}")
    if n < 2:
        raise ValueError("robot: end-effector tracking in the plane needs at least 2 joints")
    check_controller(s.controller)
    if s.reference.dim != 2:
        raise ValueError(
            f"reference: a planar robot needs a planar reference, got {check.shown(s.reference.name)}"
        )
    for field in ("frame", "task_joints", "home", "desired_attitude"):
        if getattr(s, field) is not None:
            raise ValueError(f"{field}: applies to spatial robots only; leave it out")
    if s.task != "position":
        raise ValueError("task: applies to spatial robots only; leave it out")
    q0 = s.initial_condition.q0
    if q0 is None:
        if n != 2:
            raise ValueError(
                f"initial_condition.q0: required for a {n}-joint robot ({3 + n} values "
                f"[x0, y0, theta0, q1..q{n}])"
            )
    elif len(q0) != 3 + n:
        raise ValueError(
            f"initial_condition.q0: needs {3 + n} values [x0, y0, theta0, q1..q{n}], got {len(q0)}"
        )


def _validate_spatial(s: Scenario) -> None:
    from spacerobot.spatial.layout import check_controller

    n = s.robot.n_joints
    if (
        s.true_robot.n_joints != n
        or s.true_robot.parents != s.robot.parents
        or s.true_robot.mimic != s.robot.mimic
    ):
        raise ValueError("true_robot: must have the nominal robot's tree (and its mimic joints)")
    check_controller(s.controller)
    s.robot.frame_id(s.frame)
    if s.task not in TASKS:
        raise ValueError(f"task: unknown {check.shown(s.task)}; choose one of {tuple(TASKS)}")
    if s.reference.dim != 3:
        raise ValueError(
            f"reference: a spatial robot needs a 3-D reference, got {check.shown(s.reference.name)}"
        )
    if s.task_joints is not None:
        try:
            tj = tuple(check.index("task_joints", j) for j in s.task_joints)
        except TypeError:
            raise ValueError(
                f"task_joints: expected joint indices, got {check.shown(s.task_joints)}"
            ) from None
        if not tj or len(set(tj)) != len(tj) or not all(0 <= j < n for j in tj):
            raise ValueError(f"task_joints: expected distinct joint indices in 0..{n - 1}")
        if len(tj) < s.task_dim:
            raise ValueError(f"task_joints: the {s.task} task needs at least {s.task_dim} joints")
        check.set_field(s, "task_joints", tj)
    for field, size in (("home", n), ("desired_attitude", 9)):
        value = getattr(s, field)
        if value is not None:
            tup = _numbers(field, value)
            if len(tup) != size:
                raise ValueError(f"{field}: expected {size} finite numbers, got {len(tup)}")
            check.set_field(s, field, tup)
    if s.desired_attitude is not None and s.task != "pose":
        raise ValueError('desired_attitude: applies to the pose task only; set task = "pose"')
    if s.desired_attitude is not None:
        check.rotation("desired_attitude", s.desired_attitude)
    q0 = s.initial_condition.q0
    if q0 is not None:
        if len(q0) != s.robot.nq:
            raise ValueError(f"initial_condition.q0: needs {s.robot.nq} values, got {len(q0)}")
        norm = math.sqrt(sum(v * v for v in q0[3:7]))
        if not norm >= MIN_QUATERNION_NORM:
            raise ValueError(
                f"initial_condition.q0: the base quaternion q0[3:7] is zero (norm {norm:.3g}); "
                "give a unit quaternion (x, y, z, w), e.g. [0, 0, 0, 1]"
            )
    if s.log_weights:
        raise ValueError("log_weights: applies to planar robots only; leave it out")


def _start(s: Scenario) -> tuple[float, ...]:
    """The initial configuration with the defaults filled in (and a unit base quaternion)."""
    q0 = s.initial_condition.q0
    if s.kind == "planar":
        return PAPER_Q0 if q0 is None else q0
    if q0 is None:
        from spacerobot.spatial.closed_form import start_configuration

        return start_configuration(
            s.robot, s.home, frame=s.frame, task_joints=s.task_joints,
            threshold=s.singularity_threshold,
        )[0]  # fmt: skip
    import numpy as np

    arr = np.array(q0)
    arr[3:7] /= np.linalg.norm(arr[3:7])
    return tuple(float(v) for v in arr)


def _check_memory(s: Scenario) -> None:
    """Refuse a run whose log and stage tables would not fit, before anything is allocated."""
    n = s.robot.n_joints
    if s.kind == "planar":
        from spacerobot.planar import layout

        L = layout.network_size(s.controller, n)
        width = layout.log_layout(n, L, s.log_theta and L > 0, s.log_weights and L > 0)[2]
        table = 4 * 2 + 3 * n
    else:
        from spacerobot.spatial import layout as spatial_layout

        width = spatial_layout.log_width(n, s.task_dim)
        table = 4 * 3 + 3 * n
    rows = s.n_steps // s.log_every + 1
    need = 8 * (rows * width + (2 * s.n_steps + 1) * table)
    if need > MAX_RUN_BYTES:
        raise ValueError(
            f"log_every: the run would need {need / 1024**3:.1f} GiB for its log ({rows:,} samples "
            f"x {width} columns) and tables, more than {MAX_RUN_BYTES / 1024**3:.0f} GiB; log less "
            "often (a larger log_every), or shorten the run"
        )
