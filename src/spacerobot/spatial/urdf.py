"""URDF import: a URDF kinematic tree, as shipped, as a :class:`SpatialRobot`.

The file is read strictly (:mod:`spacerobot.spatial._urdf_xml`: malformed XML is an error
naming its line). The model is the one ``pinocchio.buildModelFromUrdf(path,
JointModelFreeFlyer())`` builds:

* The URDF's root link is the free-floating base (a massless root link whose only joint is
  ``floating`` is dropped, and its child becomes the base). ``base_link`` may name any link of
  the base's rigid body instead (for example ``base_link`` under a ``world`` or
  ``base_footprint`` root): the base frame, and so ``q[0:7]``, is then that link's frame.
* Links joined by fixed joints form one rigid body: masses added, CoMs and inertias combined by
  the parallel-axis theorem; every merged link stays a frame by its name. A link without
  ``<inertial>`` and one with a zero-mass, zero-inertia ``<inertial>`` are the same (massless).
  A massless body is fine while the mass matrix is regular (a massless root whose body has
  mass, a massless link between two joints of a wrist).
* Revolute, continuous and prismatic joints become bodies; ``lock_joints`` fixes named joints
  at given positions and merges them like fixed joints.
* Mimic joints: ``mimic="independent"`` (default, as Pinocchio's default parser) loads them as
  ordinary joints; ``"follow"`` makes each follow its master, ``q = multiplier * q_master +
  offset`` (one coordinate fewer per mimic joint; see :mod:`spacerobot.spatial.model`);
  ``"lock"`` fixes each at its position for the master's zero (or locked) position.

Bodies are numbered depth-first from the base, children in the file's joint order, so each
parent precedes its children. Visuals, collisions, joint limits and dynamics, transmissions,
materials and gazebo tags are ignored (and counted in the report). Every robot from
:func:`load_urdf` carries a :class:`~spacerobot.spatial.LoadReport` (``robot.load_report``).

Refused, with one line naming the link or joint: malformed XML, a DOCTYPE, a negative mass or
an inertia that is not positive semi-definite (unless ``inertia_fix="nearest_psd"`` projects it), a mass matrix that is singular (checked at the
neutral and at a random configuration: a moving body that carries no mass or inertia), nothing
that moves, cycles, several roots, unknown joint types.

References
----------
ROS URDF specification, http://wiki.ros.org/urdf/XML; Pinocchio's URDF parser
(``pinocchio/parsers/urdf``: fixed joints merged into the parent joint's body, zero inertias
skipped, mimic joints optional).
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import math
import os
from collections.abc import Mapping, Sequence
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from spacerobot._errors import shown
from spacerobot.spatial import _urdf_xml as _x
from spacerobot.spatial._urdf_xml import Joint, fail
from spacerobot.spatial.model import LoadReport, SingularMassMatrixError, SpatialRobot

__all__ = ["MIMIC_MODES", "load_urdf", "model_path", "satellite_7dof", "satellite_two_arms"]

Array = NDArray[np.float64]
MimicMode = Literal["independent", "follow", "lock"]
InertiaFix = Literal["nearest_psd"]
MIMIC_MODES = ("independent", "follow", "lock")
"""The ways :func:`load_urdf` treats URDF mimic joints."""
_MOVING = ("revolute", "continuous", "prismatic")
_SUPPORTED = (*_MOVING, "fixed")


@dataclasses.dataclass
class _Body:
    """A body under construction: its links' merged inertial data, in the body frame."""

    name: str
    parent: int
    joint: Joint | None = None
    origin: Array = dataclasses.field(default_factory=lambda: np.eye(4))
    mass: float = 0.0
    first_moment: Array = dataclasses.field(default_factory=lambda: np.zeros(3))
    inertia_origin: Array = dataclasses.field(default_factory=lambda: np.zeros((3, 3)))


@dataclasses.dataclass
class _Notes:
    """What the loader did, collected for the report."""

    locked: list[tuple[str, float]] = dataclasses.field(default_factory=list)
    mimic: list[tuple[str, str, float, float, str]] = dataclasses.field(default_factory=list)
    zero_inertials: list[str] = dataclasses.field(default_factory=list)


# --------------------------------------------------------------------------- structure


def _check_joints(links: Mapping[str, _x.Link], joints: list[Joint]) -> dict[str, Joint]:
    """Validate types, names and parents; return child link -> joint."""
    parent_of: dict[str, Joint] = {}
    seen: set[str] = set()
    for j in joints:
        if j.name in seen:
            raise fail(f"two joints are named {shown(j.name)}")
        seen.add(j.name)
        if j.type not in (*_SUPPORTED, "floating"):
            raise fail(
                f"joint {shown(j.name)} has unknown or unsupported type {shown(j.type)}; "
                f"supported: {', '.join(_SUPPORTED)} (and floating from the root)"
            )
        for role, link in (("parent", j.parent), ("child", j.child)):
            if link not in links:
                raise fail(
                    f"joint {shown(j.name)} names {role} link {shown(link)}, which does not exist"
                )
        if j.child in parent_of:
            raise fail(
                f"link {shown(j.child)} is the child of joints {shown(parent_of[j.child].name)} and "
                f"{shown(j.name)}; a kinematic tree needs one parent per link"
            )
        parent_of[j.child] = j
    return parent_of


def _root(
    links: Mapping[str, _x.Link], parent_of: dict[str, Joint], children: dict[str, list[Joint]]
) -> str:
    """The root link; cycles and disconnected parts are errors."""
    roots = [name for name in links if name not in parent_of]
    if not roots:
        raise fail("the joints form a cycle: every link has a parent, so there is no root")
    if len(roots) > 1:
        shown = ", ".join(map(repr, roots[:10])) + (", ..." if len(roots) > 10 else "")
        raise fail(f"several root links ({shown}); expected one tree")
    reached, stack = {roots[0]}, [roots[0]]
    while stack:
        for j in children[stack.pop()]:
            reached.add(j.child)
            stack.append(j.child)
    if len(reached) < len(links):
        cyc = sorted(set(links) - reached)
        raise fail(
            f"links {', '.join(map(repr, cyc[:10]))} form a cycle, not reachable from the root"
        )
    return roots[0]


def _floating_base(
    root: str, links: Mapping[str, _x.Link], children: dict[str, list[Joint]]
) -> str:
    """The root, or the child of a massless root's floating joint."""
    kids = children[root]
    if not any(j.type == "floating" for j in kids):
        return root
    if len(kids) != 1:
        raise fail(f"root link {shown(root)} has a floating joint and other joints")
    inertial = links[root].inertial
    if inertial is not None and not inertial.is_zero:
        raise fail(f"root link {shown(root)} has mass, so its floating joint cannot be dropped")
    return kids[0].child


# --------------------------------------------------------------------------- options


def _lock_values(
    lock_joints: Mapping[str, float] | None, joints: Mapping[str, Joint]
) -> dict[str, float]:
    if lock_joints is None:
        return {}
    if not isinstance(lock_joints, Mapping):
        raise ValueError(
            f"lock_joints: expected a mapping of joint names to positions, got {shown(lock_joints)}"
        )
    unknown = [str(k) for k in lock_joints if k not in joints]
    if unknown:
        raise ValueError(f"lock_joints: no joint named {', '.join(map(repr, unknown))}")
    out: dict[str, float] = {}
    for name, value in lock_joints.items():
        if joints[name].type not in _MOVING:
            raise ValueError(
                f"lock_joints: joint {shown(name)} is {joints[name].type}; only revolute, continuous "
                "and prismatic joints can be locked"
            )
        if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
            raise ValueError(
                f"lock_joints: {shown(name)} needs a number (rad or m), got {shown(value)}"
            )
        if not math.isfinite(float(value)):
            raise ValueError(
                f"lock_joints: {shown(name)} needs a finite position, got {shown(value)}"
            )
        out[str(name)] = float(value)
    return out


def _resolve_mimic(
    j: Joint, joints: Mapping[str, Joint], locks: Mapping[str, float]
) -> tuple[str, float, float]:
    """(the first master up the chain that is not itself a mimic joint, or is locked or
    fixed; the composed multiplier and offset): ``q_j = multiplier * q_master + offset``."""
    mul, off, seen, cur = 1.0, 0.0, [j.name], j
    while cur.mimic is not None and cur.type in _MOVING and (cur is j or cur.name not in locks):
        m = cur.mimic
        if m.master not in joints:
            raise fail(f"joint {shown(cur.name)} mimics {shown(m.master)}, which does not exist")
        if m.master in seen:
            raise fail(f"mimic joints {', '.join(map(repr, seen))} mimic each other in a cycle")
        mul, off = mul * m.multiplier, off + mul * m.offset
        cur = joints[m.master]
        seen.append(cur.name)
    return cur.name, mul, off


def _joint_plan(
    doc: _x.Document, mimic: str, locks: dict[str, float], notes: _Notes
) -> tuple[dict[str, float], dict[str, tuple[str, float, float]]]:
    """Positions of the joints that become fixed (locked) and the followers (follow mode).

    A mimic joint whose master is locked (or fixed, position 0) is locked where the master's
    position puts it, in both the follow and the lock mode."""
    joints = {j.name: j for j in doc.joints}
    fixed_at = dict(locks)
    follow: dict[str, tuple[str, float, float]] = {}
    for j in doc.joints:
        if j.mimic is None or j.type not in _MOVING:
            continue
        m = j.mimic
        notes.mimic.append((j.name, m.master, m.multiplier, m.offset, mimic))
        if mimic == "independent":
            continue
        if j.name in locks:
            if mimic == "follow":
                raise ValueError(
                    f"lock_joints: {shown(j.name)} mimics {shown(m.master)}; with mimic='follow' lock "
                    "its master instead (or use mimic='independent')"
                )
            continue
        master, mul, off = _resolve_mimic(j, joints, locks)
        pinned = master in locks or joints[master].type not in _MOVING
        if mimic == "lock" or pinned:
            fixed_at[j.name] = mul * locks.get(master, 0.0) + off
        else:
            follow[j.name] = (master, mul, off)
    notes.locked.extend(fixed_at.items())
    return fixed_at, follow


# --------------------------------------------------------------------------- inertia


def _inertial(link: _x.Link, notes: _Notes) -> tuple[float, Array, Array] | None:
    """(mass, CoM placement (4, 4), inertia about the CoM) in the link frame, or None."""
    inertial = link.inertial
    if inertial is None:
        return None
    if inertial.is_zero:
        notes.zero_inertials.append(link.name)
        return None
    return inertial.mass, inertial.origin, inertial.inertia


def _add_link(body: _Body, placement: Array, data: tuple[float, Array, Array] | None) -> None:
    """Add a link's inertial data, placed at ``placement`` in the body frame."""
    if data is None:
        return
    mass, T_com, I = data
    T = placement @ T_com
    R, c = T[:3, :3], T[:3, 3]
    body.mass += mass
    body.first_moment += mass * c
    body.inertia_origin += R @ I @ R.T + mass * (c @ c * np.eye(3) - np.outer(c, c))


def _unit_axis(joint: Joint) -> Array:
    axis = joint.axis
    norm = float(np.linalg.norm(axis))
    if norm < 1e-12:
        raise fail(f"joint {shown(joint.name)} has a zero or invalid <axis>")
    return axis / norm


def _locked_origin(joint: Joint, position: float) -> Array:
    """The joint origin times the joint motion at ``position`` (a fixed placement)."""
    a = _unit_axis(joint)
    M = np.eye(4)
    if joint.type == "prismatic":
        M[:3, 3] = position * a
    else:
        K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
        M[:3, :3] = np.eye(3) + np.sin(position) * K + (1.0 - np.cos(position)) * (K @ K)
    return joint.origin @ M


# --------------------------------------------------------------------------- the walk


class _Builder:
    """Depth-first walk (an explicit stack: any depth) that numbers bodies and collects
    frames."""

    def __init__(
        self,
        doc: _x.Document,
        children: dict[str, list[Joint]],
        fixed_at: Mapping[str, float],
        notes: _Notes,
    ) -> None:
        self.doc, self.children, self.fixed_at, self.notes = doc, children, fixed_at, notes
        self.bodies: list[_Body] = []
        self.frames: dict[str, tuple[int, Array]] = {}
        self.leaves: list[str] = []

    def run(self, base: str) -> None:
        self.bodies.append(_Body(name=base, parent=-1))
        _add_link(self.bodies[0], np.eye(4), _inertial(self.doc.links[base], self.notes))
        self._enter(base, 0, np.eye(4))
        stack = [(j, 0, np.eye(4)) for j in reversed(self.children[base])]
        while stack:
            j, body, placement = stack.pop()
            child = self.doc.links[j.child]
            if j.type == "fixed" or j.name in self.fixed_at:
                origin = j.origin if j.type == "fixed" else _locked_origin(j, self.fixed_at[j.name])
                placement = placement @ origin
                _add_link(self.bodies[body], placement, _inertial(child, self.notes))
            elif j.type in _MOVING:
                self.bodies.append(
                    _Body(name=j.child, parent=body, joint=j, origin=placement @ j.origin)
                )
                body, placement = len(self.bodies) - 1, np.eye(4)
                _add_link(self.bodies[body], placement, _inertial(child, self.notes))
            else:
                raise fail(
                    f"joint {shown(j.name)} of type {shown(j.type)} is inside the tree; only a massless "
                    "root link may have a floating joint"
                )
            self._enter(j.child, body, placement)
            stack.extend((k, body, placement) for k in reversed(self.children[j.child]))

    def _enter(self, link: str, body: int, placement: Array) -> None:
        self.frames[link] = (body, placement)
        if not self.children[link]:
            self.leaves.append(link)


# --------------------------------------------------------------------------- assembly


def _inertial_arrays(bodies: list[_Body]) -> tuple[Array, Array, Array]:
    """Masses (nb,), CoMs (nb, 3) and inertias about the CoMs (nb, 3, 3)."""
    masses = np.array([b.mass for b in bodies])
    coms = np.array([b.first_moment / b.mass if b.mass > 0 else np.zeros(3) for b in bodies])
    inertias = np.array(
        [
            b.inertia_origin - b.mass * (c @ c * np.eye(3) - np.outer(c, c))
            for b, c in zip(bodies, coms, strict=True)
        ]
    )
    inertias = 0.5 * (inertias + inertias.transpose(0, 2, 1))
    return masses, coms, inertias


def _end_effectors(
    builder: _Builder, tool: str | None, end_effectors: Sequence[str] | None
) -> tuple[str, ...]:
    if end_effectors is not None and (
        isinstance(end_effectors, str) or not all(isinstance(e, str) for e in end_effectors)
    ):
        raise ValueError(
            f"end_effectors: expected a sequence of link names, got {shown(end_effectors)}"
        )
    if end_effectors is not None:
        ee = tuple(end_effectors)
    else:  # the leaves behind the most rotary joints first: a frame fixed to the base is no tool

        def depth(leaf: str) -> int:
            """Revolute joints, not mimic followers, between the leaf and the base (so a
            hand's prismatic or mimic fingers do not outrank its tool point)."""
            body, joints = builder.frames[leaf][0], 0
            while body > 0:
                j = builder.bodies[body].joint
                joints += j is not None and j.type != "prismatic" and j.mimic is None
                body = builder.bodies[body].parent
            return joints

        ee = tuple(sorted(builder.leaves, key=depth, reverse=True))  # stable: depth-first ties
    for e in ee:
        if e not in builder.frames:
            raise ValueError(f"end_effectors: no link named {shown(e)}")
    if tool is None:
        return ee
    if not isinstance(tool, str) or tool not in builder.frames:
        raise ValueError(f"tool: no link named {shown(tool)}")
    return (tool, *(e for e in ee if e != tool))


def _rebase(
    base_link: str, builder: _Builder, masses: Array, coms: Array, inertias: Array
) -> tuple[Array, Array, dict[str, tuple[int, Array]]]:
    """Move the base frame to the link ``base_link`` of the base body: (coms, inertias,
    frames) in the new base frame; the bodies' joint origins are updated in place."""
    body, P = builder.frames[base_link]
    if body != 0:
        raise ValueError(
            f"base_link: {shown(base_link)} is not part of the base body (it moves relative to "
            f"the root {shown(builder.bodies[0].name)}); re-rooting a URDF across a joint is not "
            "supported"
        )
    inv = np.eye(4)
    inv[:3, :3] = P[:3, :3].T
    inv[:3, 3] = -P[:3, :3].T @ P[:3, 3]
    coms, inertias = coms.copy(), inertias.copy()
    coms[0] = inv[:3, :3] @ coms[0] + inv[:3, 3]
    inertias[0] = inv[:3, :3] @ inertias[0] @ inv[:3, :3].T
    for b in builder.bodies[1:]:
        if b.parent == 0:
            b.origin = inv @ b.origin
    frames = {
        name: ((0, inv @ T) if fb == 0 else (fb, T)) for name, (fb, T) in builder.frames.items()
    }
    builder.bodies[0].name = base_link
    return coms, inertias, frames


def _robot(
    builder: _Builder,
    inertial: tuple[Array, Array, Array],
    frames: dict[str, tuple[int, Array]],
    *,
    ee: tuple[str, ...],
    follow: Mapping[str, tuple[str, float, float]],
    name: str,
    report: LoadReport,
) -> SpatialRobot:
    bodies = builder.bodies
    masses, coms, inertias = inertial
    body_names = {b.name for b in bodies}
    extra = {k: v for k, v in frames.items() if k not in body_names}
    joints = [b.joint for b in bodies[1:] if b.joint is not None]
    return SpatialRobot(
        body_names=tuple(b.name for b in bodies),
        parents=tuple(b.parent for b in bodies[1:]),
        joint_names=tuple(j.name for j in joints),
        joint_types=tuple(j.type for j in joints),
        joint_axes=np.array([_unit_axis(j) for j in joints]),
        joint_origins=np.array([b.origin for b in bodies[1:]]),
        masses=masses,
        coms=coms,
        inertias=inertias,
        frame_names=tuple(extra),
        frame_bodies=tuple(b for b, _ in extra.values()),
        frame_placements=np.array([T for _, T in extra.values()]).reshape(len(extra), 4, 4),
        end_effectors=ee,
        name=name,
        mimic=tuple((j, *spec) for j, spec in follow.items()),
        load_report=report,
    )


def _report(
    path: str,
    doc: _x.Document,
    notes: _Notes,
    bodies: list[_Body],
    frames: Mapping[str, tuple[int, Array]],
    dropped: str | None,
) -> LoadReport:
    body_names = [b.name for b in bodies]
    merged = tuple((k, body_names[b]) for k, (b, _) in frames.items() if k not in body_names)
    ignored = []
    if dropped is not None:
        ignored.append(f"the massless root link {shown(dropped)} and its floating joint")
    if notes.zero_inertials:
        ignored.append(f"zero-mass <inertial> of {', '.join(notes.zero_inertials)}")
    massless = [b.name for b in bodies[1:] if b.mass == 0.0]
    if massless:
        ignored.append(f"no mass on moving link(s) {', '.join(massless)} (they carry others)")
    ignored += [f"{count} {tag}" for tag, count in sorted(doc.ignored.items())]
    return LoadReport(
        source=path,
        merged=merged,
        locked=tuple(notes.locked),
        mimic=tuple(notes.mimic),
        ignored=tuple(ignored),
        notes=doc.notes,
    )


def _check_base_link(base_link: str | None, doc: _x.Document) -> None:
    if base_link is not None and (not isinstance(base_link, str) or base_link not in doc.links):
        raise ValueError(f"base_link: no link named {shown(base_link)}")


def _tree(doc: _x.Document) -> tuple[str, str, dict[str, list[Joint]]]:
    """(root link, floating-base link, children joints of each link)."""
    parent_of = _check_joints(doc.links, doc.joints)
    children: dict[str, list[Joint]] = {name: [] for name in doc.links}
    for j in doc.joints:
        children[j.parent].append(j)
    root = _root(doc.links, parent_of, children)
    return root, _floating_base(root, doc.links, children), children


def load_urdf(
    path: str | os.PathLike[str],
    *,
    base_link: str | None = None,
    tool: str | None = None,
    end_effectors: Sequence[str] | None = None,
    lock_joints: Mapping[str, float] | None = None,
    mimic: MimicMode = "independent",
    inertia_fix: InertiaFix | None = None,
) -> SpatialRobot:
    """Load a URDF kinematic tree, as shipped, as a free-floating spatial robot.

    Parameters
    ----------
    path : str or path-like
        The URDF file (meshes are not loaded; a xacro file must be expanded first).
    base_link : str, optional
        The link whose frame is the base frame: the root (default, as Pinocchio), or any link
        fixed to it (for example ``base_link`` under ``world`` or ``base_footprint``).
    tool : str, optional
        The default end-effector (tool) frame, any link; it becomes the first end-effector.
    end_effectors : sequence of str, optional
        Link names of the end-effector frames; default the leaf links, those behind the most
        revolute joints first (not counting mimic followers; ties depth-first): the default
        tool is the tip of the longest arm, not a frame of the spacecraft (such as a UR arm's
        ``base``), a sensor on the forearm or a gripper's prismatic finger.
    lock_joints : mapping of str to float, optional
        Joints fixed at these positions (rad or m) and merged like fixed joints.
    mimic : {"independent", "follow", "lock"}, optional
        How mimic joints load: as ordinary joints (default, as Pinocchio's default parser),
        following their master (``q = multiplier * q_master + offset``, one coordinate fewer
        each), or locked at their position for the master's zero (or locked) position.
    inertia_fix : {"nearest_psd"}, optional
        An inertia that is not positive semi-definite is refused (default); ``"nearest_psd"``
        projects it to the nearest positive semi-definite matrix instead (its negative
        eigenvalues clipped to zero, in the link's ``<inertial>`` frame), with a line in the
        report per link, so a robot shipped so (some Tiago and Romeo files) runs knowingly.
        The triangle inequality of the principal moments is not enforced (nor is it for any
        inertia, as in Pinocchio); the report says where a projected inertia breaks it.

    Returns
    -------
    SpatialRobot
        Named after the URDF's ``<robot name>``, with ``load_report`` (what was merged,
        locked, treated as mimic and ignored).

    Raises
    ------
    ValueError
        ``urdf: ...`` naming the line, link or joint for: a file that is not well-formed XML
        or not a URDF, a missing ``<mass>`` or ``<inertia>``, a negative mass, an inertia that
        is not positive semi-definite, a mass matrix that is singular (a moving body with no
        mass or inertia that carries nothing), a cycle or a link with several parents,
        several roots, a joint naming a missing link, an unknown or unsupported joint type
        (``planar``, ``floating`` inside the tree), a zero axis or no moving joint;
        ``path: ...``, ``base_link: ...``, ``tool: ...``, ``end_effectors: ...``,
        ``lock_joints: ...``, ``mimic: ...`` and ``inertia_fix: ...`` for bad options.
    """
    if mimic not in MIMIC_MODES:
        raise ValueError(f"mimic: expected one of {', '.join(MIMIC_MODES)}, got {shown(mimic)}")
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ValueError(f"path: no URDF file at {shown(path)}")
    doc = _x.read(path, inertia_fix)
    root, base, children = _tree(doc)
    _check_base_link(base_link, doc)
    notes = _Notes()
    locks = _lock_values(lock_joints, {j.name: j for j in doc.joints})
    fixed_at, follow = _joint_plan(doc, mimic, locks, notes)
    builder = _Builder(doc, children, fixed_at, notes)
    builder.run(base)
    if len(builder.bodies) < 2:
        raise fail("no revolute, continuous or prismatic joint (after locking): nothing moves")
    if base_link is not None and base_link not in builder.frames:
        raise ValueError(
            f"base_link: {shown(base_link)} is not part of the robot under {shown(base)}"
        )
    masses, coms, inertias = _inertial_arrays(builder.bodies)
    frames = builder.frames
    if base_link is not None and base_link != base:
        coms, inertias, frames = _rebase(base_link, builder, masses, coms, inertias)
    ee = _end_effectors(builder, tool, end_effectors)
    report = _report(path, doc, notes, builder.bodies, frames, root if root != base else None)
    try:
        return _robot(
            builder, (masses, coms, inertias), frames,
            ee=ee, follow=follow, name=doc.name, report=report,
        )  # fmt: skip
    except SingularMassMatrixError as exc:
        raise fail(
            f"the mass matrix is singular: {exc.detail}; give those links an <inertial>, "
            "or fix or lock the joint"
        ) from None


def model_path(name: str) -> str:
    """Path of a URDF shipped in ``spacerobot/models`` (``"satellite_7dof"``, ...).

    Raises
    ------
    ValueError
        If no such model is shipped.
    """
    resource = importlib.resources.files("spacerobot") / "models" / f"{name}.urdf"
    if not resource.is_file():
        raise ValueError(f"name: no shipped model {shown(name)}")
    return str(resource)


def satellite_7dof() -> SpatialRobot:
    """A 500 kg satellite carrying a 7-joint arm (``models/satellite_7dof.urdf``).

    Returns
    -------
    SpatialRobot
        n = 7 revolute joints; end-effector ``tool``.
    """
    return load_urdf(model_path("satellite_7dof"))


def satellite_two_arms() -> SpatialRobot:
    """A 500 kg satellite with two arms and a sensor boom branching from the left elbow
    (``models/satellite_two_arms.urdf``): a tree with revolute, continuous, prismatic and
    fixed joints.

    Returns
    -------
    SpatialRobot
        n = 13; end-effectors ``left_tool``, ``boom_tip``, ``right_tool``.
    """
    return load_urdf(model_path("satellite_two_arms"))
