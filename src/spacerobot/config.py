"""Scenario files: a validated TOML schema that resolves to a :class:`Scenario`.

Every field carries its unit, default and the paper's symbol in its description, so
``spacerobot schema`` documents the format. Bad input raises :class:`InputError` with one line
naming the file, the field, what is wrong and how to fix it.

Example
-------
.. code-block:: toml

    name = "C1"
    t_final = 20.0          # s
    [controller]
    type = "cnn_l2"
    k1 = 10.0
    [reference]
    type = "circle"         # the paper's CoM-centred circle
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import pydantic
from pydantic import BaseModel, ConfigDict, Field

from spacerobot import dynamics
from spacerobot._errors import InputError
from spacerobot._toml import read_toml
from spacerobot.control.controllers import CNNL2Controller, ComputedTorque, Controller, TaskSpacePD
from spacerobot.control.inputs import InputMap
from spacerobot.disturbances import (
    ActuatorFault,
    Disturbance,
    Noise,
    PaperDisturbance,
    Sinusoid,
    Step,
    Sum,
)
from spacerobot.references import Circle, Line, Lissajous, PointToPoint, Reference
from spacerobot.robot import PlanarRobot, paper2015, planar_robot
from spacerobot.simulation.closed_loop import PAPER_Q0, InitialCondition, Scenario
from spacerobot.uncertainty import true_robot

__all__ = [
    "InputError",
    "ScenarioFile",
    "load_scenario",
    "resolve",
    "scenario_from_dict",
    "scenario_to_dict",
]

ROBOT_PRESETS = {"paper2015": paper2015}


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=False)

    @pydantic.model_validator(mode="before")
    @classmethod
    def _no_bool_numbers(cls, data: Any) -> Any:
        """TOML's true/false is not a number (pydantic would read it as 1/0)."""
        if not isinstance(data, dict):
            return data
        for name, value in data.items():
            field = cls.model_fields.get(name)
            if field is None or name == "type" or "bool" in str(field.annotation):
                continue
            items = value if isinstance(value, list) else [value]
            if any(isinstance(v, bool) for v in items):
                raise ValueError(f"{name}: expected a number or text, got a boolean")
        return data
        items = value if isinstance(value, list) else [value]
        if any(isinstance(v, bool) for v in items):
            raise ValueError("expected a number or text, got a boolean")
        return value


FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
# sanity bounds on physical sizes: beyond them the arithmetic overflows, not the physics
Mass = Annotated[float, Field(gt=0, le=1e9, allow_inf_nan=False)]
Length = Annotated[float, Field(ge=0, le=1e4, allow_inf_nan=False)]
Rate = Annotated[float, Field(ge=-1e4, le=1e4, allow_inf_nan=False)]
Size = Annotated[float, Field(gt=0, le=1e4, allow_inf_nan=False)]
Point = tuple[FiniteFloat, FiniteFloat]


class RobotSpec(_Model):
    """The nominal robot the controller uses: a preset, or numbers (SI units)."""

    preset: Literal["paper2015"] | None = Field(
        "paper2015",
        description="Named robot; 'paper2015' is Table 1 with b0 = 0.5 m. Ignored when numbers are given.",
    )
    base_mass: Mass | None = Field(None, description="m0, base mass, kg (Table 1: 40).")
    base_inertia: Mass | None = Field(
        None, description="I0, base inertia about its CoM, kg m^2 (Table 1: 6.667)."
    )
    b0: Length | None = Field(
        None, description="b0, base CoM to joint 1 along the base x-axis, m (spec decision: 0.5)."
    )
    link_masses: list[Mass] | None = Field(
        None, description="m_i, link masses, kg (Table 1: [3, 4])."
    )
    link_inertias: list[Mass] | None = Field(
        None, description="I_i, link inertias about their CoMs, kg m^2 (Table 1: [0.25, 0.333])."
    )
    a: list[Length] | None = Field(
        None, description="a_i, joint i to CoM of link i, m (Table 1: [0.5, 0.5])."
    )
    b: list[Length] | None = Field(
        None,
        description="b_i, CoM of link i to joint i+1 or the end-effector, m (Table 1: [0.5, 0.5]).",
    )
    mount_angle: FiniteFloat = Field(
        0.0, description="Joint-1 zero direction from the base x-axis, rad (default 0)."
    )

    def build(self) -> PlanarRobot:
        numbers = ("base_mass", "base_inertia", "b0", "link_masses", "link_inertias", "a", "b")
        given = [f for f in numbers if getattr(self, f) is not None]
        if not given:
            robot = ROBOT_PRESETS[self.preset or "paper2015"]()
            return robot if self.mount_angle == 0 else planar_robot(
                robot.base_mass, robot.base_inertia, robot.b0, robot.link_masses,
                robot.link_inertias, robot.a, robot.b, mount_angle=self.mount_angle,
            )  # fmt: skip
        missing = [f for f in numbers if getattr(self, f) is None]
        if missing:
            raise InputError(
                f"robot.{missing[0]}: missing; give all of {', '.join(numbers)} or only a preset"
            )
        return planar_robot(
            self.base_mass, self.base_inertia, self.b0, self.link_masses, self.link_inertias,  # type: ignore[arg-type]
            self.a, self.b, mount_angle=self.mount_angle,  # type: ignore[arg-type]
        )  # fmt: skip


class TrueRobotSpec(RobotSpec):
    """The simulated plant: an uncertainty preset applied to the nominal robot, or numbers."""

    preset: Literal["paper2015"] | None = Field(
        None,
        description="Named robot (only with explicit numbers absent and uncertainty = 'none').",
    )
    uncertainty: Literal["paper", "pert30", "random", "ideal", "com_offset", "none"] = Field(
        "paper",
        description="Spec 2.7: 'paper' (m0,I0 x0.9; link 1 x1.1; link 2 x1.3), 'pert30', 'random' (x U(1-delta,1+delta)), 'ideal' (p_true = p_nom), 'com_offset' (a_i perturbed, L_i kept), 'none' (use the numbers or preset given here).",
    )
    delta: Annotated[float, Field(ge=0, lt=1)] = Field(
        0.3, description="delta, relative half-width of 'random' and 'com_offset' (spec: 0.3)."
    )
    seed: Annotated[int, Field(ge=0)] = Field(0, description="Seed of the random presets.")

    def build_true(self, nominal: PlanarRobot) -> PlanarRobot:
        if self.uncertainty == "none":
            return self.build()
        return true_robot(nominal, self.uncertainty, delta=self.delta, seed=self.seed)


class InputMapSpec(_Model):
    """The Chebyshev networks' input X (spec 2.3)."""

    kind: Literal["velocity_free", "velocity"] = Field(
        "velocity_free",
        description="'velocity_free' (default, 18 channels for n = 2) or 'velocity' (needs derivative = 'filter').",
    )
    z1_scale: PositiveFloat = Field(0.1, description="Scale of tanh(z1 / s), m (spec: 0.1).")
    qd_scale: PositiveFloat = Field(
        1.0, description="Joint-rate scale of the 'velocity' map, rad/s."
    )
    z1d_scale: PositiveFloat = Field(
        0.5, description="Velocity-error scale of the 'velocity' map, m/s."
    )
    centre: Point | None = Field(
        None, description="c, centre used to scale positions, m (default: the reference's)."
    )
    radius: PositiveFloat | None = Field(
        None, description="R, position scale, m (default: the reference's)."
    )
    speed: PositiveFloat | None = Field(
        None, description="R omega, velocity scale, m/s (default: the reference's)."
    )


class CNNSpec(_Model):
    """The paper's adaptive backstepping law with Chebyshev networks (eqs. 8-18)."""

    type: Literal["cnn_l2", "backstepping"] = Field(
        "cnn_l2", description="'cnn_l2', or 'backstepping' (the same law with W_hat = 0)."
    )
    k1: PositiveFloat = Field(10.0, description="k1, eq. (11) (Table 1: 10).")
    k2: PositiveFloat = Field(5.0, description="k2, eq. (16) (Table 1: 5).")
    eta1: Annotated[float, Field(ge=0)] = Field(
        0.5, description="eta1, leakage of eq. (17) (Table 1: 0.5)."
    )
    eta2: Annotated[float, Field(ge=0)] = Field(
        0.7, description="eta2, leakage of eq. (18) (Table 1: 0.7)."
    )
    xi1: PositiveFloat = Field(0.3, description="xi1, adaptation of eq. (17) (Table 1: 0.3).")
    xi2: PositiveFloat = Field(0.5, description="xi2, adaptation of eq. (18) (Table 1: 0.5).")
    rho1: Annotated[float, Field(ge=0)] = Field(
        2.2, description="varrho1 ('rho1' in Table 1), eq. (16) (Table 1: 2.2)."
    )
    order: Annotated[int, Field(ge=1, le=12)] = Field(
        3, description="N, Chebyshev order, eqs. (5)-(6) (paper: 3)."
    )
    derivative: Literal["analytic", "filter"] = Field(
        "analytic", description="dq_bar/dt: 'analytic' (option A) or 'filter' (option B), spec 2.5."
    )
    filter_time: PositiveFloat = Field(0.01, description="tau_f of option B, s (spec: 0.01).")
    input_map: InputMapSpec = Field(default_factory=InputMapSpec, description="Network input X.")

    def build(self) -> Controller:
        return CNNL2Controller(
            k1=self.k1, k2=self.k2, eta1=self.eta1, eta2=self.eta2, xi1=self.xi1, xi2=self.xi2,
            rho1=self.rho1, order=self.order, networks=self.type == "cnn_l2",
            derivative=self.derivative, filter_time=self.filter_time,
            input_map=InputMap(**self.input_map.model_dump()),
        )  # fmt: skip


class PDSpec(_Model):
    """Task-space PD through the generalized Jacobian: tau = J0^T (-kp z1 - kd z1dot)."""

    type: Literal["pd"] = Field(description="'pd': the task-space PD baseline.")
    kp: PositiveFloat = Field(200.0, description="Stiffness, N/m.")
    kd: PositiveFloat = Field(40.0, description="Damping, N s/m.")

    def build(self) -> Controller:
        return TaskSpacePD(kp=self.kp, kd=self.kd)


class CTSpec(_Model):
    """Nominal-model computed torque through J0 and M0."""

    type: Literal["computed_torque"] = Field(
        description="'computed_torque': the computed-torque baseline."
    )
    kp: PositiveFloat = Field(100.0, description="1/s^2.")
    kd: PositiveFloat = Field(20.0, description="1/s.")

    def build(self) -> Controller:
        return ComputedTorque(kp=self.kp, kd=self.kd)


class CircleSpec(_Model):
    """A circle; by default the paper's (spec 5.3): centred on the system CoM, R = 1 m, 10 s a lap."""

    type: Literal["circle"] = Field("circle", description="'circle' (the default reference).")
    centre: Point | Literal["paper"] = Field("paper", description="c, m; 'paper' = r_G(q0; p_nom).")
    radius: Size = Field(1.0, description="R, m (paper: 1).")
    omega: Rate = Field(
        2 * math.pi / 10, description="omega, rad/s (spec: 2 pi / 10, counter-clockwise)."
    )
    phase: FiniteFloat | Literal["paper"] = Field(
        "paper", description="phi0, rad; 'paper' = the direction of x(0) from c."
    )

    def build(self, robot: PlanarRobot, q0: tuple[float, ...]) -> Reference:
        paper = Circle.paper(robot, q0)
        centre = paper.centre if self.centre == "paper" else self.centre
        phase = paper.phase if self.phase == "paper" else self.phase
        return Circle(centre=centre, radius=self.radius, omega=self.omega, phase=phase)


class LineSpec(_Model):
    """A straight line with a quintic rest-to-rest time law."""

    type: Literal["line"] = Field(description="'line': a straight line.")
    start: Point = Field(description="Start point, m.")
    end: Point = Field(description="End point, m.")
    duration: PositiveFloat = Field(description="Travel time, s.")
    t_start: Annotated[float, Field(ge=0)] = Field(0.0, description="Departure time, s.")

    def build(self, robot: PlanarRobot, q0: tuple[float, ...]) -> Reference:
        return Line(start=self.start, end=self.end, duration=self.duration, t_start=self.t_start)


class PointToPointSpec(_Model):
    """Quintic rest-to-rest segments through waypoints."""

    type: Literal["point_to_point"] = Field(description="'point_to_point': point-to-point moves.")
    waypoints: list[Point] = Field(min_length=2, description="Waypoints, m.")
    segment_time: PositiveFloat = Field(description="Time per segment, s.")
    dwell: Annotated[float, Field(ge=0)] = Field(0.0, description="Rest at each waypoint, s.")

    def build(self, robot: PlanarRobot, q0: tuple[float, ...]) -> Reference:
        return PointToPoint(
            waypoints=tuple(self.waypoints), segment_time=self.segment_time, dwell=self.dwell
        )


class LissajousSpec(_Model):
    """x = cx + ax sin(wx t + px), y = cy + ay sin(wy t + py)."""

    type: Literal["lissajous"] = Field(description="'lissajous': a Lissajous figure.")
    centre: Point = Field(description="Centre, m.")
    amplitude: tuple[Size, Size] = Field(description="(ax, ay), m.")
    frequency: tuple[Rate, Rate] = Field(description="(wx, wy), rad/s.")
    phase: tuple[FiniteFloat, FiniteFloat] = Field((math.pi / 2, 0.0), description="(px, py), rad.")

    def build(self, robot: PlanarRobot, q0: tuple[float, ...]) -> Reference:
        return Lissajous(
            centre=self.centre, amplitude=self.amplitude, frequency=self.frequency, phase=self.phase
        )


class PaperDisturbanceSpec(_Model):
    """The paper's tau_d = a [2 sin(nc t), cos(2 nc t), -4 sin(nc t)] (Table 1)."""

    type: Literal["paper", "visible"] = Field(
        description="'paper' (a = 0.01, nc = 0.02) or 'visible' (a = 5, nc = 2, spec 5.2)."
    )
    amplitude: PositiveFloat | None = Field(None, description="a, N m.")
    frequency: PositiveFloat | None = Field(None, description="n_c, rad/s.")
    components: list[Annotated[int, Field(ge=-1, le=2)]] = Field(
        [0, 1], description="Component of the paper's 3-vector driving each joint (-1: none)."
    )

    def build(self) -> Disturbance:
        base = PaperDisturbance() if self.type == "paper" else PaperDisturbance.visible()
        return PaperDisturbance(
            amplitude=self.amplitude or base.amplitude, frequency=self.frequency or base.frequency,
            components=tuple(self.components),
        )  # fmt: skip


class StepSpec(_Model):
    """A torque step on one joint."""

    type: Literal["step"] = Field(description="'step': a torque step.")
    joint: Annotated[int, Field(ge=0)] = Field(description="Joint index, from 0.")
    time: Annotated[float, Field(ge=0)] = Field(description="Step time, s.")
    magnitude: FiniteFloat = Field(description="Torque, N m.")

    def build(self) -> Disturbance:
        return Step(joint=self.joint, time=self.time, magnitude=self.magnitude)


class SinusoidSpec(_Model):
    """amplitude sin(frequency t + phase) on one joint."""

    type: Literal["sinusoid"] = Field(description="'sinusoid': a sinusoidal torque.")
    joint: Annotated[int, Field(ge=0)] = Field(description="Joint index, from 0.")
    amplitude: FiniteFloat = Field(description="N m.")
    frequency: FiniteFloat = Field(description="rad/s.")
    phase: FiniteFloat = Field(0.0, description="rad.")

    def build(self) -> Disturbance:
        return Sinusoid(
            joint=self.joint, amplitude=self.amplitude, frequency=self.frequency, phase=self.phase
        )


class NoiseSpec(_Model):
    """Zero-order-held Gaussian torque noise, deterministic for a seed."""

    type: Literal["noise"] = Field(description="'noise': held Gaussian noise.")
    std: Annotated[float, Field(ge=0)] | list[Annotated[float, Field(ge=0)]] = Field(
        description="Standard deviation, N m (one, or one per joint)."
    )
    sample_time: PositiveFloat = Field(0.01, description="Hold time, s.")
    seed: Annotated[int, Field(ge=0)] = Field(0, description="Seed.")

    def build(self) -> Disturbance:
        std = tuple(self.std) if isinstance(self.std, list) else self.std
        return Noise(std=std, sample_time=self.sample_time, seed=self.seed)


DisturbanceSpec = Annotated[
    PaperDisturbanceSpec | StepSpec | SinusoidSpec | NoiseSpec, Field(discriminator="type")
]
ControllerSpec = Annotated[CNNSpec | PDSpec | CTSpec, Field(discriminator="type")]
ReferenceSpec = Annotated[
    CircleSpec | LineSpec | PointToPointSpec | LissajousSpec, Field(discriminator="type")
]


def _paper_disturbance() -> list[PaperDisturbanceSpec | StepSpec | SinusoidSpec | NoiseSpec]:
    return [PaperDisturbanceSpec(type="paper")]


class FaultSpec(_Model):
    """Actuator fault: from ``start`` the joint delivers effectiveness * tau + bias."""

    joint: Annotated[int, Field(ge=0)] = Field(description="Joint index, from 0.")
    start: Annotated[float, Field(ge=0)] = Field(description="Onset, s.")
    effectiveness: Annotated[float, Field(ge=0, le=1)] = Field(
        1.0, description="Loss of effectiveness factor in [0, 1]."
    )
    bias: FiniteFloat = Field(0.0, description="Bias torque, N m.")
    end: Annotated[float, Field(gt=0)] = Field(
        math.inf, description="End of the fault, s (default: never)."
    )


class InitialConditionSpec(_Model):
    """Initial configuration and joint rates (spec 5.3)."""

    kind: Literal["matched", "rest", "explicit"] = Field(
        "matched", description="'matched' (z2(0) = 0), 'rest' (qdot = 0) or 'explicit' (qd_m0)."
    )
    q0: list[FiniteFloat] = Field(
        list(PAPER_Q0),
        description="[x0, y0, theta0, q1..qn], m and rad (spec: [0, 0, 0, pi/4, 2 pi/3]).",
    )
    qd_m0: list[FiniteFloat] | None = Field(None, description="Joint rates for 'explicit', rad/s.")


class LimitsSpec(_Model):
    """Runtime guards."""

    torque_limit: PositiveFloat | None = Field(
        None, description="|tau_i| limit, N m (default: none)."
    )
    torque_limit_mode: Literal["saturate", "abort"] = Field(
        "saturate", description="Saturate the command, or stop with status 'torque_limit'."
    )
    singularity_threshold: PositiveFloat = Field(
        1e-3, description="Stop when |det J_G0| falls below it (spec 7, item 24)."
    )
    divergence_limit: PositiveFloat = Field(10.0, description="Stop when |z1| exceeds it, m.")


class OutputsSpec(_Model):
    """What a results folder gets."""

    log_theta: bool = Field(True, description="Log the basis Theta (needed for gamma*_LS).")
    log_weights: bool = Field(False, description="Log every weight entry (Fig. 4).")
    formats: Annotated[list[Literal["csv", "parquet"]], Field(min_length=1)] = Field(
        ["csv", "parquet"], description="Time-series table formats."
    )
    plot: bool = Field(False, description="Write figures (also --plot).")


class ScenarioFile(_Model):
    """A closed-loop scenario file (TOML)."""

    name: str = Field("scenario", description="A label for reports.")
    t_final: PositiveFloat = Field(20.0, description="Duration, s (spec: 20).")
    dt: PositiveFloat = Field(1e-3, description="RK4 step, s (spec: 1e-3).")
    integrator: Literal["rk4"] = Field(
        "rk4",
        description="Fixed-step classic Runge-Kutta, the controller evaluated at every stage.",
    )
    log_every: Annotated[int, Field(ge=1)] = Field(
        10, description="Log every this many steps (spec: 10)."
    )
    robot: RobotSpec = Field(
        default_factory=RobotSpec, description="Nominal robot (the controller's model)."
    )
    true_robot: TrueRobotSpec = Field(
        default_factory=TrueRobotSpec, description="The simulated plant."
    )
    controller: ControllerSpec = Field(default_factory=CNNSpec, description="Controller and gains.")
    reference: ReferenceSpec = Field(
        default_factory=CircleSpec, description="Desired end-effector trajectory."
    )
    disturbance: list[DisturbanceSpec] = Field(
        default_factory=_paper_disturbance,
        description="Joint-space disturbance terms, summed ([] for none; default: the paper's).",
    )
    faults: list[FaultSpec] = Field(default_factory=list, description="Actuator faults.")
    initial_condition: InitialConditionSpec = Field(
        default_factory=InitialConditionSpec, description="Start."
    )
    limits: LimitsSpec = Field(default_factory=LimitsSpec, description="Runtime guards.")
    outputs: OutputsSpec = Field(default_factory=OutputsSpec, description="Outputs.")

    @pydantic.model_validator(mode="before")
    @classmethod
    def _default_types(cls, data: Any) -> Any:
        """A [controller] or [reference] table without 'type' means the paper's choice."""
        if isinstance(data, dict):
            data = dict(data)
            for key, default in (("controller", "cnn_l2"), ("reference", "circle")):
                table = data.get(key)
                if isinstance(table, dict) and "type" not in table:
                    data[key] = {"type": default, **table}
        return data


# --------------------------------------------------------------------------- loading


def load_scenario(path: str | Path) -> tuple[Scenario, ScenarioFile]:
    """Read, validate and resolve a scenario file.

    Raises
    ------
    InputError
        One line: ``FILE: FIELD: what is wrong; how to fix it``.
    """
    p = Path(path)
    raw = read_toml(p, "scenario")
    study_keys = sorted(
        {"base", "grid", "replicates", "random", "parameters", "objective"} & set(raw)
    )
    if study_keys:
        raise InputError(
            f"{p}: {study_keys[0]}: this is a study or tuning file, not a scenario; "
            "run it with 'spacerobot study' or 'spacerobot tune'"
        )
    try:
        return scenario_from_dict(raw)
    except InputError as exc:
        raise InputError(f"{p}: {exc}") from None


def scenario_from_dict(raw: dict[str, Any]) -> tuple[Scenario, ScenarioFile]:
    """Validate a scenario mapping (as read from TOML) and build the Scenario."""
    try:
        spec = ScenarioFile.model_validate(raw)
    except pydantic.ValidationError as exc:
        raise InputError(_one_line(exc)) from None
    return resolve(spec), spec


def resolve(spec: ScenarioFile) -> Scenario:
    """Build the Scenario of a validated file, with the physical checks of the inputs."""
    try:
        robot = _built("robot", spec.robot.build)
        plant = _built("true_robot", lambda: spec.true_robot.build_true(robot))
        n = robot.n_joints
        ic = spec.initial_condition
        q0 = tuple(ic.q0)
        if len(q0) != 3 + n:
            raise InputError(
                f"initial_condition.q0: needs {3 + n} values [x0, y0, theta0, q1..q{n}], got {len(q0)}"
            )
        reference = spec.reference.build(robot, q0)
        terms = tuple(_built(f"disturbance[{i}]", d.build) for i, d in enumerate(spec.disturbance))
        for i, term in enumerate(terms):
            _built(f"disturbance[{i}]", lambda term=term: term.evaluate(np.zeros(1), n))
        disturbance = None if not terms else terms[0] if len(terms) == 1 else Sum(terms=terms)
        faults = tuple(
            _built(f"faults[{i}]", lambda f=f: ActuatorFault(**f.model_dump()))
            for i, f in enumerate(spec.faults)
        )
        scenario = Scenario(
            robot=robot, true_robot=plant, controller=spec.controller.build(), reference=reference,
            disturbance=disturbance, faults=faults,
            initial_condition=InitialCondition(kind=ic.kind, q0=q0, qd_m0=None if ic.qd_m0 is None else tuple(ic.qd_m0)),
            t_final=spec.t_final, dt=spec.dt, log_every=spec.log_every,
            torque_limit=spec.limits.torque_limit, torque_limit_mode=spec.limits.torque_limit_mode,
            singularity_threshold=spec.limits.singularity_threshold,
            divergence_limit=spec.limits.divergence_limit, log_theta=spec.outputs.log_theta,
            log_weights=spec.outputs.log_weights, name=spec.name,
        )  # fmt: skip
    except InputError:
        raise
    except ValueError as exc:
        raise InputError(_first_line(str(exc))) from None
    _check_physics(scenario)
    return scenario


def _built(where: str, make: Any) -> Any:
    """Call ``make()``, prefixing a ValueError's field with ``where``."""
    try:
        return make()
    except InputError:
        raise
    except ValueError as exc:
        text = _first_line(str(exc))
        raise InputError(text if text.startswith(f"{where}.") else f"{where}.{text}") from None


def _check_physics(s: Scenario) -> None:
    """A start at a dynamic singularity, or a reference outside the reachable workspace."""
    q0 = np.array(s.initial_condition.q0)
    with np.errstate(all="ignore"):
        J0 = dynamics.generalized_jacobian(s.robot, q0)
        manip = (
            math.sqrt(max(float(np.linalg.det(J0 @ J0.T)), 0.0))
            if np.all(np.isfinite(J0))
            else math.nan
        )
    if not manip >= s.singularity_threshold:
        raise InputError(
            f"initial_condition.q0: the start is at a dynamic singularity (|det J*| = {manip:.2e} "
            f"< {s.singularity_threshold:g}); bend the arm (e.g. q2 away from 0 and pi)"
        )
    r_in, r_out = workspace_annulus(s.true_robot)
    rG = dynamics.center_of_mass(s.true_robot, q0)
    t = np.linspace(0.0, s.t_final, 2001)
    with np.errstate(all="ignore"):
        try:
            ref = s.reference.evaluate(t)
        except (OverflowError, FloatingPointError):
            ref = np.full((t.size, 4, 2), np.inf)
        if not np.all(np.isfinite(ref)):
            raise InputError("reference: its position or derivatives overflow; use smaller values")
        dist = np.linalg.norm(ref[:, 0] - rG, axis=1)
    k = int(np.argmax(np.maximum(dist - r_out, r_in - dist)))
    if dist[k] > r_out or dist[k] < r_in:
        raise InputError(
            f"reference: leaves the reachable workspace at t = {t[k]:.2f} s (distance {dist[k]:.3f} m "
            f"from the system CoM; reachable {r_in:.3f} to {r_out:.3f} m); move or shrink it"
        )


def workspace_annulus(robot: PlanarRobot) -> tuple[float, float]:
    """Radii of the annulus about the (fixed) system CoM that the end-effector can reach.

    With zero momentum ``r_e - r_G = sum_k V_k e(phi_k)`` with the virtual-manipulator lengths
    ``V_k = |seg_k| (1 - sum_{i>k} m_i / M) - m_k a_k / M`` (spec 1.7 for n = 2).
    """
    m = (robot.base_mass, *robot.link_masses)
    M = sum(m)
    seg = (robot.b0, *robot.link_lengths)
    a = (0.0, *robot.a)
    V = [seg[k] * (1 - sum(m[k + 1 :]) / M) - m[k] * a[k] / M for k in range(len(m))]
    # the base segment's direction is fixed by theta0 only, the others turn freely
    r_out = sum(V)
    r_in = max(0.0, 2 * max(V) - r_out)
    return r_in, r_out


def _first_line(text: str) -> str:
    return text.strip().splitlines()[0] if text.strip() else "invalid input"


def _one_line(exc: pydantic.ValidationError, root: Any = None) -> str:
    """The first validation error as ``field: what is wrong`` (``root``: the model validated,
    for "did you mean" suggestions; default ScenarioFile)."""
    errors = exc.errors(include_url=False)
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = _loc_text(err["loc"])
    kind = err["type"]
    if kind == "extra_forbidden":
        key = _printable(str(err["loc"][-1]))
        hint = _did_you_mean(key, err["loc"][:-1], root or ScenarioFile)
        return f"{loc}: unknown key{hint}"
    if kind == "union_tag_invalid":
        ctx = err.get("ctx", {})
        return f"{loc}.type: unknown {ctx.get('tag')!r}; choose one of {ctx.get('expected_tags')}"
    if kind == "union_tag_not_found":
        return f"{loc}: needs a 'type' key ({err.get('ctx', {}).get('discriminator', 'type')})"
    if kind == "missing":
        return f"{loc}: missing; add it"
    if kind == "value_error":  # from our own validators: "field: what is wrong"
        msg = str(err["msg"]).removeprefix("Value error, ")
        head, _, rest = msg.partition(": ")
        if rest and head.isidentifier():
            return f"{loc + '.' if loc else ''}{head}: {rest}"
        return f"{loc}: {msg}" if loc else msg
    value = err.get("input")
    shown = (
        repr(value)
        if not isinstance(value, dict | list) or len(repr(value)) < 60
        else type(value).__name__
    )
    text = f"{err['msg'].lower()} (got {shown})"
    return f"{loc}: {text}" if loc else text


def _printable(text: str) -> str:
    """Text on one line: control characters escaped."""
    return text.encode("unicode_escape").decode("ascii") if not text.isprintable() else text


def _loc_text(loc: tuple[Any, ...]) -> str:
    """``controller.k1``, ``disturbance[0].amplitude``: the path of a validation error."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not _is_union_tag(part):
            out += ("." if out else "") + _printable(str(part))
    return out


def _is_union_tag(part: Any) -> bool:
    return isinstance(part, str) and part in _TAGS


_TAGS = {
    "cnn_l2", "backstepping", "pd", "computed_torque", "circle", "line", "point_to_point",
    "lissajous", "paper", "visible", "step", "sinusoid", "noise", "function-after", "list",
    "CNNSpec", "PDSpec", "CTSpec",
}  # fmt: skip


def _did_you_mean(key: str, loc: tuple[Any, ...], root: Any) -> str:
    names = _fields_at(root, [p for p in loc if not isinstance(p, int)])
    match = difflib.get_close_matches(key, names, n=1, cutoff=0.6)
    if match:
        return f" {key!r}; did you mean {match[0]!r}?"
    return f" {key!r}; allowed: {', '.join(sorted(names))}" if names else f" {key!r}"


def _fields_at(model: Any, path: list[Any]) -> list[str]:
    """Field names of the (union of) models found at ``path`` below ``model``."""
    models = [model]
    for part in path:
        nxt = []
        for m in models:
            if isinstance(part, str) and part in getattr(m, "model_fields", {}):
                nxt.extend(_models_in(m.model_fields[part].annotation))
            elif isinstance(part, str):
                nxt.extend(
                    sub
                    for sub in _models_in(m)
                    if getattr(sub, "model_fields", {}).get("type") is not None
                    and part in str(sub.model_fields["type"].annotation)
                )
        models = nxt or models
    names: set[str] = set()
    for m in models:
        names.update(getattr(m, "model_fields", {}))
    return sorted(names)


def _models_in(annotation: Any) -> list[Any]:
    """The pydantic models inside a type annotation (unions, lists, Annotated), each once."""
    found = _models_in_all(annotation)
    return [m for i, m in enumerate(found) if m not in found[:i]]


def _models_in_all(annotation: Any) -> list[Any]:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    out: list[Any] = []
    for arg in getattr(annotation, "__args__", ()) or ():
        out.extend(_models_in_all(arg))
    for meta in getattr(annotation, "__metadata__", ()) or ():
        out.extend(_models_in_all(meta))
    origin = getattr(annotation, "__origin__", None)
    if origin is not None and origin is not list:
        out.extend(_models_in_all(origin))
    return out


def scenario_to_dict(spec: ScenarioFile, scenario: Scenario) -> dict[str, Any]:
    """The fully resolved scenario as plain data (TOML-writable): every default made explicit,
    presets expanded into numbers, the reference's resolved centre and phase."""
    d = spec.model_dump(mode="json", exclude_none=True)
    d["robot"] = _robot_numbers(scenario.robot)
    d["true_robot"] = {**_robot_numbers(scenario.true_robot), "uncertainty": "none"}
    d["reference"] = {**scenario.reference.to_dict()}
    for f in d["faults"]:
        if f.get("end") in (math.inf, "inf", "Infinity"):
            f.pop("end")
    return _toml_safe(d)


def _robot_numbers(r: PlanarRobot) -> dict[str, Any]:
    return {
        "base_mass": r.base_mass, "base_inertia": r.base_inertia, "b0": r.b0,
        "link_masses": list(r.link_masses), "link_inertias": list(r.link_inertias),
        "a": list(r.a), "b": list(r.b), "mount_angle": r.mount_angle,
    }  # fmt: skip


def _toml_safe(v: Any) -> Any:
    if isinstance(v, dict):
        return {str(k): _toml_safe(x) for k, x in v.items() if x is not None}
    if isinstance(v, list | tuple):
        return [_toml_safe(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    return v
