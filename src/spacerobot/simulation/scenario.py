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
Design notes (``docs/design.md``), sections 2.8 (integration) and 5.3 (initial conditions).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from spacerobot import _validate as check
from spacerobot.actuation import (
    ACTUATIONS,
    BASE_CONTROLLERS,
    BaseActuation,
    BaseController,
    FreeFloating,
    check_base,
)
from spacerobot.control.controllers import Controller
from spacerobot.disturbances import ActuatorFault, Disturbance
from spacerobot.engines import Engine, engine_for
from spacerobot.references import Reference
from spacerobot.simulation import sampling as _sampling
from spacerobot.simulation.sampling import Sampling

__all__ = [
    "MAX_RUN_BYTES",
    "MAX_STEPS",
    "TASKS",
    "InitialCondition",
    "Scenario",
    "check_memory",
    "numbers",
]
#: Most RK4 steps of one run.
MAX_STEPS = 4_000_000
#: Most memory one run may take for its log and its stage tables, bytes (checked up front).
MAX_RUN_BYTES = 4 * 1024**3
TASKS = {"position": 3, "pose": 6}
"""Spatial task names and their dimension m."""
KINDS = ("matched", "rest", "explicit")


@dataclasses.dataclass(frozen=True)
class InitialCondition:
    """Initial configuration and joint rates (design notes section 5.3).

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
                check.set_field(self, field, numbers(f"initial_condition.{field}", value))
        if self.kind == "explicit" and self.qd_m0 is None:
            raise ValueError("initial_condition.qd_m0: required when kind = 'explicit'")


def numbers(field: str, value: Any) -> tuple[float, ...]:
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
        The plant that is simulated (design notes section 2.7): the same kind and structure.
    controller : Controller
    reference : Reference
        Planar references for planar robots, 3-D ones for spatial robots.
    disturbance : Disturbance or None
        Joint-space disturbance torque tau_d(t), N m.
    faults : tuple of ActuatorFault
        Loss of effectiveness and bias per joint.
    initial_condition : InitialCondition
    t_final : float
        Duration, s (design notes: 20).
    dt : float
        The integrator's (RK4) step, s (design notes: 1e-3); the controller runs continuously, at
        every integrator stage, whatever dt is.
    log_every : int
        Log every this many steps (design notes: 10).
    torque_limit : float or None
        |tau_i| limit in N m; None for no limit.
    torque_limit_mode : {"saturate", "abort"}
        Saturate the command, or stop the run with status "torque_limit".
    singularity_threshold : float
        Stop with status "singularity" when the manipulability of the nominal J0 falls below it:
        |det J_G0| for planar robots (design notes section 7, item 24), its smallest singular value for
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
    sampling : Sampling, optional
        The controller's rate, delay, sensor noise and quantisation
        (:class:`~spacerobot.simulation.sampling.Sampling`); None (default) runs it
        continuously, at every RK4 stage on the true state. ``dt`` is the integrator's step
        either way.
    base_actuation : FreeFloating, BaseWrench, ReactionWheels or Thrusters
        What acts on the base (:mod:`spacerobot.actuation`); default
        :class:`~spacerobot.FreeFloating`, nothing (the free-floating robot).
    base_controller : AttitudeHold, PoseHold or None
        How the base is held through its actuation (:mod:`spacerobot.control.base`); None
        (default): not at all. With a hold, the arm's controller uses the task Jacobian and the
        reduced dynamics of the arm on the held base.

    Attributes
    ----------
    start_note : str or None
        Set by the engine: one line saying how it chose a default start (e.g. bent away from
        a singular zero configuration), or None.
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
    sampling: Sampling | None = None
    base_actuation: BaseActuation = dataclasses.field(default_factory=FreeFloating)
    base_controller: BaseController | None = None
    start_note: str | None = dataclasses.field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        engine = _validate_common(self)
        engine.check(self)
        q0, note = engine.start(self)
        if q0 != self.initial_condition.q0:
            check.set_field(
                self, "initial_condition", dataclasses.replace(self.initial_condition, q0=q0)
            )
        check.set_field(self, "start_note", note)

    @property
    def kind(self) -> str:
        """ "planar" or "spatial", from the type of the robot (its engine's kind)."""
        return engine_for(self.robot).KIND

    @property
    def n_steps(self) -> int:
        """Number of RK4 steps."""
        return round(self.t_final / self.dt)

    @property
    def task_dim(self) -> int:
        """m, the task dimension: 2 in the plane, 3 (position) or 6 (pose) in space."""
        return 2 if self.kind == "planar" else TASKS[self.task]


# --------------------------------------------------------------------------- checks


def _validate_common(s: Scenario) -> Engine:
    """The checks every engine shares; returns the engine of the scenario's robot."""
    engine = engine_for(s.robot)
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
    _sampling.check(s.sampling, s.dt)
    if not isinstance(s.base_actuation, tuple(ACTUATIONS.values())):
        raise ValueError(
            "base_actuation: expected FreeFloating, BaseWrench, ReactionWheels or Thrusters, "
            f"got {check.shown(s.base_actuation)}"
        )
    if s.base_controller is not None and not isinstance(
        s.base_controller, tuple(BASE_CONTROLLERS.values())
    ):
        raise ValueError(
            "base_controller: expected AttitudeHold, PoseHold or None, got "
            f"{check.shown(s.base_controller)}"
        )
    check_base(s.base_actuation, s.base_controller, engine.KIND)
    n = s.robot.n_joints
    qd_m0 = s.initial_condition.qd_m0
    if qd_m0 is not None and len(qd_m0) != n:
        raise ValueError(f"initial_condition.qd_m0: needs {n} joint rates, got {len(qd_m0)}")
    for i, f in enumerate(s.faults):
        if not isinstance(f, ActuatorFault):
            raise ValueError(f"faults[{i}]: expected an ActuatorFault, got {check.shown(f)}")
        if not 0 <= f.joint < n:
            raise ValueError(f"faults[{i}].joint: {f.joint} is not a joint index in 0..{n - 1}")
    return engine


def check_memory(s: Scenario, width: int, table: int) -> None:
    """Refuse a run whose log (``width`` columns a sample) and stage tables (``table``
    columns a stage) would not fit, before anything is allocated (an engine's check)."""
    rows = s.n_steps // s.log_every + 1
    need = 8 * (rows * width + (2 * s.n_steps + 1) * table)
    if need > MAX_RUN_BYTES:
        raise ValueError(
            f"log_every: the run would need {need / 1024**3:.1f} GiB for its log ({rows:,} samples "
            f"x {width} columns) and tables, more than {MAX_RUN_BYTES / 1024**3:.0f} GiB; log less "
            "often (a larger log_every), or shorten the run"
        )
