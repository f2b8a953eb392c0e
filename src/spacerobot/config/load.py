"""Scenario files to :class:`~spacerobot.simulation.scenario.Scenario`, and back.

:func:`load_scenario` reads and validates a TOML file (:func:`load_scenario_file`: the
:class:`~spacerobot.config.schema.ScenarioFile`), resolves it (:func:`resolve`) into a scenario
of the planar or the spatial engine (its ``kind``) and checks the physics a schema cannot see: a start at a singularity, a reference outside the
workspace. :func:`scenario_to_dict` writes the fully resolved scenario, every default explicit,
so a run can be repeated exactly. Bad input raises :class:`~spacerobot.config.errors.InputError`
with one line naming the file, the field, what is wrong and how to fix it. Nothing here compiles
a kernel: ``spacerobot validate`` stays fast.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pydantic

from spacerobot._errors import shown
from spacerobot._toml import read_toml
from spacerobot.config import schema as S
from spacerobot.config.errors import InputError, first_line, one_line
from spacerobot.disturbances import (
    ActuatorFault,
    Disturbance,
    Noise,
    PaperDisturbance,
    Sinusoid,
    Step,
    Sum,
)
from spacerobot.engines import engine_for
from spacerobot.references import (
    Circle,
    Circle3D,
    Line,
    Lissajous,
    Point3D,
    PointToPoint,
    Reference,
)
from spacerobot.simulation.scenario import InitialCondition, Scenario
from spacerobot.uncertainty import true_robot

if TYPE_CHECKING:
    from spacerobot import PlanarRobot

__all__ = [
    "base_parts",
    "load_scenario",
    "load_scenario_file",
    "resolve",
    "scenario_file_from_dict",
    "scenario_from_dict",
    "scenario_to_dict",
]

_STUDY_KEYS = {"base", "grid", "replicates", "random", "parameters", "objective"}


def load_scenario(path: str | Path) -> Scenario:
    """Read, validate and resolve a scenario file (planar or spatial) into the Scenario.

    Parameters
    ----------
    path : str or path-like
        The TOML file; a relative URDF path in it is taken from the file's folder.

    Returns
    -------
    Scenario
        The scenario to simulate (``spacerobot.simulate(load_scenario(path))``). The
        validated file itself is :func:`load_scenario_file`'s.

    Raises
    ------
    InputError
        One line: ``FILE: FIELD: what is wrong; how to fix it``.
    """
    return resolve(load_scenario_file(path), source=path)


def load_scenario_file(path: str | Path) -> S.ScenarioFile:
    """Read and validate a scenario file: the file as written, its defaults filled in.

    Nothing is resolved (no robot is built): :func:`resolve` with ``source=path`` makes the
    Scenario from it, as :func:`load_scenario` does. The command line uses both: the file's
    ``outputs`` table and the Scenario.

    Returns
    -------
    ScenarioFile

    Raises
    ------
    InputError
        One line: ``FILE: FIELD: what is wrong; how to fix it``.
    """
    p = Path(path)
    raw = read_toml(p, "scenario")
    study_keys = sorted(_STUDY_KEYS & set(raw))
    if study_keys:
        raise InputError(
            f"{p}: {study_keys[0]}: this is a study or tuning file, not a scenario; "
            "run it with 'spacerobot study' or 'spacerobot tune'"
        )
    try:
        return scenario_file_from_dict(raw)
    except InputError as exc:
        raise InputError(f"{p}: {exc}") from None


def scenario_from_dict(raw: dict[str, Any], *, base_dir: str | Path | None = None) -> Scenario:
    """Validate a scenario mapping (as read from TOML) and build the Scenario.

    Parameters
    ----------
    raw : dict
        The mapping; ``kind`` selects the planar (default) or the spatial engine.
    base_dir : path, optional
        Where relative paths (a URDF) are resolved; default the working directory.

    Returns
    -------
    Scenario
        The validated mapping itself is :func:`scenario_file_from_dict`'s.
    """
    return resolve(scenario_file_from_dict(raw), base_dir=base_dir)


def scenario_file_from_dict(raw: dict[str, Any]) -> S.ScenarioFile:
    """Validate a scenario mapping (as read from TOML) against the schema; nothing is built.

    Raises
    ------
    InputError
        One line naming the field.
    """
    try:
        return S.ScenarioFile.model_validate(raw)
    except pydantic.ValidationError as exc:
        raise InputError(one_line(exc, S.ScenarioFile)) from None
    except RecursionError:
        raise InputError("the scenario is nested too deeply; flatten it") from None


def resolve(
    spec: S.ScenarioFile,
    *,
    base_dir: str | Path | None = None,
    source: str | Path | None = None,
) -> Scenario:
    """Build the Scenario of a validated file, with the physical checks of the inputs.

    Parameters
    ----------
    spec : ScenarioFile
    base_dir : path, optional
        Where relative paths (a URDF) are resolved; default the folder of ``source``, else
        the working directory.
    source : path, optional
        The file ``spec`` was read from: named at the start of every error.
    """
    folder = base_dir if base_dir is not None else Path(source).parent if source else None
    try:
        return _resolve(spec, Path(folder) if folder is not None else Path.cwd())
    except InputError as exc:
        raise InputError(f"{source}: {exc}" if source is not None else str(exc)) from None


def _resolve(spec: S.ScenarioFile, folder: Path) -> Scenario:
    try:
        if spec.kind == "planar":
            scenario = _planar(spec, folder)
            _check_planar_physics(scenario)
        else:
            scenario = _spatial(spec, folder)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError(first_line(str(exc))) from None
    return scenario


# --------------------------------------------------------------------------- the base


def base_parts(spec: S.ScenarioFile) -> tuple[Any, Any]:
    """The file's base actuation (:class:`~spacerobot.FreeFloating` by default) and base
    controller (None by default), as the :mod:`spacerobot.actuation` classes, checked for the
    file's kind by :func:`spacerobot.actuation.check_base`.

    Raises
    ------
    InputError
        One line naming the field (``base_actuation.axes[1]: ...``, ``base_controller: ...``).
    """
    from spacerobot.actuation import check_base

    actuation = _built("base_actuation", spec.base_actuation.build)
    controller = (
        None
        if spec.base_controller is None
        else _built("base_controller", spec.base_controller.build)
    )
    try:
        check_base(actuation, controller, spec.kind)
    except ValueError as exc:
        text = first_line(str(exc))
        raise InputError(
            text if text.startswith("base_controller") else f"base_actuation.{text}"
        ) from None
    return actuation, controller


def _built(where: str, make: Any) -> Any:
    """Call ``make()``, prefixing a ValueError's field with ``where``."""
    try:
        return make()
    except InputError:
        raise
    except ValueError as exc:
        text = first_line(str(exc))
        raise InputError(text if text.startswith(f"{where}.") else f"{where}.{text}") from None


def _refuse(kind: str, fields: dict[str, Any], defaults: dict[str, Any]) -> None:
    """One line for the first field set that applies to the other kind of robot."""
    other = "spatial" if kind == "planar" else "planar"
    for name, value in fields.items():
        if value != defaults.get(name):
            fix = f'set kind = "{other}"' if kind == "planar" else "leave it out"
            raise InputError(f"{name}: applies to {other} robots only; {fix}")


# --------------------------------------------------------------------------- shared parts


def _controller(spec: S.ScenarioFile, base_dir: Path) -> Any:
    if isinstance(spec.controller, S.PythonControllerSpec):
        return spec.controller.build(base_dir)  # its errors name the file already
    return _built("controller", spec.controller.build)


def _disturbance(spec: S.ScenarioFile, n: int, default: list[Any]) -> Disturbance | None:
    items = default if spec.disturbance is None else spec.disturbance
    terms = tuple(_built(f"disturbance[{i}]", lambda d=d: _term(d, n)) for i, d in enumerate(items))
    for i, term in enumerate(terms):
        _built(f"disturbance[{i}]", lambda term=term: term.evaluate(np.zeros(1), n))
    return None if not terms else terms[0] if len(terms) == 1 else Sum(terms=terms)


def _term(d: Any, n: int) -> Disturbance:
    if isinstance(d, S.PaperDisturbanceSpec):
        base = PaperDisturbance() if d.type == "paper" else PaperDisturbance.visible()
        components = d.components if d.components is not None else [0, 1, 2, *([-1] * n)][:n]
        return PaperDisturbance(
            amplitude=d.amplitude or base.amplitude, frequency=d.frequency or base.frequency,
            components=tuple(components),
        )  # fmt: skip
    if isinstance(d, S.StepSpec):
        return Step(joint=d.joint, time=d.time, magnitude=d.magnitude)
    if isinstance(d, S.SinusoidSpec):
        return Sinusoid(joint=d.joint, amplitude=d.amplitude, frequency=d.frequency, phase=d.phase)
    std = tuple(d.std) if isinstance(d.std, list) else d.std
    return Noise(std=std, sample_time=d.sample_time, seed=d.seed)


def _faults(spec: S.ScenarioFile) -> tuple[ActuatorFault, ...]:
    return tuple(
        _built(f"faults[{i}]", lambda f=f: ActuatorFault(**f.model_dump()))
        for i, f in enumerate(spec.faults)
    )


def _initial_condition(spec: S.ScenarioFile) -> InitialCondition:
    ic = spec.initial_condition
    return _built("initial_condition", lambda: InitialCondition(
        kind=ic.kind, q0=None if ic.q0 is None else tuple(ic.q0),
        qd_m0=None if ic.qd_m0 is None else tuple(ic.qd_m0),
    ))  # fmt: skip


def _common(spec: S.ScenarioFile, t_final: float, divergence: float) -> dict[str, Any]:
    lim = spec.limits
    return {
        "faults": _faults(spec), "initial_condition": _initial_condition(spec),
        "t_final": spec.t_final if spec.t_final is not None else t_final, "dt": spec.dt,
        "log_every": spec.log_every, "torque_limit": lim.torque_limit,
        "torque_limit_mode": lim.torque_limit_mode,
        "singularity_threshold": lim.singularity_threshold,
        "divergence_limit": lim.divergence_limit if lim.divergence_limit is not None else divergence,
        "name": spec.name,
        "sampling": None if spec.sampling is None else _built("sampling", spec.sampling.build),
        **dict(zip(("base_actuation", "base_controller"), base_parts(spec), strict=True)),
    }  # fmt: skip


# --------------------------------------------------------------------------- planar


def _planar_robot(r: Any, where: str) -> PlanarRobot:
    import spacerobot

    given = [f for f in S.PLANAR_NUMBERS if getattr(r, f) is not None]
    if not given:
        robot = spacerobot.paper2015()
        return (
            robot if r.mount_angle == 0 else dataclasses.replace(robot, mount_angle=r.mount_angle)
        )
    missing = [f for f in S.PLANAR_NUMBERS if getattr(r, f) is None]
    if missing:
        raise InputError(
            f"{where}.{missing[0]}: missing; give all of {', '.join(S.PLANAR_NUMBERS)} or only a preset"
        )
    return _built(where, lambda: spacerobot.planar_robot(
        r.base_mass, r.base_inertia, r.b0, r.link_masses, r.link_inertias, r.a, r.b,
        mount_angle=r.mount_angle,
    ))  # fmt: skip


def _planar(spec: S.ScenarioFile, base_dir: Path) -> Scenario:
    r, tr = spec.robot, spec.true_robot
    if r.preset not in (None, *S.PLANAR_PRESETS):
        raise InputError(
            f'robot.preset: {shown(r.preset)} is a spatial robot; set kind = "spatial"'
        )
    for key in ("spacecraft", "arms"):
        if getattr(r, key) is not None:
            raise InputError(
                f"robot.{key}: applies to spatial robots only; a planar robot keeps its base "
                'numbers (base_mass, base_inertia, b0); set kind = "spatial" to mount a URDF arm'
            )
    _refuse("planar", {f"robot.{k}": getattr(r, k) for k in ("urdf", *S.URDF_OPTIONS)},
            {f"robot.{k}": None for k in ("urdf", "base_link", "tool", "lock_joints", "inertia_fix")}
            | {"robot.mimic": "independent"})  # fmt: skip
    _refuse("planar", {f"true_robot.{k}": getattr(tr, k)
                       for k in ("mass_factors", "inertia_factors", "masses", "inertias")}, {})  # fmt: skip
    _refuse("planar", {k: getattr(spec, k) for k in S.SPATIAL_FIELDS}, S.SPATIAL_FIELDS)
    if isinstance(spec.reference, S.PointSpec):
        raise InputError("reference.type: 'point' is a spatial reference; use 'line' or "
                         "'point_to_point' for a planar robot")  # fmt: skip
    robot = _planar_robot(r, "robot")
    if tr.uncertainty == "none":
        plant = _planar_robot(tr, "true_robot")
    else:
        plant = _built(
            "true_robot", lambda: true_robot(robot, tr.uncertainty, delta=tr.delta, seed=tr.seed)
        )
    common = _common(spec, 20.0, 10.0)
    n = robot.n_joints
    q0 = common["initial_condition"].q0
    if q0 is not None and len(q0) != 3 + n:
        raise InputError(
            f"initial_condition.q0: needs {3 + n} values [x0, y0, theta0, q1..q{n}], got {len(q0)}"
        )
    paper = [S.PaperDisturbanceSpec(type="paper")]
    return Scenario(
        robot=robot, true_robot=plant, controller=_controller(spec, base_dir),
        reference=_built("reference", lambda: _planar_reference(spec.reference, robot, q0)),
        disturbance=_disturbance(spec, n, paper), log_theta=spec.outputs.log_theta,
        log_weights=spec.outputs.log_weights, **common,
    )  # fmt: skip


def _planar_reference(ref: Any, robot: PlanarRobot, q0: tuple[float, ...] | None) -> Reference:
    if isinstance(ref, S.CircleSpec):
        for key in ("normal", "axis", "initial_error"):
            if getattr(ref, key) is not None:
                raise ValueError(f"{key}: applies to spatial circles only; leave it out")
        if (isinstance(ref.centre, tuple) and len(ref.centre) != 2) or ref.centre == "auto":
            raise ValueError("centre: a planar circle needs 2 numbers [cx, cy] or 'paper'")
        paper = Circle.paper(robot) if q0 is None else Circle.paper(robot, q0)
        centre = paper.centre if ref.centre in (None, "paper") else ref.centre
        phase = paper.phase if ref.phase is None or ref.phase == "paper" else float(ref.phase)
        return Circle(
            centre=centre,
            radius=1.0 if ref.radius is None else ref.radius,
            omega=2 * math.pi / 10 if ref.omega is None else ref.omega,
            phase=phase,
        )
    if isinstance(ref, S.LineSpec):
        return Line(start=ref.start, end=ref.end, duration=ref.duration, t_start=ref.t_start)
    if isinstance(ref, S.PointToPointSpec):
        return PointToPoint(
            waypoints=tuple(ref.waypoints), segment_time=ref.segment_time, dwell=ref.dwell
        )
    return Lissajous(
        centre=ref.centre, amplitude=ref.amplitude, frequency=ref.frequency, phase=ref.phase
    )


def _check_planar_physics(s: Scenario) -> None:
    """A start at a dynamic singularity, or a reference outside the reachable workspace."""
    kinematics = engine_for(s).closed_form  # compiles nothing
    center_of_mass, generalized_jacobian = (
        kinematics.center_of_mass,
        kinematics.generalized_jacobian,
    )

    q0 = s.initial_condition.q0
    assert q0 is not None  # resolved by the Scenario
    with np.errstate(all="ignore"):
        J0 = generalized_jacobian(s.robot, q0)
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
    rG = center_of_mass(s.true_robot, q0)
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
    ``V_k = |seg_k| (1 - sum_{i>k} m_i / M) - m_k a_k / M`` (design notes section 1.7 for n = 2).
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


# --------------------------------------------------------------------------- spatial


def _spatial_robot(r: Any, base_dir: Path, task: str) -> tuple[Any, dict[str, Any]]:
    """The nominal spatial robot and its preset's scenario defaults for the task.

    A preset is a shipped URDF: the loader's options apply to it as to a file of one's own,
    and its home and task joints follow the joints that remain (by name)."""
    from spacerobot.scenarios import ROBOT_PRESETS

    if r.preset in S.PLANAR_PRESETS:
        raise InputError(f"robot.preset: {shown(r.preset)} is a planar robot; set kind = \"planar\" or choose "
                         f"{' or '.join(S.SPATIAL_PRESETS)}")  # fmt: skip
    _refuse("spatial", {f"robot.{k}": getattr(r, k) for k in S.PLANAR_NUMBERS},
            dict.fromkeys(f"robot.{k}" for k in S.PLANAR_NUMBERS))  # fmt: skip
    if r.mount_angle != 0.0:
        raise InputError("robot.mount_angle: applies to planar robots only; leave it out")
    if r.spacecraft is not None or r.arms is not None:
        return _mounted_robot(r, base_dir), {}
    if r.urdf is not None:
        if r.preset is not None:
            raise InputError("robot.preset: give a preset or a urdf, not both")
        return _urdf_robot(r, _urdf_path(r.urdf, base_dir)), {}
    preset = ROBOT_PRESETS[r.preset or "satellite_7dof"]
    if not _urdf_options(r):
        return preset.build(), preset.scenario_defaults(task=task)
    from spacerobot import model_path

    robot = _urdf_robot(r, Path(model_path(preset.name)), preset=preset.name)
    return robot, preset.scenario_defaults(robot, task=task, tool=r.tool)


def _mounted_robot(r: Any, base_dir: Path) -> Any:
    """One arm (robot.urdf) or several ([[robot.arms]]) on [robot.spacecraft]."""
    import spacerobot

    sc = r.spacecraft
    if sc is None:
        raise InputError("robot.arms: needs [robot.spacecraft], the body the arms are mounted on")
    if r.preset is not None:
        raise InputError("robot.preset: a preset brings its own spacecraft; give the arm as "
                         "robot.urdf (or [[robot.arms]]) to mount it on [robot.spacecraft]")  # fmt: skip
    if r.base_link is not None:
        raise InputError("robot.base_link: with [robot.spacecraft] the spacecraft is the base; "
                         "name the arm's bolted link with robot.spacecraft.mount_link")  # fmt: skip
    craft = _built("robot.spacecraft", lambda: spacerobot.Spacecraft(
        sc.mass, tuple(sc.inertia), size=sc.size, mount_xyz=sc.mount_xyz,
        mount_rpy=sc.mount_rpy, mount_link=sc.mount_link, name=sc.name,
    ))  # fmt: skip
    if r.arms is None:
        if r.urdf is None:
            raise InputError("robot.spacecraft: needs the arm to mount: robot.urdf = PATH (or "
                             "[[robot.arms]] tables)")  # fmt: skip
        arms: Any = _urdf_robot(r, _urdf_path(r.urdf, base_dir))
    else:
        arms = _arm_list(r, sc, base_dir)
    try:
        return spacerobot.mount(arms, craft)
    except ValueError as exc:
        raise InputError(_mount_field(first_line(str(exc)))) from None


def _mount_field(text: str) -> str:
    """:func:`spacerobot.mount`'s error with the file's field: ``mount_link`` ->
    ``robot.spacecraft.mount_link``, ``arms[1].link`` -> ``robot.arms[1].mount_link``, ..."""
    field, sep, rest = text.partition(": ")
    arm = re.fullmatch(r"arms\[(\d+)\](?:\.(link|prefix))?", field)
    if arm is not None:
        key = {"link": ".mount_link", "prefix": ".prefix", None: ""}[arm.group(2)]
        return f"robot.arms[{arm.group(1)}]{key}{sep}{rest}"
    if field in ("mount_link", "mount_xyz", "mount_rpy", "name"):
        return f"robot.spacecraft.{field}{sep}{rest}"
    if field == "arm":
        return f"robot.urdf{sep}{rest}"
    return f"robot.{field}{sep}{rest}" if sep else f"robot: {text}"


def _arm_list(r: Any, sc: Any, base_dir: Path) -> list[tuple[Any, Any]]:
    """The [[robot.arms]] entries as (robot, Mount) pairs."""
    import spacerobot

    if r.urdf is not None:
        raise InputError("robot.urdf: give one arm as robot.urdf or several as [[robot.arms]], "
                         "not both")  # fmt: skip
    for key in ("tool", "lock_joints", "mimic", "inertia_fix"):
        if key in _urdf_options(r):
            raise InputError(f"robot.{key}: with [[robot.arms]] give it in each arm's table")
    placed = {"mount_xyz": None, "mount_rpy": (0.0, 0.0, 0.0), "mount_link": None}
    for field, unset in placed.items():
        if getattr(sc, field) != unset:
            raise InputError(f"robot.spacecraft.{field}: with [[robot.arms]] give each arm's "
                             f"{field} in its table")  # fmt: skip
    out = []
    for k, arm in enumerate(r.arms):
        where = f"robot.arms[{k}]"
        try:
            robot = _urdf_robot(arm, _urdf_path(arm.urdf, base_dir))
        except InputError as exc:  # robot.urdf: ... / robot.tool: ... of this arm's table
            raise InputError(re.sub(r"^robot(?=[.:])", where, str(exc))) from None
        m = _built(where, lambda arm=arm: spacerobot.Mount(
            arm.mount_xyz, arm.mount_rpy, arm.mount_link, arm.prefix))  # fmt: skip
        out.append((robot, m))
    return out


def _urdf_path(urdf: str, base_dir: Path) -> Path:
    path = Path(urdf)
    if not path.is_absolute():
        path = base_dir / path
    try:
        found = path.is_file()
    except OSError:  # a name too long for the file system, ...
        found = False
    if not found:
        raise InputError(
            f"robot.urdf: no URDF file at {shown(str(path))} (a relative path is taken from the "
            "scenario file's folder); check the path"
        )
    return path


def _urdf_options(r: Any) -> dict[str, Any]:
    """The loader's options that ``[robot]`` (or a ``[[robot.arms]]`` entry, which has no
    ``base_link``) sets (those left at their default are left out)."""
    options: dict[str, Any] = {}
    if getattr(r, "base_link", None) is not None:
        options["base_link"] = r.base_link
    if r.tool is not None:
        options["tool"] = r.tool
    if r.lock_joints:
        options["lock_joints"] = dict(r.lock_joints)
    if r.mimic != "independent":
        options["mimic"] = r.mimic
    if r.inertia_fix is not None:
        options["inertia_fix"] = r.inertia_fix
    return options


#: The loader's options, named ``robot.OPTION`` when :func:`load_urdf` refuses one.
_OPTION_ERRORS = tuple(f"{k}: " for k in S.URDF_OPTIONS)


def _urdf_robot(r: Any, path: Path, preset: str | None = None) -> Any:
    """The URDF at ``path`` loaded with the options of ``[robot]``; a bad option is named as
    ``robot.OPTION``, anything else about the file as ``robot.urdf`` (or ``robot.preset``)."""
    from spacerobot import load_urdf

    try:
        return load_urdf(path, **_urdf_options(r))
    except TypeError as exc:  # a loader option this version does not know
        raise InputError(f"robot: {first_line(str(exc))}") from None
    except ValueError as exc:
        text = first_line(str(exc))
        if text.startswith(_OPTION_ERRORS):
            raise InputError(f"robot.{text}") from None
        where = f"robot.preset: {preset}" if preset is not None else f"robot.urdf: {path}"
        raise InputError(f"{where}: {text}") from None


def _spatial_plant(nominal: Any, tr: Any) -> Any:
    factors = {k: getattr(tr, k) for k in ("mass_factors", "inertia_factors", "masses", "inertias")}
    given = {k: v for k, v in factors.items() if v is not None}
    planar = [k for k in S.PLANAR_NUMBERS if getattr(tr, k) is not None] + (
        ["preset"] if tr.preset is not None else []
    )
    if planar:
        raise InputError(f"true_robot.{planar[0]}: applies to planar robots only; leave it out")
    if tr.uncertainty != "none":
        if given:
            key = next(iter(given))
            raise InputError(f"true_robot.{key}: needs uncertainty = 'none' (the plant given here)")
        return _built(
            "true_robot", lambda: true_robot(nominal, tr.uncertainty, delta=tr.delta, seed=tr.seed)
        )
    if not given:
        raise InputError("true_robot.uncertainty: 'none' needs mass_factors (and inertia_factors) "
                         "or masses and inertias")  # fmt: skip
    nb = nominal.n_bodies
    fm = np.asarray(given.get("mass_factors", np.ones(nb)), dtype=float)
    fi = np.asarray(given.get("inertia_factors", fm), dtype=float)
    for name, f in (("mass_factors", fm), ("inertia_factors", fi)):
        if f.shape != (nb,):
            raise InputError(f"true_robot.{name}: expected {nb} positive numbers (base first)")
    masses = np.asarray(given.get("masses", nominal.masses * fm), dtype=float)
    inertias = np.asarray(given.get("inertias", nominal.inertias * fi[:, None, None]), dtype=float)
    if masses.shape != (nb,):
        raise InputError(f"true_robot.masses: expected {nb} numbers (base first)")
    if inertias.size != 9 * nb:
        raise InputError(f"true_robot.inertias: expected {nb} rows of 9 numbers (base first)")
    return _built("true_robot", lambda: dataclasses.replace(
        nominal, masses=masses, inertias=inertias.reshape(nb, 3, 3)))  # fmt: skip


def _spatial(spec: S.ScenarioFile, base_dir: Path) -> Scenario:
    nominal, defaults = _spatial_robot(spec.robot, base_dir, spec.task)
    plant = _spatial_plant(nominal, spec.true_robot)
    out = spec.outputs
    if out.log_weights:
        raise InputError("outputs.log_weights: applies to planar robots only; leave it out")
    common = _common(spec, 10.0, 5.0)
    task = {k: getattr(spec, k) for k in S.SPATIAL_FIELDS}
    for key, value in defaults.items():
        if task[key] is None and value is not None:
            task[key] = value
    for key in ("task_joints", "home", "desired_attitude"):
        if task[key] is not None:
            task[key] = tuple(task[key])
    try:  # before the start and the reference are placed from it
        nominal.frame_id(task["frame"])
    except ValueError as exc:
        raise InputError(first_line(str(exc))) from None
    ic = common["initial_condition"]
    searched = ic.q0 is None and task["home"] is None  # the start comes from the search
    if ic.q0 is not None:
        q0 = ic.q0
    else:
        q0 = _home_configuration(nominal, task["home"], task["frame"], task["task_joints"],
                                 common["singularity_threshold"])  # fmt: skip
    if len(q0) != nominal.nq:
        raise InputError(f"initial_condition.q0: needs {nominal.nq} values [p0 (3), quat0 (4), "
                         f"q_m ({nominal.n_joints})], got {len(q0)}")  # fmt: skip
    common["initial_condition"] = dataclasses.replace(ic, q0=tuple(q0))
    n = nominal.n_joints
    reference = _built(
        "reference",
        lambda: _spatial_reference(spec.reference, nominal, q0, task["frame"], searched),
    )
    return Scenario(
        robot=nominal, true_robot=plant, controller=_controller(spec, base_dir),
        reference=reference,
        disturbance=_disturbance(spec, n, []), **common, **task,
    )  # fmt: skip


def _home_configuration(
    robot: Any, home: tuple[float, ...] | None, frame: str | None,
    task_joints: tuple[int, ...] | None, threshold: float,
) -> tuple[float, ...]:  # fmt: skip
    try:
        return engine_for(robot).closed_form.start_configuration(
            robot, home, frame=frame, task_joints=task_joints, threshold=threshold
        )[0]
    except ValueError as exc:  # a home of the wrong length, an unknown frame or task joint
        raise InputError(first_line(str(exc))) from None


def _spatial_reference(
    ref: Any, robot: Any, q0: tuple[float, ...], frame: str | None, searched: bool
) -> Reference:
    """The file's 3-D reference; the default circle beside the tool, its phase axis from the
    arm towards the tool after a searched start (as :func:`spacerobot.circle_scenario`)."""
    if isinstance(ref, S.PointSpec):
        return Point3D(position=ref.position, size=ref.size)
    if not isinstance(ref, S.CircleSpec):
        raise ValueError(f"type: {shown(ref.type)} is a planar reference; use 'circle' or 'point'")
    if ref.centre == "paper" or ref.phase == "paper":
        raise ValueError("centre: 'paper' is the planar paper circle; use 'auto' or 3 numbers")
    if isinstance(ref.centre, tuple) and len(ref.centre) != 3:
        raise ValueError("centre: a spatial circle needs 3 numbers [cx, cy, cz] or 'auto'")
    normal = (1.0, 0.5, 0.5) if ref.normal is None else ref.normal
    axis = ref.axis
    if axis is None and searched and not isinstance(ref.centre, tuple):
        from spacerobot.scenarios import circle_axis

        axis = circle_axis(robot, q0, frame, normal)
    probe = Circle3D(
        centre=(0.0, 0.0, 0.0), radius=0.15 if ref.radius is None else ref.radius,
        normal=normal, omega=2 * math.pi / 5 if ref.omega is None else ref.omega,
        phase=0.0 if ref.phase is None else float(ref.phase), axis=axis,
    )  # fmt: skip
    if isinstance(ref.centre, tuple):
        if ref.initial_error is not None:
            raise ValueError("initial_error: applies to centre = 'auto' only; leave it out")
        return dataclasses.replace(probe, centre=ref.centre)
    x0 = engine_for(robot).closed_form.frame_pose(robot, q0, frame)[:3, 3]
    err = 0.05 if ref.initial_error is None else ref.initial_error
    centre = x0 - (probe.radius - err) * probe.in_plane_axes[0]
    return dataclasses.replace(probe, centre=(float(centre[0]), float(centre[1]), float(centre[2])))


# --------------------------------------------------------------------------- writing


def scenario_to_dict(spec: S.ScenarioFile, scenario: Scenario) -> dict[str, Any]:
    """The fully resolved scenario as plain data (TOML-writable): every default made explicit,
    presets expanded into numbers, the reference resolved (centre, phase), so that
    :func:`scenario_from_dict` of it builds the same scenario."""
    d = spec.model_dump(mode="json", exclude_none=True)
    s = scenario
    d["t_final"] = s.t_final
    d["name"] = s.name
    d["limits"] = {**d.get("limits", {}), "divergence_limit": s.divergence_limit}
    d["initial_condition"] = {
        k: list(v) if isinstance(v, tuple) else v
        for k, v in dataclasses.asdict(s.initial_condition).items() if v is not None
    }  # fmt: skip
    dist = s.disturbance
    terms = [] if dist is None else list(getattr(dist, "terms", (dist,)))
    d["disturbance"] = [t.to_dict() for t in terms]
    if s.kind == "planar":
        d["robot"] = _robot_numbers(s.robot)
        d["true_robot"] = {**_robot_numbers(s.true_robot), "uncertainty": "none"}
        d["reference"] = {**s.reference.to_dict()}
    else:
        d["true_robot"] = {
            "uncertainty": "none", "masses": s.true_robot.masses.tolist(),
            "inertias": s.true_robot.inertias.reshape(-1, 9).tolist(),
        }  # fmt: skip
        ref = s.reference.to_dict()
        ref["type"] = {v: k for k, v in S.SPATIAL_REFERENCE_TYPES.items()}[ref["type"]]
        d["reference"] = ref
        robot = d.setdefault("robot", {})
        report = getattr(s.robot, "load_report", None)
        files = list(report.sources) if report is not None else []  # a mounted robot's arms
        if "urdf" in robot:  # the file the loader read (a relative path is the scenario's)
            source = files[0] if files else report.source if report is not None else robot["urdf"]
            robot["urdf"] = str(Path(source).resolve())
        elif "arms" in robot:
            for arm, file in zip(robot["arms"], files, strict=True):
                arm["urdf"] = str(Path(file).resolve())
        else:
            robot.setdefault("preset", "satellite_7dof")
        for key in S.SPATIAL_FIELDS:
            value = getattr(s, key)
            if value is not None:
                d[key] = list(value) if isinstance(value, tuple) else value
    source = getattr(s.controller, "source", None)
    if d.get("controller", {}).get("type") == "python" and isinstance(source, str):
        d["controller"]["file"] = source  # absolute: the results folder runs again anywhere
    for f in d.get("faults", []):
        if f.get("end") in (math.inf, "inf", "Infinity"):
            f.pop("end")
    ordered = {k: d[k] for k in S.ScenarioFile.model_fields if k in d}  # the schema's order
    return _toml_safe(ordered)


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
