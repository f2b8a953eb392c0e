"""Named robots and scenarios, for planar and spatial robots alike.

* :data:`ROBOT_PRESETS`: the shipped robots by name: ``paper2015`` (the paper's planar two-link
  arm, Table 1), ``satellite_7dof`` (a 7-joint arm on a satellite) and ``satellite_two_arms``
  (a boom with two arms), each with its comfortable home configuration and tool frame.
* :func:`paper_scenario`: the cases C1 to C6 of the paper's numerical example (design notes section 5.4):

  | case | gains          | tau_d | figures (caption numbering) |
  |------|----------------|-------|-----------------------------|
  | C1   | k1=10, k2=5    | on    | 1 to 4                      |
  | C2   | k1=1,  k2=5    | on    | 5                           |
  | C3   | k1=15, k2=5    | on    | 6                           |
  | C4   | k1=10, k2=50   | on    | 7                           |
  | C5   | k1=3,  k2=5    | on    | 8                           |
  | C6   | k1=10, k2=5    | off   | 9 to 12                     |

* :func:`circle_scenario`: a 3-D circle in the workspace of a spatial robot, started near the
  tool.

References
----------
Zhang et al. (2015), section 4 and Table 1; design notes (``docs/design.md``) sections 5.1 to 5.4.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

from spacerobot._errors import shown
from spacerobot.control.controllers import CNNL2Controller, Controller
from spacerobot.disturbances import PaperDisturbance
from spacerobot.engines import engine_for
from spacerobot.references import Circle, Circle3D
from spacerobot.simulation.scenario import InitialCondition, Scenario
from spacerobot.uncertainty import true_robot

__all__ = [
    "PAPER_CASES",
    "ROBOT_PRESETS",
    "RobotPreset",
    "circle_axis",
    "circle_scenario",
    "paper_scenario",
]

PAPER_CASES: dict[str, dict[str, float | bool]] = {
    "C1": {"k1": 10.0, "k2": 5.0, "disturbance": True},
    "C2": {"k1": 1.0, "k2": 5.0, "disturbance": True},
    "C3": {"k1": 15.0, "k2": 5.0, "disturbance": True},
    "C4": {"k1": 10.0, "k2": 50.0, "disturbance": True},
    "C5": {"k1": 3.0, "k2": 5.0, "disturbance": True},
    "C6": {"k1": 10.0, "k2": 5.0, "disturbance": False},
}


def _preset(name: str) -> Callable[[], Any]:
    """The builder of a shipped robot: ``spacerobot.<name>()``, imported when called."""

    def build() -> Any:
        import spacerobot

        return getattr(spacerobot, name)()

    build.__name__ = build.__qualname__ = name
    return build


@dataclasses.dataclass(frozen=True)
class RobotPreset:
    """A shipped robot and how its named scenarios use it.

    Attributes
    ----------
    name, kind : str
        Registry name; "planar" or "spatial".
    build : callable
        Makes the (nominal) robot.
    home : tuple of float, optional
        A comfortable joint configuration (rad) for spatial robots: the start and q_home of
        the position task.
    tool : str, optional
        The tracked tool frame of spatial robots.
    task_joints : tuple of int, optional
        The joints that serve the task (the others are held at home).
    description : str
    pose_home : tuple of float, optional
        The start and q_home of the pose task, where ``home`` is singular for it (default
        ``home``).
    """

    name: str
    kind: str
    build: Callable[[], Any]
    home: tuple[float, ...] | None = None
    tool: str | None = None
    task_joints: tuple[int, ...] | None = None
    description: str = ""
    pose_home: tuple[float, ...] | None = None

    def scenario_defaults(
        self, robot: Any = None, *, task: str = "position", tool: str | None = None
    ) -> dict[str, Any]:
        """The tracked frame, task joints and home of this preset's scenarios.

        Parameters
        ----------
        robot : SpatialRobot, optional
            The preset's URDF as loaded with options (:func:`~spacerobot.load_urdf`'s
            ``lock_joints``, ...): the home and the task joints follow its joints by name
            (a locked joint leaves both). Default the preset's own robot.
        task : {"position", "pose"}
            The pose task starts from ``pose_home`` where one is given.
        tool : str, optional
            The tool the robot was loaded with: another one than the preset's is tracked,
            served by every joint (the preset's task joints serve its own tool).

        Returns
        -------
        dict
            ``{"frame": ..., "task_joints": ..., "home": ...}`` (None where the scenario's
            defaults apply).
        """
        home = self.pose_home if task == "pose" and self.pose_home is not None else self.home
        frame, joints = self.tool, self.task_joints
        if tool is not None and tool != self.tool:
            frame, joints = tool, None
        if robot is not None and (home is not None or joints is not None):
            names = self.build().coordinate_names
            mine = robot.coordinate_names
            if names != mine:
                where = {name: i for i, name in enumerate(names)}
                if home is not None:
                    home = tuple(home[where[n]] if n in where else 0.0 for n in mine)
                if joints is not None:
                    kept = {names[j] for j in joints}
                    joints = tuple(i for i, n in enumerate(mine) if n in kept)
        return {"frame": frame, "task_joints": joints, "home": home}


ROBOT_PRESETS: dict[str, RobotPreset] = {
    p.name: p
    for p in (
        RobotPreset("paper2015", "planar", _preset("paper2015"),
                    description="the paper's two-link arm on a free-floating base (Table 1)"),
        RobotPreset("satellite_7dof", "spatial", _preset("satellite_7dof"),
                    home=(0.0, 0.7, 0.0, 1.6, 0.0, 0.9, 0.0), tool="tool",
                    description="a 7-joint arm on a 3-D free-floating satellite (shipped URDF)"),
        RobotPreset("satellite_two_arms", "spatial", _preset("satellite_two_arms"),
                    home=(0.0, 0.6, -1.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.6, 0.0, 1.5, 0.0, 0.8),
                    tool="right_tool", task_joints=tuple(range(7, 13)),
                    description="a satellite with a boom and two arms; the right arm tracks",
                    # the right wrist bent (right_joint5 = 0.8): straight, the axes of
                    # right_joint2, 4 and 6 are parallel and the tool loses a rotation
                    pose_home=(0.0, 0.6, -1.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.6, 0.0, 1.5, 0.8, 0.8)),
    )
}  # fmt: skip
"""Registry: robot name -> :class:`RobotPreset`."""


def paper_scenario(
    case: str,
    *,
    uncertainty: str | Any = "paper",
    disturbance: bool = True,
    networks: bool = True,
    initial_condition: str = "matched",
    t_final: float = 20.0,
) -> Scenario:
    """The scenario of one case of the paper's numerical example (design notes section 5.4).

    Parameters
    ----------
    case : {"C1", "C2", "C3", "C4", "C5", "C6"}
    uncertainty : str or PlanarRobot
        An uncertainty preset ("paper", "pert30", "random", "ideal", "com_offset") or the
        true robot itself.
    disturbance : bool
        False switches the paper's tau_d off (C6 has it off regardless).
    networks : bool
        False holds W_hat = 0 (plain backstepping).
    initial_condition : {"matched", "rest"}
    t_final : float
        Duration, s.

    Returns
    -------
    Scenario
    """
    if case not in PAPER_CASES:
        raise ValueError(f"case: unknown {shown(case)}; choose one of {', '.join(PAPER_CASES)}")
    spec = PAPER_CASES[case]
    nominal = ROBOT_PRESETS["paper2015"].build()
    plant = true_robot(nominal, uncertainty) if isinstance(uncertainty, str) else uncertainty
    controller = CNNL2Controller(k1=float(spec["k1"]), k2=float(spec["k2"]), networks=networks)
    tau_d = PaperDisturbance() if (disturbance and spec["disturbance"]) else None
    return Scenario(
        robot=nominal,
        true_robot=plant,
        controller=controller,
        reference=Circle.paper(nominal),
        disturbance=tau_d,
        initial_condition=InitialCondition(kind=initial_condition),
        t_final=t_final,
        name=case,
    )


def circle_scenario(
    robot: Any = "satellite_7dof",
    controller: Controller | None = None,
    *,
    uncertainty: str = "paper",
    delta: float = 0.3,
    seed: int = 0,
    radius: float = 0.15,
    normal: tuple[float, float, float] = (1.0, 0.5, 0.5),
    omega: float = 2 * math.pi / 5,
    initial_error: float = 0.05,
    **options: Any,
) -> Scenario:
    """A 3-D circle in the comfortable workspace of a spatial robot, started near the tool.

    The arm starts at its home configuration (base at the origin, identity attitude); where no
    home is given, at the most dexterous posture a deterministic search finds
    (:func:`spacerobot.spatial.closed_form.start_configuration`). The circle has the given
    radius and normal, and its first point lies ``initial_error`` from the tool along the
    in-plane axis u (a radial start error, as in design notes section 5.3): ``c = x(q_home) - (R -
    initial_error) u``, phi0 = 0. u is the projection on the plane of world x (or y) where a
    home (or ``initial_condition``) is given; after a searched start, of the direction from
    the arm's first joint to the tool (:func:`circle_axis`), so that the circle lies between
    the tool and the arm and never asks the arm to stretch out by more than
    ``initial_error``.

    Parameters
    ----------
    robot : str or SpatialRobot
        A spatial preset of :data:`ROBOT_PRESETS` ("satellite_7dof", "satellite_two_arms":
        the right arm's tool is tracked by the right arm's joints, the left arm and boom are
        held at home), or a robot of your own (its ``home``, ``frame`` and ``task_joints`` may
        be given in ``options``; default its zero joints and first end-effector).
    controller : Controller, optional
        Default :class:`~spacerobot.control.controllers.CNNL2Controller`.
    uncertainty, delta, seed
        The true plant, see :func:`spacerobot.true_robot`.
    radius : float
        R, m.
    normal : tuple of 3 floats
        The plane's normal (default tilted, so the circle moves in x, y and z).
    omega : float
        rad/s (default one lap in 5 s).
    initial_error : float
        |x_d(0) - x(0)|, m.
    **options
        Any other :class:`Scenario` field (t_final, default 10 s; dt, task, frame, home,
        task_joints, torque_limit, ...; divergence_limit, default 5 m).

    Returns
    -------
    Scenario
    """
    nominal, defaults = _spatial_robot(robot, options.get("task", "position"))
    kinematics = engine_for(nominal).closed_form  # compiles nothing
    for key, value in defaults.items():
        options.setdefault(key, value)
    q0, _ = kinematics.start_configuration(
        nominal, options.get("home"), frame=options.get("frame"),
        task_joints=options.get("task_joints"),
        threshold=options.get("singularity_threshold", 1e-3),
    )  # fmt: skip
    searched = options.get("home") is None and "initial_condition" not in options
    axis = circle_axis(nominal, q0, options.get("frame"), normal) if searched else None
    probe = Circle3D(centre=(0.0, 0.0, 0.0), radius=radius, normal=normal, omega=omega, axis=axis)
    u = probe.in_plane_axes[0]
    x0 = kinematics.frame_pose(nominal, q0, options.get("frame"))[:3, 3]
    centre = x0 - (radius - initial_error) * u
    reference = dataclasses.replace(
        probe, centre=(float(centre[0]), float(centre[1]), float(centre[2]))
    )
    options.setdefault("initial_condition", InitialCondition(q0=tuple(float(v) for v in q0)))
    options.setdefault("t_final", 10.0)
    options.setdefault("divergence_limit", 5.0)
    options.setdefault("name", f"{nominal.name if not isinstance(robot, str) else robot}-circle")
    return Scenario(
        robot=nominal,
        true_robot=true_robot(nominal, uncertainty, delta=delta, seed=seed),
        controller=controller or CNNL2Controller(),
        reference=reference,
        **options,
    )


def circle_axis(
    robot: Any, q0: Any, frame: str | None, normal: Any
) -> tuple[float, float, float] | None:
    """The default circle's phase axis u after a searched start (no ``home``): from the arm's
    first joint towards the tool (:func:`~spacerobot.spatial.closed_form.outward_axis`), so
    that the circle, whose centre lies ``R - initial_error`` behind the tool along u, stays
    between the tool and the arm; None (world x or y) where that direction is along the
    normal.
    """
    a = engine_for(robot).closed_form.outward_axis(robot, q0, frame)
    n = [float(v) for v in normal]
    nn = math.sqrt(sum(v * v for v in n))
    size = math.sqrt(sum(v * v for v in a))
    if not nn > 0 or not size > 0:
        return None
    along = sum(x * y for x, y in zip(a, n, strict=True)) / nn
    if math.sqrt(max(size * size - along * along, 0.0)) < _AXIS_TOL * size:
        return None
    return (a[0], a[1], a[2])


_AXIS_TOL = 1e-3  # an outward direction within 0.06 degrees of the normal gives no axis


def _spatial_robot(robot: Any, task: str) -> tuple[Any, dict[str, Any]]:
    """The nominal spatial robot and the preset's scenario defaults (frame, home, joints) for
    the task."""
    if not isinstance(robot, str):
        try:
            kind = engine_for(robot).KIND
        except ValueError:
            kind = None
        if kind != "spatial":
            raise ValueError(
                f"robot: expected a spatial preset name or a SpatialRobot, got {shown(robot)}"
            )
        return robot, {}
    preset = ROBOT_PRESETS.get(robot)
    if preset is None or preset.kind != "spatial":
        names = [p.name for p in ROBOT_PRESETS.values() if p.kind == "spatial"]
        raise ValueError(f"robot: unknown {shown(robot)}; choose one of {', '.join(names)}")
    return preset.build(), preset.scenario_defaults(task=task)
