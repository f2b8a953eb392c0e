"""The scenario file format, for planar and spatial robots: one validated TOML schema.

A scenario file's ``kind`` is ``"planar"`` (the default: the paper's world) or ``"spatial"``
(a 3-D robot from a preset or a URDF). Every field carries its unit, default and the paper's
symbol in its description, so ``spacerobot schema`` documents the format; fields that apply to
one kind only say so, and :mod:`spacerobot.config.load` refuses them for the other kind with one
line. Defaults that differ by kind are written ``None`` here ("the kind's default") and resolved
when the file is loaded. The controllers' defaults are read from their dataclasses, so each
default exists once.

Example
-------
.. code-block:: toml

    kind = "spatial"
    name = "sat7"
    t_final = 1.0
    [robot]
    preset = "satellite_7dof"        # or: urdf = "my_arm.urdf", tool = "tool0"
    [controller]
    type = "cnn_l2"
    k1 = 10.0
    [reference]
    type = "circle"
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import pydantic
from pydantic import Field

from spacerobot.config._fields import (
    Coordinate,
    Factor,
    FiniteFloat,
    Length,
    Mass,
    NonNegative,
    Point,
    Point3,
    PositiveFloat,
    Rate,
    Size,
)
from spacerobot.config._fields import Model as _Model
from spacerobot.config._fields import default as _default
from spacerobot.control.controllers import CNNL2Controller, ComputedTorque, TaskSpacePD
from spacerobot.control.inputs import InputMap

__all__ = ["KINDS", "ScenarioFile"]

KINDS = ("planar", "spatial")
PLANAR_PRESETS = ("paper2015",)
SPATIAL_PRESETS = ("satellite_7dof", "satellite_two_arms")
# --------------------------------------------------------------------------- robots


Triple = tuple[FiniteFloat, FiniteFloat, FiniteFloat]
# an inertia entry, kg m^2: bounded where the arithmetic, not the physics, would overflow
InertiaEntry = Annotated[float, Field(ge=-1e12, le=1e12, allow_inf_nan=False)]


class SpacecraftSpec(_Model):
    """Spatial: the spacecraft body an arm URDF is mounted on (it becomes the free-floating
    base; the arm's root link and the links fixed to it merge into it)."""

    mass: Mass = Field(
        description="m_s, the spacecraft's own mass, kg (the arms' roots add to it)."
    )
    inertia: Annotated[list[InertiaEntry], Field(min_length=3, max_length=9)] = Field(
        description="I_s about the spacecraft's CoM, kg m^2: 3 principal values, or 9 numbers "
        "(row-major) in the spacecraft axes."
    )
    size: tuple[Size, Size, Size] | None = Field(
        None,
        description="A box centred on the CoM, m, for pictures (default: the uniform box with "
        "this mass and inertia).",
    )
    mount_xyz: Point3 | None = Field(
        None,
        description="Where the arm's mounted link is bolted, in the spacecraft frame, m "
        "(default: the centre of the box's +z face).",
    )
    mount_rpy: Triple = Field(
        (0.0, 0.0, 0.0), description="Its attitude, URDF roll-pitch-yaw, rad (default none)."
    )
    mount_link: str | None = Field(
        None, description="The arm's mounted link: its root link (default) or a link fixed to it."
    )
    name: str = Field(
        "spacecraft", min_length=1, max_length=200, description="The base body's name."
    )


class ArmSpec(_Model):
    """Spatial: one of several arms mounted on [robot.spacecraft] (a [[robot.arms]] entry)."""

    urdf: str = Field(description="The arm's URDF file (path relative to this file).")
    mount_xyz: Point3 = Field(description="Where its mounted link is bolted, spacecraft frame, m.")
    mount_rpy: Triple = Field((0.0, 0.0, 0.0), description="Its attitude, URDF rpy, rad.")
    mount_link: str | None = Field(
        None, description="The mounted link: the root (default) or a link fixed to it."
    )
    prefix: str = Field(
        "", max_length=200, description="Prefixed to the arm's link and joint names ('left_')."
    )
    tool: str | None = Field(None, description="The arm's tool frame (default: its first leaf).")
    lock_joints: dict[str, FiniteFloat] | None = Field(
        None, description="Joints fixed at a value, {name = value} (rad or m)."
    )
    mimic: Literal["independent", "follow", "lock"] = Field(
        "independent", description="Mimic joints: independent, follow their master, or locked."
    )
    inertia_fix: Literal["nearest_psd"] | None = Field(
        None,
        description="'nearest_psd': project an inertia that is not PSD (as robot.inertia_fix).",
    )


class RobotSpec(_Model):
    """The nominal robot the controller uses: a preset, numbers (planar) or a URDF (spatial)."""

    preset: Literal["paper2015", "satellite_7dof", "satellite_two_arms"] | None = Field(
        None,
        description="Named robot: 'paper2015' (planar, Table 1 with b0 = 0.5 m; the default), "
        "'satellite_7dof' or 'satellite_two_arms' (spatial; 'satellite_7dof' is the spatial "
        "default).",
    )
    urdf: str | None = Field(
        None, description="Spatial: a URDF file (path relative to this file); not with preset."
    )
    base_link: str | None = Field(
        None,
        description="Spatial (a URDF or a preset): the free-floating base link (default: the "
        "root).",
    )
    tool: str | None = Field(
        None,
        description="Spatial (a URDF or a preset): the tool frame, tracked (default: the "
        "preset's tool, or the leaf behind the most joints).",
    )
    lock_joints: dict[str, FiniteFloat] | None = Field(
        None,
        description="Spatial (a URDF or a preset): joints fixed at a value, {name = value} "
        "(rad or m); a preset's home and task joints keep the others.",
    )
    mimic: Literal["independent", "follow", "lock"] = Field(
        "independent",
        description="Spatial (a URDF or a preset): mimic joints load as independent joints (as "
        "Pinocchio does), "
        "follow their master, or are locked.",
    )
    inertia_fix: Literal["nearest_psd"] | None = Field(
        None,
        description="Spatial (a URDF or a preset): an inertia that is not positive "
        "semi-definite is refused (default); 'nearest_psd' projects it to the nearest one "
        "(negative eigenvalues clipped to 0), with a line in the loader's report.",
    )
    base_mass: Mass | None = Field(None, description="Planar: m0, base mass, kg (Table 1: 40).")
    base_inertia: Mass | None = Field(
        None, description="Planar: I0, base inertia about its CoM, kg m^2 (Table 1: 6.667)."
    )
    b0: Length | None = Field(
        None, description="Planar: b0, base CoM to joint 1 along the base x-axis, m (0.5)."
    )
    link_masses: list[Mass] | None = Field(
        None, description="Planar: m_i, link masses, kg (Table 1: [3, 4])."
    )
    link_inertias: list[Mass] | None = Field(
        None, description="Planar: I_i, link inertias about their CoMs, kg m^2 ([0.25, 0.333])."
    )
    a: list[Length] | None = Field(
        None, description="Planar: a_i, joint i to CoM of link i, m (Table 1: [0.5, 0.5])."
    )
    b: list[Length] | None = Field(
        None, description="Planar: b_i, CoM of link i to joint i+1 or the end-effector, m."
    )
    mount_angle: FiniteFloat = Field(
        0.0, description="Planar: joint-1 zero direction from the base x-axis, rad (default 0)."
    )
    spacecraft: SpacecraftSpec | None = Field(
        None,
        description="Spatial URDF: mount the arm on this spacecraft body, which becomes the "
        "free-floating base (planar robots keep base_mass, base_inertia and b0).",
    )
    arms: Annotated[list[ArmSpec], Field(min_length=1, max_length=64)] | None = Field(
        None,
        description="Spatial: several arms on [robot.spacecraft], each with its urdf and mount "
        "([[robot.arms]] tables; instead of robot.urdf).",
    )


PLANAR_NUMBERS = ("base_mass", "base_inertia", "b0", "link_masses", "link_inertias", "a", "b")
URDF_OPTIONS = ("base_link", "tool", "lock_joints", "mimic", "inertia_fix")


class TrueRobotSpec(_Model):
    """The simulated plant: an uncertainty preset applied to the nominal robot, or explicit."""

    uncertainty: Literal["paper", "pert30", "random", "ideal", "com_offset", "none"] = Field(
        "paper",
        description="Design notes section 2.7: 'paper' (base x0.9, body 1 x1.1, further bodies x1.3), 'pert30', "
        "'random' (x U(1-delta,1+delta)), 'ideal' (the nominal model), 'com_offset' (planar: "
        "a_i perturbed, L_i kept), 'none' (the plant given here).",
    )
    delta: Annotated[float, Field(ge=0, lt=1)] = Field(
        0.3,
        description="delta, relative half-width of 'random' and 'com_offset' (design notes: 0.3).",
    )
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = Field(
        0, description="Seed of the random presets."
    )
    preset: Literal["paper2015"] | None = Field(
        None, description="Planar, with uncertainty = 'none': a named robot as the plant."
    )
    base_mass: Mass | None = Field(None, description="Planar, 'none': m0, kg.")
    base_inertia: Mass | None = Field(None, description="Planar, 'none': I0, kg m^2.")
    b0: Length | None = Field(None, description="Planar, 'none': b0, m.")
    link_masses: list[Mass] | None = Field(None, description="Planar, 'none': m_i, kg.")
    link_inertias: list[Mass] | None = Field(None, description="Planar, 'none': I_i, kg m^2.")
    a: list[Length] | None = Field(None, description="Planar, 'none': a_i, m.")
    b: list[Length] | None = Field(None, description="Planar, 'none': b_i, m.")
    mount_angle: FiniteFloat = Field(0.0, description="Planar, 'none': alpha, rad.")
    mass_factors: list[Factor] | None = Field(
        None, description="Spatial, 'none': one factor per body (base first) on the masses."
    )
    inertia_factors: list[Factor] | None = Field(
        None,
        description="Spatial, 'none': one factor per body on the inertias (default: mass_factors).",
    )
    masses: list[Annotated[float, Field(ge=0, le=1e9, allow_inf_nan=False)]] | None = Field(
        None,
        description="Spatial, 'none': every body's mass, kg (base first; 0 for a massless "
        "link between two joints, as a URDF may have).",
    )
    inertias: list[list[FiniteFloat]] | None = Field(
        None,
        description="Spatial, 'none': every body's inertia about its CoM, 9 numbers "
        "(row-major, kg m^2) per body.",
    )


# --------------------------------------------------------------------------- controllers


class InputMapSpec(_Model):
    """The Chebyshev networks' input X (design notes section 2.3)."""

    kind: Literal["velocity_free", "velocity"] = Field(
        _default(InputMap, "kind"),
        description="'velocity_free' (default: 18 channels for the paper robot, 2n + m + 9 "
        "spatial) or 'velocity' (planar; needs derivative = 'filter').",
    )
    z1_scale: PositiveFloat = Field(
        _default(InputMap, "z1_scale"), description="Scale of tanh(z1 / s), m (design notes: 0.1)."
    )
    qd_scale: PositiveFloat = Field(
        _default(InputMap, "qd_scale"), description="Joint-rate scale of the 'velocity' map, rad/s."
    )
    z1d_scale: PositiveFloat = Field(
        _default(InputMap, "z1d_scale"),
        description="Velocity-error scale of the 'velocity' map, m/s.",
    )
    centre: list[Coordinate] | None = Field(
        None,
        description="c, centre used to scale positions, m: 2 values planar, 3 spatial "
        "(default: the reference's).",
    )
    radius: PositiveFloat | None = Field(
        None, description="R, position scale, m (default: the reference's)."
    )
    speed: PositiveFloat | None = Field(
        None, description="R omega, velocity scale, m/s (default: the reference's)."
    )

    def build(self) -> InputMap:
        d = self.model_dump()
        if d["centre"] is not None:
            d["centre"] = tuple(d["centre"])
        return InputMap(**d)


def _cnn(field: str) -> Any:
    return _default(CNNL2Controller, field)


class CNNSpec(_Model):
    """The paper's adaptive backstepping law with Chebyshev networks (eqs. 8-18)."""

    type: Literal["cnn_l2", "backstepping"] = Field(
        "cnn_l2", description="'cnn_l2', or 'backstepping' (the same law with W_hat = 0)."
    )
    k1: PositiveFloat = Field(_cnn("k1"), description="k1, eq. (11) (Table 1: 10).")
    k2: PositiveFloat = Field(_cnn("k2"), description="k2, eq. (16) (Table 1: 5).")
    eta1: NonNegative = Field(_cnn("eta1"), description="eta1, leakage of eq. (17) (Table 1: 0.5).")
    eta2: NonNegative = Field(_cnn("eta2"), description="eta2, leakage of eq. (18) (Table 1: 0.7).")
    xi1: PositiveFloat = Field(
        _cnn("xi1"), description="xi1, adaptation of eq. (17) (Table 1: 0.3)."
    )
    xi2: PositiveFloat = Field(
        _cnn("xi2"), description="xi2, adaptation of eq. (18) (Table 1: 0.5)."
    )
    rho1: NonNegative = Field(
        _cnn("rho1"), description="varrho1 ('rho1' in Table 1), eq. (16) (Table 1: 2.2)."
    )
    order: Annotated[int, Field(ge=1, le=12)] = Field(
        _cnn("order"), description="N, Chebyshev order, eqs. (5)-(6) (paper: 3)."
    )
    derivative: Literal["analytic", "filter"] = Field(
        _cnn("derivative"),
        description="dq_bar/dt: 'analytic' (option A) or 'filter' (option B), design notes section 2.5.",
    )
    filter_time: PositiveFloat = Field(
        _cnn("filter_time"), description="tau_f of option B, s (design notes: 0.01)."
    )
    k_null: NonNegative | None = Field(
        None, description="Spatial: joint-centering gain of the null-space term, 1/s (default 1)."
    )
    fd_step: PositiveFloat | None = Field(
        None, description="Spatial: time step of the central difference for dJ0/dt, s (1e-6)."
    )
    input_map: InputMapSpec = Field(default_factory=InputMapSpec, description="Network input X.")

    def build(self) -> CNNL2Controller:
        from spacerobot.control.controllers import Backstepping

        fields = self.model_dump(exclude={"type", "input_map"})
        cls = Backstepping if self.type == "backstepping" else CNNL2Controller
        return cls(**fields, input_map=self.input_map.build())


class PDSpec(_Model):
    """Task-space PD through the generalized Jacobian: tau = J0^T (-kp z1 - kd z1dot)."""

    type: Literal["pd"] = Field(description="'pd': the task-space PD baseline.")
    kp: PositiveFloat = Field(_default(TaskSpacePD, "kp"), description="Stiffness, N/m.")
    kd: PositiveFloat = Field(_default(TaskSpacePD, "kd"), description="Damping, N s/m.")
    null_damping: NonNegative | None = Field(
        None, description="Spatial: joint damping in the null space, N m s/rad (default 1)."
    )
    null_stiffness: NonNegative | None = Field(
        None, description="Spatial: joint stiffness to home in the null space, N m/rad (0)."
    )
    fd_step: PositiveFloat | None = Field(None, description="Spatial: unused by PD (1e-6).")

    def build(self) -> TaskSpacePD:
        return TaskSpacePD(**self.model_dump(exclude={"type"}))


class CTSpec(_Model):
    """Nominal-model computed torque through J0 and M0."""

    type: Literal["computed_torque"] = Field(
        description="'computed_torque': the computed-torque baseline."
    )
    kp: PositiveFloat = Field(_default(ComputedTorque, "kp"), description="1/s^2.")
    kd: PositiveFloat = Field(_default(ComputedTorque, "kd"), description="1/s.")
    null_damping: NonNegative | None = Field(
        None, description="Spatial: null-space joint damping, 1/s (default 2)."
    )
    null_stiffness: NonNegative | None = Field(
        None, description="Spatial: null-space stiffness to home, 1/s^2 (default 1)."
    )
    fd_step: PositiveFloat | None = Field(
        None, description="Spatial: time step of the central difference for dJ0/dt, s (1e-6)."
    )

    def build(self) -> ComputedTorque:
        return ComputedTorque(**self.model_dump(exclude={"type"}))


class PythonControllerSpec(_Model):
    """Your own Python controller from a file (your code, imported and run with your rights)."""

    type: Literal["python"] = Field(
        description="'python': an object with step(m) -> tau (and optionally reset(scenario)), "
        "or a function f(m) -> tau, from a file; it runs at the sampling period (10 ms "
        "without [sampling])."
    )
    file: str = Field(description="The Python file, relative to this scenario file's folder.")
    object: str = Field(
        description="The name in the file: a class (made with params as keyword arguments) "
        "or a function (called with m and params as keyword arguments)."
    )
    params: dict[str, Any] = Field(
        default_factory=dict, description="Keyword arguments of the class or the function."
    )

    def build(self, base_dir: Any = None) -> Any:
        from spacerobot.control.user import load_python_controller

        return load_python_controller(self.file, self.object, self.params, base_dir=base_dir)


# --------------------------------------------------------------------------- references


class CircleSpec(_Model):
    """A circle. Planar default: the paper's (design notes section 5.3), centred on the system CoM, R = 1 m,
    10 s a lap. Spatial default: R = 0.15 m in a tilted plane, 5 s a lap, started 0.05 m
    from the tool."""

    type: Literal["circle"] = Field("circle", description="'circle' (the default reference).")
    centre: Point | Point3 | Literal["paper", "auto"] | None = Field(
        None,
        description="c, m: 2 values planar, 3 spatial; planar 'paper' = r_G(q0; p_nom) "
        "(default), spatial 'auto' = beside the tool at the start (default).",
    )
    radius: Size | None = Field(None, description="R, m (default: planar 1, spatial 0.15).")
    omega: Rate | None = Field(
        None, description="omega, rad/s (default: planar 2 pi/10, spatial 2 pi/5)."
    )
    phase: FiniteFloat | Literal["paper"] | None = Field(
        None,
        description="phi0, rad (default: planar 'paper' = the direction of x(0) from c; "
        "spatial 0).",
    )
    normal: Point3 | None = Field(
        None, description="Spatial: the plane's normal (default [1, 0.5, 0.5])."
    )
    axis: Point3 | None = Field(
        None, description="Spatial: direction of u, the phase origin (default world x or y)."
    )
    initial_error: NonNegative | None = Field(
        None, description="Spatial, centre 'auto': |x_d(0) - x(0)|, m (default 0.05)."
    )


class LineSpec(_Model):
    """Planar: a straight line with a quintic rest-to-rest time law."""

    type: Literal["line"] = Field(description="'line': a straight line.")
    start: Point = Field(description="Start point, m.")
    end: Point = Field(description="End point, m.")
    duration: PositiveFloat = Field(description="Travel time, s.")
    t_start: NonNegative = Field(0.0, description="Departure time, s.")


class PointToPointSpec(_Model):
    """Planar: quintic rest-to-rest segments through waypoints."""

    type: Literal["point_to_point"] = Field(description="'point_to_point': point-to-point moves.")
    waypoints: list[Point] = Field(min_length=2, max_length=10_000, description="Waypoints, m.")
    segment_time: PositiveFloat = Field(description="Time per segment, s.")
    dwell: NonNegative = Field(0.0, description="Rest at each waypoint, s.")


class LissajousSpec(_Model):
    """Planar: x = cx + ax sin(wx t + px), y = cy + ay sin(wy t + py)."""

    type: Literal["lissajous"] = Field(description="'lissajous': a Lissajous figure.")
    centre: Point = Field(description="Centre, m.")
    amplitude: tuple[Size, Size] = Field(description="(ax, ay), m.")
    frequency: tuple[Rate, Rate] = Field(description="(wx, wy), rad/s.")
    phase: tuple[FiniteFloat, FiniteFloat] = Field((math.pi / 2, 0.0), description="(px, py), rad.")


class PointSpec(_Model):
    """Spatial: a fixed desired tool position (set-point regulation)."""

    type: Literal["point"] = Field(description="'point': a set point.")
    position: Point3 = Field(description="x_d, m.")
    size: Size = Field(0.2, description="R of the network input scaling, m.")


# --------------------------------------------------------------------------- disturbances


class PaperDisturbanceSpec(_Model):
    """The paper's tau_d = a [2 sin(nc t), cos(2 nc t), -4 sin(nc t)] (Table 1)."""

    type: Literal["paper", "visible"] = Field(
        description="'paper' (a = 0.01, nc = 0.02) or 'visible' (a = 5, nc = 2, design notes section 5.2)."
    )
    amplitude: PositiveFloat | None = Field(None, description="a, N m.")
    frequency: PositiveFloat | None = Field(None, description="n_c, rad/s.")
    components: list[Annotated[int, Field(ge=-1, le=2)]] | None = Field(
        None,
        description="Component of the paper's 3-vector driving each joint (-1: none); default "
        "[0, 1, 2] on the first joints, none on the others.",
    )


class StepSpec(_Model):
    """A torque step on one joint."""

    type: Literal["step"] = Field(description="'step': a torque step.")
    joint: Annotated[int, Field(ge=0)] = Field(description="Joint index, from 0.")
    time: NonNegative = Field(description="Step time, s.")
    magnitude: FiniteFloat = Field(description="Torque, N m.")


class SinusoidSpec(_Model):
    """amplitude sin(frequency t + phase) on one joint."""

    type: Literal["sinusoid"] = Field(description="'sinusoid': a sinusoidal torque.")
    joint: Annotated[int, Field(ge=0)] = Field(description="Joint index, from 0.")
    amplitude: FiniteFloat = Field(description="N m.")
    frequency: FiniteFloat = Field(description="rad/s.")
    phase: FiniteFloat = Field(0.0, description="rad.")


class NoiseSpec(_Model):
    """Zero-order-held Gaussian torque noise, deterministic for a seed."""

    type: Literal["noise"] = Field(description="'noise': held Gaussian noise.")
    std: NonNegative | list[NonNegative] = Field(
        description="Standard deviation, N m (one, or one per joint)."
    )
    sample_time: PositiveFloat = Field(0.01, description="Hold time, s.")
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = Field(0, description="Seed.")


#: The reference types of spatial scenario files, and the 3-D reference each one builds.
SPATIAL_REFERENCE_TYPES = {"circle": "circle3d", "point": "point3d"}

DisturbanceSpec = Annotated[
    PaperDisturbanceSpec | StepSpec | SinusoidSpec | NoiseSpec, Field(discriminator="type")
]
ControllerSpec = Annotated[
    CNNSpec | PDSpec | CTSpec | PythonControllerSpec, Field(discriminator="type")
]
ReferenceSpec = Annotated[
    CircleSpec | LineSpec | PointToPointSpec | LissajousSpec | PointSpec,
    Field(discriminator="type"),
]


class FaultSpec(_Model):
    """Actuator fault: from ``start`` the joint delivers effectiveness * tau + bias."""

    joint: Annotated[int, Field(ge=0)] = Field(description="Joint index, from 0.")
    start: NonNegative = Field(description="Onset, s.")
    effectiveness: Annotated[float, Field(ge=0, le=1)] = Field(
        1.0, description="Loss of effectiveness factor in [0, 1]."
    )
    bias: FiniteFloat = Field(0.0, description="Bias torque, N m.")
    end: Annotated[float, Field(gt=0)] = Field(
        math.inf, description="End of the fault, s (default: never)."
    )


class InitialConditionSpec(_Model):
    """Initial configuration and joint rates (design notes section 5.3)."""

    kind: Literal["matched", "rest", "explicit"] = Field(
        "matched", description="'matched' (z2(0) = 0), 'rest' (qdot = 0) or 'explicit' (qd_m0)."
    )
    q0: list[FiniteFloat] | None = Field(
        None,
        description="Planar [x0, y0, theta0, q1..qn], m and rad (default [0, 0, 0, pi/4, "
        "2 pi/3]); spatial [p0 (3), quat0 (x, y, z, w), q_m] (default: the base at the origin, "
        "the joints at home).",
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
        1e-3,
        description="Stop when the manipulability falls below it: |det J_G0| planar (design notes section 7, "
        "item 24), sigma_min(J0) spatial.",
    )
    divergence_limit: PositiveFloat | None = Field(
        None, description="Stop when |z1| exceeds it, m (default: planar 10, spatial 5)."
    )


# --------------------------------------------------------------------------- the base
# [base_actuation] and [base_controller]: spacerobot.actuation's classes, built and checked
# together by the loader (config.load.base_parts).

# one number for every wheel or thruster, or one each (the classes check they are positive)
OneOrEach = FiniteFloat | Annotated[list[FiniteFloat], Field(min_length=1, max_length=10_000)]
Vectors = Annotated[list[list[FiniteFloat]], Field(min_length=1, max_length=10_000)]


class FreeFloatingSpec(_Model):
    """Nothing acts on the base (the default)."""

    type: Literal["free_floating"] = Field(description="'free_floating': the free-floating base.")

    def build(self) -> Any:
        from spacerobot.actuation import FreeFloating

        return FreeFloating()


class WrenchSpec(_Model):
    """An ideal force and torque on the base body, limited in magnitude."""

    type: Literal["wrench"] = Field(description="'wrench': an ideal base force and torque.")
    max_force: PositiveFloat = Field(description="|F| limit, N.")
    max_torque: PositiveFloat = Field(description="|T| limit about the base frame's origin, N m.")

    def build(self) -> Any:
        from spacerobot.actuation import BaseWrench

        return BaseWrench(self.max_force, self.max_torque)


class ReactionWheelsSpec(_Model):
    """Reaction wheels on the base (planar: one about z)."""

    type: Literal["reaction_wheels"] = Field(description="'reaction_wheels': wheels on the base.")
    axes: Vectors = Field(
        description="Spin axes in the base frame, one [x, y, z] per wheel (normalised; not zero)."
    )
    inertia: OneOrEach = Field(description="Spin inertia, kg m^2 (one, or one per wheel).")
    max_torque: OneOrEach = Field(description="Motor torque limit, N m (one, or per wheel).")
    max_speed: OneOrEach = Field(description="Wheel speed limit, rad/s (one, or per wheel).")

    def build(self) -> Any:
        from spacerobot.actuation import ReactionWheels

        return ReactionWheels(self.axes, self.inertia, self.max_torque, self.max_speed)  # type: ignore[arg-type]


class ThrustersSpec(_Model):
    """Thrusters on the base: forces 0 <= f_i <= max_force along fixed directions."""

    type: Literal["thrusters"] = Field(description="'thrusters': thrusters on the base.")
    positions: Vectors = Field(
        description="Where each acts, base frame, m: [x, y, z] (planar [x, y]) per thruster."
    )
    directions: Vectors = Field(
        description="The direction of each one's force on the base (normalised; not zero)."
    )
    max_force: OneOrEach = Field(description="Force limit, N (one, or one per thruster).")

    def build(self) -> Any:
        from spacerobot.actuation import Thrusters

        return Thrusters(self.positions, self.directions, self.max_force)  # type: ignore[arg-type]


class HoldSpec(_Model):
    """Hold the base: its attitude ('attitude_hold') or its pose ('pose_hold') at the start;
    'none' holds nothing (as leaving the table out: for a study's grid)."""

    type: Literal["attitude_hold", "pose_hold", "none"] = Field(
        description="'attitude_hold' (any actuator), 'pose_hold' (thrusters or a wrench) or 'none'."
    )
    kp: PositiveFloat = Field(
        1.0, description="Stiffness, 1/s^2 (commanded acceleration per error)."
    )
    kd: PositiveFloat = Field(2.0, description="Damping, 1/s.")

    def build(self) -> Any:
        from spacerobot.actuation import AttitudeHold, PoseHold

        if self.type == "none":
            return None
        cls = AttitudeHold if self.type == "attitude_hold" else PoseHold
        return cls(self.kp, self.kd)


BaseActuationSpec = Annotated[
    FreeFloatingSpec | WrenchSpec | ReactionWheelsSpec | ThrustersSpec, Field(discriminator="type")
]


# the values are checked by Sampling (one line naming the channel)
ChannelValues = dict[Literal["base_pose", "q", "base_twist", "qd"], float | list[float]]


class SamplingSpec(_Model):
    """Sampled-data control: period, delay, sensor noise, quantisation (none: continuous)."""

    period: PositiveFloat = Field(
        description="T, the control period, s; a whole number of RK4 steps dt."
    )
    delay: NonNegative = Field(
        0.0,
        description="Computation and communication delay, s (a whole number of dt): the torque "
        "computed at t_k is applied from t_k + delay.",
    )
    seed: Annotated[int, Field(ge=0)] | None = Field(
        None, description="Seed of the sensor noise (default 0; in a study, the run's seed)."
    )
    noise: ChannelValues | None = Field(
        None,
        description="Gaussian noise sigma per measured channel: q (joint positions, rad or m), "
        "qd (joint rates), base_pose (planar x0, y0, theta0; spatial position and rotation "
        "vector), base_twist; a number or one per coordinate.",
    )
    quantization: ChannelValues | None = Field(
        None,
        description="Measurement resolution per channel (e.g. q = 0.0003835 for 14-bit "
        "encoders, rad); the spatial base attitude is not quantised.",
    )

    def build(self) -> Any:
        from spacerobot.simulation.sampling import Sampling

        return Sampling(
            period=self.period, delay=self.delay, noise=self.noise,
            quantization=self.quantization, seed=0 if self.seed is None else self.seed,
        )  # fmt: skip


class OutputsSpec(_Model):
    """What a results folder gets."""

    log_theta: bool = Field(True, description="Planar: log the basis Theta (for gamma*_LS).")
    log_weights: bool = Field(False, description="Planar: log every weight entry (Fig. 4).")
    formats: Annotated[list[Literal["csv", "parquet"]], Field(min_length=1)] = Field(
        ["csv", "parquet"], description="Time-series table formats."
    )
    plot: bool = Field(False, description="Write the figures and the animation (also --plot).")


class ScenarioFile(_Model):
    """A closed-loop scenario file (TOML), planar or spatial."""

    kind: Literal["planar", "spatial"] = Field(
        "planar", description="'planar' (the default: the paper's world) or 'spatial' (3-D)."
    )
    name: str = Field("scenario", max_length=200, description="A label for reports.")
    t_final: PositiveFloat | None = Field(
        None, description="Duration, s (default: planar 20, the design notes'; spatial 10)."
    )
    dt: PositiveFloat = Field(
        1e-3,
        description="The integrator's step (RK4), s (design notes: 1e-3); not a controller rate: the "
        "controller runs continuously (at every integrator stage); a sampled controller is set "
        "by [sampling].",
    )
    integrator: Literal["rk4"] = Field(
        "rk4",
        description="Fixed-step classic Runge-Kutta; without [sampling] the controller is "
        "evaluated at every stage.",
    )
    log_every: Annotated[int, Field(ge=1)] = Field(
        10, description="Log every this many steps (design notes: 10)."
    )
    robot: RobotSpec = Field(
        default_factory=RobotSpec, description="Nominal robot (the controller's model)."
    )
    true_robot: TrueRobotSpec = Field(
        default_factory=TrueRobotSpec, description="The simulated plant."
    )
    controller: ControllerSpec = Field(default_factory=CNNSpec, description="Controller and gains.")
    reference: ReferenceSpec = Field(
        default_factory=CircleSpec, description="Desired end-effector or tool trajectory."
    )
    disturbance: list[DisturbanceSpec] | None = Field(
        None,
        description="Joint-space disturbance terms, summed ([] for none; default: planar the "
        "paper's, spatial none).",
    )
    faults: list[FaultSpec] = Field(default_factory=list, description="Actuator faults.")
    initial_condition: InitialConditionSpec = Field(
        default_factory=InitialConditionSpec, description="Start."
    )
    limits: LimitsSpec = Field(default_factory=LimitsSpec, description="Runtime guards.")
    sampling: SamplingSpec | None = Field(
        None, description="Sampled-data control (default: none, the controller is continuous)."
    )
    outputs: OutputsSpec = Field(default_factory=OutputsSpec, description="Outputs.")
    task: Literal["position", "pose"] = Field(
        "position", description="Spatial: track the tool position (m = 3) or its pose (m = 6)."
    )
    frame: str | None = Field(
        None, description="Spatial: the tracked tool frame (default: the robot's tool)."
    )
    task_joints: list[Annotated[int, Field(ge=0)]] | None = Field(
        None,
        description="Spatial: joints serving the task, from 0 (default: all, or the preset's).",
    )
    home: list[FiniteFloat] | None = Field(
        None,
        description="Spatial: the joints' start (unless initial_condition.q0 is given) and q_home "
        "of the null-space term, rad (default: the most dexterous posture a deterministic "
        "search finds, the circle then between tool and arm; validate says so).",
    )
    desired_attitude: list[FiniteFloat] | None = Field(
        None, description="Spatial pose task: R_d, 9 numbers row-major (default: the start's)."
    )
    base_actuation: BaseActuationSpec = Field(
        default_factory=lambda: FreeFloatingSpec(type="free_floating"),
        description="What acts on the base: 'free_floating' (default), 'wrench', "
        "'reaction_wheels' or 'thrusters'.",
    )
    base_controller: HoldSpec | None = Field(
        None,
        description="Hold the base at its start: 'attitude_hold' or 'pose_hold' (default none); "
        "the arm's controller then uses the model of the arm on the held base.",
    )

    @pydantic.model_validator(mode="before")
    @classmethod
    def _default_types(cls, data: Any) -> Any:
        """A [controller] or [reference] table without 'type' means the default choice, and
        ``robot = "NAME"`` is short for ``[robot] preset = "NAME"``."""
        if isinstance(data, dict):
            data = dict(data)
            if isinstance(data.get("robot"), str):
                data["robot"] = {"preset": data["robot"]}
            for key, default in (("controller", "cnn_l2"), ("reference", "circle")):
                table = data.get(key)
                if isinstance(table, dict) and "type" not in table:
                    data[key] = {"type": default, **table}
        return data


#: Fields that only spatial robots take, and their defaults.
SPATIAL_FIELDS = {"task": "position", "frame": None, "task_joints": None, "home": None,
                  "desired_attitude": None}  # fmt: skip
