"""A spacecraft body for any arm: :class:`Spacecraft`, :class:`Mount` and :func:`mount`.

Most arm URDFs are fixed-base arms: their root link is the arm's own mounting plate (a UR5's
4 kg ``base_link``). Loaded as they are, that plate is the free-floating base. :func:`mount`
bolts one or several arms onto a spacecraft body instead: each arm's root body (its root link
and every link fixed to it) merges into the spacecraft, which becomes the free-floating base
(body 0), exactly as a composite URDF would (a ``spacecraft`` link, a fixed joint to each arm's
root link, then the arms) loaded by :func:`~spacerobot.load_urdf` or by Pinocchio's
``buildModelFromUrdf(path, JointModelFreeFlyer())``.

Frames and conventions:

* The spacecraft frame has its origin at the spacecraft's own centre of mass (without the arms)
  and its axes are those in which ``inertia`` is given. It is the base frame: ``q[0:3]`` is its
  origin in the world, ``q[3:7]`` its attitude (Pinocchio's free-flyer layout, see
  :mod:`spacerobot.spatial.model`).
* A mount is the placement of the arm's mounted link in the spacecraft frame: the position
  ``xyz`` (m) and the URDF roll-pitch-yaw ``rpy`` (rad, ``Rz(yaw) Ry(pitch) Rx(roll)``). The
  mounted link is the arm's root link by default, or any link fixed to it (``link``); a link
  behind a moving joint is refused.
* The merged base body: mass ``m_s + sum m_a0``, the CoMs and inertias combined by the
  parallel-axis theorem (the arms' root-body masses are added to the spacecraft's).
* Every merged link stays a frame by its name; names get the arm's ``prefix``.

Glossary
--------
m_s, I_s  : the spacecraft's own mass (kg) and inertia about its CoM in its axes (kg m^2).
T_a       : (4, 4) placement of arm a's root-body frame in the spacecraft frame.
m_a0      : the mass of arm a's root body (its root link and the links fixed to it).

References
----------
ROS URDF specification (fixed joints, ``rpy``); Pinocchio's URDF parser (fixed joints merged
into the parent body); Featherstone (2008), sec. 2.13 (combining rigid-body inertias).
"""

from __future__ import annotations

import dataclasses
import math
import os
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spacerobot._validate import finite, numbers, positive, set_field, shown
from spacerobot.spatial._urdf_xml import rpy_matrix
from spacerobot.spatial.model import LoadReport, SingularMassMatrixError, SpatialRobot

__all__ = ["Mount", "Spacecraft", "mount"]

Array = NDArray[np.float64]
_SYMMETRY_TOL = 1e-9  # relative: a 9-number inertia must be symmetric to this
_TRIANGLE_TOL = 1e-9  # relative slack of the triangle inequality of the principal moments
_MIN_SIDE = 1e-2  # the derived box's thinnest side, as a fraction of its longest


def _inertia_matrix(value: Any) -> Array:
    """The inertia (3, 3) from 3 principal values or 9 numbers (row-major), checked."""
    try:
        items = [finite("inertia", v) for v in value]
    except TypeError:
        raise ValueError(f"inertia: expected 3 or 9 numbers, got {shown(value)}") from None
    if len(items) == 3:
        I = np.diag(items)
    elif len(items) == 9:
        I = np.array(items, dtype=np.float64).reshape(3, 3)
    else:
        raise ValueError(
            f"inertia: expected 3 principal values or 9 numbers (row-major), got {len(items)}"
        )
    scale = float(np.abs(I).max())
    if np.abs(I - I.T).max() > _SYMMETRY_TOL * max(scale, 1e-300):
        raise ValueError("inertia: the 9 numbers must form a symmetric matrix (I_xy = I_yx, ...)")
    moments = np.linalg.eigvalsh(0.5 * (I + I.T))
    if not moments[0] > 0:
        raise ValueError(
            f"inertia: the principal moments must be positive, got {_listed(moments)} kg m^2"
        )
    if moments[2] > (moments[0] + moments[1]) * (1 + _TRIANGLE_TOL):
        raise ValueError(
            f"inertia: the principal moments {_listed(moments)} kg m^2 break the triangle "
            "inequality (the largest must not exceed the sum of the other two); no rigid body "
            "has them"
        )
    return 0.5 * (I + I.T)


def _listed(values: Any) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"


def _equivalent_box(mass: float, I: Array) -> tuple[float, float, float]:
    """Sides (m) of the uniform box of ``mass`` with the principal moments of ``I``.

    A box of sides (a, b, c) has I_xx = m (b^2 + c^2) / 12, so a^2 = 6 (I_yy + I_zz - I_xx) / m.
    """
    d = np.linalg.eigvalsh(I) if np.abs(I - np.diag(np.diag(I))).max() > 0 else np.diag(I)
    squares = [6.0 * (d[1] + d[2] - d[0]), 6.0 * (d[0] + d[2] - d[1]), 6.0 * (d[0] + d[1] - d[2])]
    sides = [math.sqrt(max(s, 0.0) / mass) for s in squares]
    floor = _MIN_SIDE * max(sides)
    a, b, c = (max(s, floor) for s in sides)
    return (a, b, c)


def _placement(xyz: tuple[float, ...], rpy: tuple[float, ...]) -> Array:
    T = np.eye(4)
    T[:3, :3] = rpy_matrix(*rpy)
    T[:3, 3] = xyz
    return T


@dataclasses.dataclass(frozen=True)
class Mount:
    """Where an arm is bolted onto the spacecraft, for :func:`mount` with several arms.

    Parameters
    ----------
    xyz : tuple of 3 floats
        Position of the mounted link's frame in the spacecraft frame, m.
    rpy : tuple of 3 floats, optional
        Its attitude, URDF roll-pitch-yaw about the fixed axes x, y, z, rad (default none).
    link : str, optional
        The arm's mounted link: its root link (default), or any link fixed to the root.
    prefix : str, optional
        Prefixed to every body, joint and frame name of this arm (default none), so that two
        copies of one URDF can be mounted (``"left_"``, ``"right_"``).

    Raises
    ------
    ValueError
        A field that is not 3 finite numbers, or a link or prefix that is not text.
    """

    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    link: str | None = None
    prefix: str = ""

    def __post_init__(self) -> None:
        set_field(self, "xyz", numbers("xyz", self.xyz, 3))
        set_field(self, "rpy", numbers("rpy", self.rpy, 3))
        if self.link is not None and not isinstance(self.link, str):
            raise ValueError(f"link: expected a link name, got {shown(self.link)}")
        if not isinstance(self.prefix, str):
            raise ValueError(f"prefix: expected text, got {shown(self.prefix)}")

    @property
    def placement(self) -> Array:
        """The (4, 4) placement of the mounted link in the spacecraft frame."""
        return _placement(self.xyz, self.rpy)


@dataclasses.dataclass(frozen=True)
class Spacecraft:
    """A spacecraft body: the free-floating base that :func:`mount` bolts arms onto (SI units).

    Parameters
    ----------
    mass : float
        m_s, the spacecraft's own mass, kg (> 0); the arms' root bodies are added to it.
    inertia : sequence of 3 or 9 floats
        I_s about the spacecraft's CoM, kg m^2: 3 principal values (the spacecraft axes are its
        principal axes) or 9 numbers (row-major, symmetric). Its principal moments must be
        positive and satisfy the triangle inequality. Stored as 9 numbers.
    size : tuple of 3 floats, optional
        The sides of a box centred on the CoM along the spacecraft axes, m, for pictures only.
        Default: the uniform box of this mass and these principal moments.
    mount_xyz : tuple of 3 floats, optional
        Where a single arm's mounted link is bolted, in the spacecraft frame, m. Default: the
        centre of the box's +z face, ``(0, 0, size[2] / 2)``.
    mount_rpy : tuple of 3 floats, optional
        Its attitude (URDF roll-pitch-yaw), rad; default none (the arm's z along the
        spacecraft's z).
    mount_link : str, optional
        The arm's mounted link: its root link (default) or a link fixed to it.
    name : str, optional
        The base body's name (default ``"spacecraft"``).

    Raises
    ------
    ValueError
        One line naming the field: a mass that is not a positive number, an inertia of the
        wrong length, not symmetric, not positive or breaking the triangle inequality, a size
        that is not 3 positive numbers, a mount that is not 3 finite numbers, an empty name.
    """

    mass: float
    inertia: tuple[float, ...]
    size: tuple[float, float, float] | None = None
    mount_xyz: tuple[float, float, float] | None = None
    mount_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mount_link: str | None = None
    name: str = "spacecraft"

    def __post_init__(self) -> None:
        set_field(self, "mass", positive("mass", self.mass))
        I = _inertia_matrix(self.inertia)
        set_field(self, "inertia", tuple(float(v) for v in I.ravel()))
        if self.size is None:
            set_field(self, "size", _equivalent_box(self.mass, I))
        else:
            set_field(
                self, "size", tuple(positive("size", v) for v in numbers("size", self.size, 3))
            )
        if self.mount_xyz is None:
            set_field(self, "mount_xyz", (0.0, 0.0, 0.5 * self.box[2]))
        else:
            set_field(self, "mount_xyz", numbers("mount_xyz", self.mount_xyz, 3))
        set_field(self, "mount_rpy", numbers("mount_rpy", self.mount_rpy, 3))
        if self.mount_link is not None and not isinstance(self.mount_link, str):
            raise ValueError(f"mount_link: expected a link name, got {shown(self.mount_link)}")
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name: expected a non-empty name, got {shown(self.name)}")

    @property
    def inertia_matrix(self) -> Array:
        """I_s, (3, 3) about the CoM in the spacecraft axes, kg m^2."""
        return np.array(self.inertia, dtype=np.float64).reshape(3, 3)

    @property
    def box(self) -> tuple[float, float, float]:
        """The box's sides (``size``, resolved), m."""
        assert self.size is not None  # resolved in __post_init__
        return self.size

    @property
    def mount(self) -> Mount:
        """The single arm's :class:`Mount` (``mount_xyz``, ``mount_rpy``, ``mount_link``)."""
        assert self.mount_xyz is not None  # resolved in __post_init__
        return Mount(self.mount_xyz, self.mount_rpy, self.mount_link)


# --------------------------------------------------------------------------- arms


@dataclasses.dataclass(frozen=True)
class _Arm:
    """One arm to mount: the robot, its mount, and the field names its errors blame."""

    robot: SpatialRobot
    mount: Mount
    link_field: str
    prefix_field: str


def _arm_robot(arm: Any, field: str) -> SpatialRobot:
    if isinstance(arm, SpatialRobot):
        return arm
    if isinstance(arm, str | os.PathLike):
        from spacerobot.spatial.urdf import load_urdf

        return load_urdf(arm)
    raise ValueError(f"{field}: expected a SpatialRobot or a URDF path, got {shown(arm)}")


def _arms(arms: Any, spacecraft: Spacecraft) -> list[_Arm]:
    """The arms of :func:`mount`'s first argument, each with its mount."""
    if isinstance(arms, SpatialRobot | str | os.PathLike):
        return [_Arm(_arm_robot(arms, "arm"), spacecraft.mount, "mount_link", "prefix")]
    try:
        pairs = list(arms)
    except TypeError:
        raise ValueError(
            f"arm: expected a SpatialRobot, a URDF path or a list of (arm, Mount) pairs, got {shown(arms)}"
        ) from None
    if not pairs:
        raise ValueError("arms: give at least one (arm, Mount) pair")
    out = []
    for k, pair in enumerate(pairs):
        if not (isinstance(pair, tuple | list) and len(pair) == 2 and isinstance(pair[1], Mount)):
            raise ValueError(f"arms[{k}]: expected an (arm, Mount) pair, got {shown(pair)}")
        robot = _arm_robot(pair[0], f"arms[{k}]")
        out.append(_Arm(robot, pair[1], f"arms[{k}].link", f"arms[{k}].prefix"))
    return out


def _root_placement(arm: _Arm) -> Array:
    """T_a: the arm's root-body frame in the spacecraft frame (its mounted link at the mount)."""
    robot, link = arm.robot, arm.mount.link
    T = arm.mount.placement
    if link is None or link == robot.body_names[0]:
        return T
    names = robot.all_frames
    if link not in names:
        raise ValueError(f"{arm.link_field}: the arm has no link named {shown(link)}")
    k = names.index(link) - robot.n_bodies  # < 0: a body (a link behind a moving joint)
    body = names.index(link) if k < 0 else robot.frame_bodies[k]
    if body != 0:
        joint = robot.joint_names[body - 1]
        raise ValueError(
            f"{arm.link_field}: {shown(link)} is not the arm's root: it moves relative to the root "
            f"{shown(robot.body_names[0])} (behind joint {shown(joint)}); mount the root link or a link "
            "fixed to it"
        )
    return T @ _inverse(robot.frame_placements[k])


def _inverse(T: Array) -> Array:
    inv = np.eye(4)
    inv[:3, :3] = T[:3, :3].T
    inv[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return inv


# --------------------------------------------------------------------------- assembly


@dataclasses.dataclass
class _Tree:
    """The mounted robot's arrays under construction (base first)."""

    body_names: list[str]
    parents: list[int] = dataclasses.field(default_factory=list)
    joint_names: list[str] = dataclasses.field(default_factory=list)
    joint_types: list[str] = dataclasses.field(default_factory=list)
    axes: list[Array] = dataclasses.field(default_factory=list)
    origins: list[Array] = dataclasses.field(default_factory=list)
    masses: list[float] = dataclasses.field(default_factory=list)
    coms: list[Array] = dataclasses.field(default_factory=list)
    inertias: list[Array] = dataclasses.field(default_factory=list)
    frames: dict[str, tuple[int, Array]] = dataclasses.field(default_factory=dict)
    end_effectors: list[str] = dataclasses.field(default_factory=list)
    mimic: list[tuple[str, str, float, float]] = dataclasses.field(default_factory=list)
    base_mass: float = 0.0
    base_moment: Array = dataclasses.field(default_factory=lambda: np.zeros(3))
    base_inertia_origin: Array = dataclasses.field(default_factory=lambda: np.zeros((3, 3)))

    def add_to_base(self, mass: float, com: Array, inertia: Array, T: Array) -> None:
        """Add a body (mass, CoM and inertia about it in its frame) placed at T to the base."""
        R, c = T[:3, :3], T[:3, :3] @ com + T[:3, 3]
        self.base_mass += mass
        self.base_moment += mass * c
        self.base_inertia_origin += R @ inertia @ R.T + mass * (c @ c * np.eye(3) - np.outer(c, c))


def _add_arm(tree: _Tree, arm: _Arm, T: Array) -> None:
    """Append the arm's bodies, joints and frames; merge its root body into the base."""
    r, p = arm.robot, arm.mount.prefix
    offset = len(tree.parents)  # arm body i (1..n_t) becomes body i + offset
    tree.add_to_base(float(r.masses[0]), r.coms[0], r.inertias[0], T)
    tree.frames[p + r.body_names[0]] = (0, T)
    for i in range(1, r.n_bodies):
        parent = r.parents[i - 1]
        tree.body_names.append(p + r.body_names[i])
        tree.parents.append(0 if parent == 0 else parent + offset)
        tree.joint_names.append(p + r.joint_names[i - 1])
        tree.joint_types.append(r.joint_types[i - 1])
        tree.axes.append(r.joint_axes[i - 1])
        origin = r.joint_origins[i - 1]
        tree.origins.append(T @ origin if parent == 0 else origin.copy())
        tree.masses.append(float(r.masses[i]))
        tree.coms.append(r.coms[i])
        tree.inertias.append(r.inertias[i])
    for name, body, P in zip(r.frame_names, r.frame_bodies, r.frame_placements, strict=True):
        tree.frames[p + name] = (0, T @ P) if body == 0 else (body + offset, P.copy())
    tree.end_effectors.extend(p + e for e in r.end_effectors)
    tree.mimic.extend((p + j, p + m, mul, off) for j, m, mul, off in r.mimic)


def _check_names(arms: list[_Arm], spacecraft: Spacecraft, spacecraft_field: str) -> None:
    """Every link and joint name once across the arms and the spacecraft."""
    seen: dict[str, int] = {}
    for k, arm in enumerate(arms):
        p, r = arm.mount.prefix, arm.robot
        names = {p + n for n in (*r.all_frames, *r.joint_names)}
        if spacecraft.name in names:
            raise ValueError(
                f"{spacecraft_field}: an arm has a link or joint named {shown(spacecraft.name)}; "
                "give the spacecraft another name"
            )
        for name in sorted(names):
            if name in seen:
                raise ValueError(
                    f"{arm.prefix_field}: arms {seen[name]} and {k} both have a link or joint "
                    f"named {shown(name)}; give each arm its own prefix (e.g. 'left_', 'right_')"
                )
            seen[name] = k


def _report(arms: list[_Arm], spacecraft: Spacecraft) -> LoadReport:
    sources, merged, locked, mimic, ignored, notes = [], [], [], [], [], []
    for arm in arms:
        r, p = arm.robot, arm.mount.prefix
        rep = r.load_report
        sources.append(rep.source if rep is not None else r.name)
        merged.append((p + r.body_names[0], spacecraft.name))
        if rep is None:
            continue
        base = r.body_names[0]
        merged += [(p + k, spacecraft.name if b == base else p + b) for k, b in rep.merged]
        locked += [(p + j, v) for j, v in rep.locked]
        mimic += [(p + j, p + m, mul, off, how) for j, m, mul, off, how in rep.mimic]
        ignored += list(rep.ignored)
        notes += list(rep.notes)
    files = tuple(r.load_report.source for r in (a.robot for a in arms) if r.load_report)
    return LoadReport(
        source=f"{' + '.join(sources)} on {spacecraft.name} ({spacecraft.mass:g} kg)",
        merged=tuple(merged), locked=tuple(locked), mimic=tuple(mimic), ignored=tuple(ignored),
        notes=tuple(notes), sources=files if len(files) == len(arms) else (),
    )  # fmt: skip


def _assemble(arms: list[_Arm], spacecraft: Spacecraft, spacecraft_field: str) -> SpatialRobot:
    _check_names(arms, spacecraft, spacecraft_field)
    tree = _Tree(body_names=[spacecraft.name])
    tree.add_to_base(spacecraft.mass, np.zeros(3), spacecraft.inertia_matrix, np.eye(4))
    for arm in arms:
        _add_arm(tree, arm, _root_placement(arm))
    m0 = tree.base_mass
    c0 = tree.base_moment / m0
    I0 = tree.base_inertia_origin - m0 * (c0 @ c0 * np.eye(3) - np.outer(c0, c0))
    names = [a.robot.name for a in arms]
    try:
        return SpatialRobot(
            body_names=tuple(tree.body_names), parents=tuple(tree.parents),
            joint_names=tuple(tree.joint_names), joint_types=tuple(tree.joint_types),
            joint_axes=np.array(tree.axes), joint_origins=np.array(tree.origins),
            masses=np.array([m0, *tree.masses]), coms=np.array([c0, *tree.coms]),
            inertias=np.array([0.5 * (I0 + I0.T), *tree.inertias]),
            frame_names=tuple(tree.frames), frame_bodies=tuple(b for b, _ in tree.frames.values()),
            frame_placements=np.array([T for _, T in tree.frames.values()]).reshape(-1, 4, 4),
            end_effectors=tuple(tree.end_effectors), name=f"{'+'.join(names)}_on_{spacecraft.name}",
            mimic=tuple(tree.mimic), load_report=_report(arms, spacecraft), spacecraft=spacecraft,
        )  # fmt: skip
    except SingularMassMatrixError as exc:
        raise ValueError(
            f"arm: the mounted robot's mass matrix is singular: {exc.detail}"
        ) from None


def mount(arms: Any, spacecraft: Spacecraft) -> SpatialRobot:
    """The free-floating robot of one or several arms bolted onto a spacecraft body.

    Parameters
    ----------
    arms : SpatialRobot, path, or sequence of (SpatialRobot or path, Mount)
        One arm (a robot, for example from :func:`~spacerobot.load_urdf` with its options, or
        a URDF path loaded with the defaults), mounted at the spacecraft's ``mount_xyz``,
        ``mount_rpy`` and ``mount_link``; or a list of ``(arm, Mount)`` pairs, each at its own
        :class:`Mount` (then leave the spacecraft's ``mount_*`` fields at their defaults).
    spacecraft : Spacecraft
        The body that becomes the free-floating base.

    Returns
    -------
    SpatialRobot
        Body 0 is the spacecraft (named ``spacecraft.name``) merged with every arm's root body;
        then each arm's bodies in order. The base frame is the spacecraft frame (origin at the
        spacecraft's own CoM). Each arm's root link and the links fixed to it are frames of the
        base; the end-effectors are the arms' in order (the first arm's first is the default
        tool). ``robot.spacecraft`` is ``spacecraft``; ``robot.load_report`` says what merged.

    Raises
    ------
    ValueError
        One line naming the field: ``mount_link`` (or ``arms[k].link``) naming no link of the
        arm or a link that is not fixed to its root; ``arms[k].prefix`` where two arms share a
        name; ``name`` where an arm has a link called like the spacecraft; ``mount_xyz``,
        ``mount_rpy`` or ``mount_link`` set on the spacecraft when several arms are given;
        ``arm`` or ``arms[k]`` for what is not an arm or a pair.

    Examples
    --------
    >>> import spacerobot as sr
    >>> craft = sr.Spacecraft(500.0, (80.0, 80.0, 60.0), size=(1.2, 1.2, 1.2))
    >>> robot = sr.mount("examples/urdf/ur5_robot.urdf", craft)  # doctest: +SKIP
    >>> two = sr.mount([(arm, sr.Mount((0.3, 0, 0.6), prefix="left_")),
    ...                 (arm, sr.Mount((-0.3, 0, 0.6), prefix="right_"))], craft)  # doctest: +SKIP
    """
    if not isinstance(spacecraft, Spacecraft):
        raise ValueError(f"spacecraft: expected a Spacecraft, got {shown(spacecraft)}")
    items = _arms(arms, spacecraft)
    if not isinstance(arms, SpatialRobot | str | os.PathLike):
        _refuse_spacecraft_mount(spacecraft)
    return _assemble(items, spacecraft, "name")


def _refuse_spacecraft_mount(spacecraft: Spacecraft) -> None:
    default = Spacecraft(spacecraft.mass, spacecraft.inertia, size=spacecraft.size)
    for field in ("mount_xyz", "mount_rpy", "mount_link"):
        if getattr(spacecraft, field) != getattr(default, field):
            raise ValueError(
                f"{field}: with several arms give each arm's pose in its Mount; leave the "
                "spacecraft's mount fields at their defaults"
            )
