"""URDF import: a URDF kinematic tree (parsed by yourdfpy) as a :class:`SpatialRobot`.

The URDF's root link is the free-floating base (a massless root link whose only joint is
``floating`` is dropped, and its child becomes the base). Revolute, continuous and prismatic
joints become bodies; fixed joints are merged into their parent body (masses added, CoMs and
inertias combined by the parallel-axis theorem) and the merged links stay available as frames.
Every link is a frame by its name; the end-effectors default to the leaf links.

Bodies are numbered depth-first from the base, children in the file's joint order, so each
parent precedes its children. Joint limits, damping, visuals and collisions are ignored.

A link without ``<inertial>`` is accepted only if a fixed joint attaches it (a massless frame,
such as a tool point); the base and every moving link need an ``<inertial>`` with a positive
mass and an ``<inertia>``.

References
----------
ROS URDF specification, http://wiki.ros.org/urdf/XML; yourdfpy (Clemens Eppner).
"""

from __future__ import annotations

import importlib.resources
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spacerobot.spatial.model import SpatialRobot

__all__ = ["load_urdf", "model_path", "satellite_7dof", "satellite_two_arms"]

Array = NDArray[np.float64]
_MOVING = ("revolute", "continuous", "prismatic")
_SUPPORTED = (*_MOVING, "fixed")


@dataclass
class _Body:
    """A body under construction: its links' merged inertial data, in the body frame."""

    name: str
    parent: int
    joint: Any = None
    origin: Array = field(default_factory=lambda: np.eye(4))
    mass: float = 0.0
    first_moment: Array = field(default_factory=lambda: np.zeros(3))
    inertia_origin: Array = field(default_factory=lambda: np.zeros((3, 3)))  # about body origin


def _fail(message: str) -> ValueError:
    return ValueError(f"urdf: {message}")


def _parse(path: str | os.PathLike[str]) -> Any:
    """The yourdfpy URDF object, without scene graph or meshes."""
    import yourdfpy

    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ValueError(f"path: no URDF file at {path!r}")
    try:
        return yourdfpy.URDF.load(path, build_scene_graph=False, load_meshes=False)
    except (KeyError, AttributeError, TypeError, ValueError) as exc:
        raise _fail(f"cannot parse {path!r} ({type(exc).__name__}: {exc})") from exc
    except Exception as exc:  # lxml.etree.XMLSyntaxError and other parser errors
        raise _fail(f"cannot parse {path!r} ({type(exc).__name__}: {exc})") from exc


def _check_joints(links: dict[str, Any], joints: list[Any]) -> dict[str, Any]:
    """Validate types, names and parents; return child link -> joint."""
    parent_of: dict[str, Any] = {}
    seen: set[str] = set()
    for j in joints:
        if j.name in seen:
            raise _fail(f"two joints are named {j.name!r}")
        seen.add(j.name)
        if j.type not in (*_SUPPORTED, "floating"):
            raise _fail(
                f"joint {j.name!r} has unknown or unsupported type {j.type!r}; "
                f"supported: {', '.join(_SUPPORTED)} (and floating from the root)"
            )
        if j.mimic is not None:
            raise _fail(f"joint {j.name!r} is a mimic joint; mimic joints are not supported")
        for role, link in (("parent", j.parent), ("child", j.child)):
            if link not in links:
                raise _fail(f"joint {j.name!r} names {role} link {link!r}, which does not exist")
        if j.child in parent_of:
            raise _fail(
                f"link {j.child!r} is the child of joints {parent_of[j.child].name!r} and "
                f"{j.name!r}; a kinematic tree needs one parent per link"
            )
        parent_of[j.child] = j
    return parent_of


def _root(links: dict[str, Any], parent_of: dict[str, Any], children: dict[str, list[Any]]) -> str:
    """The root link; cycles and disconnected parts are errors."""
    roots = [name for name in links if name not in parent_of]
    if not roots:
        raise _fail("the joints form a cycle: every link has a parent, so there is no root")
    if len(roots) > 1:
        raise _fail(f"several root links ({', '.join(map(repr, roots))}); expected one tree")
    reached, stack = {roots[0]}, [roots[0]]
    while stack:
        for j in children[stack.pop()]:
            reached.add(j.child)
            stack.append(j.child)
    if len(reached) < len(links):
        cyc = sorted(set(links) - reached)
        raise _fail(f"links {', '.join(map(repr, cyc))} form a cycle, not reachable from the root")
    return roots[0]


def _base(
    root: str, base_link: str | None, links: dict[str, Any], children: dict[str, list[Any]]
) -> str:
    """The floating base: the root, or the child of a massless root's floating joint."""
    kids = children[root]
    base = root
    if any(j.type == "floating" for j in kids):
        if len(kids) != 1:
            raise _fail(f"root link {root!r} has a floating joint and other joints")
        inertial = links[root].inertial
        if inertial is not None and (inertial.mass or 0.0) > 0:
            raise _fail(f"root link {root!r} has mass, so its floating joint cannot be dropped")
        base = kids[0].child
    if base_link is not None and base_link != base:
        if base_link not in links:
            raise ValueError(f"base_link: no link named {base_link!r}")
        raise ValueError(
            f"base_link: {base_link!r} is not the floating base of this tree ({base!r} is); "
            "re-rooting a URDF is not supported"
        )
    return base


def _inertial(link: Any, required: bool) -> tuple[float, Array, Array] | None:
    """(mass, CoM placement (4, 4), inertia about the CoM) in the link frame, validated."""
    inertial = link.inertial
    if inertial is None:
        if required:
            raise _fail(f"link {link.name!r} has no <inertial>")
        return None
    if inertial.mass is None:
        raise _fail(f"link {link.name!r} has an <inertial> without <mass>")
    mass = float(inertial.mass)
    if not np.isfinite(mass) or mass <= 0:
        raise _fail(f"link {link.name!r} has mass {mass}; masses must be positive")
    if inertial.inertia is None:
        raise _fail(f"link {link.name!r} has an <inertial> without <inertia>")
    I = np.asarray(inertial.inertia, dtype=np.float64)
    if not np.isfinite(I).all() or np.linalg.eigvalsh(I).min() < -1e-12 * max(1.0, abs(I).max()):
        raise _fail(f"link {link.name!r} has an inertia that is not positive semi-definite")
    T = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, dtype=np.float64)
    return mass, T, I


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


def _unit_axis(joint: Any) -> Array:
    axis = np.asarray(joint.axis if joint.axis is not None else [1.0, 0.0, 0.0], dtype=float)
    norm = float(np.linalg.norm(axis))
    if axis.shape != (3,) or not np.isfinite(norm) or norm < 1e-12:
        raise _fail(f"joint {joint.name!r} has a zero or invalid <axis>")
    return axis / norm


class _Builder:
    """Depth-first walk that numbers bodies and collects frames."""

    def __init__(self, links: dict[str, Any], children: dict[str, list[Any]]) -> None:
        self.links, self.children = links, children
        self.bodies: list[_Body] = []
        self.frames: dict[str, tuple[int, Array]] = {}
        self.leaves: list[str] = []

    def visit(self, link: str, body: int, placement: Array) -> None:
        self.frames[link] = (body, placement)
        if not self.children[link]:
            self.leaves.append(link)
        for j in self.children[link]:
            origin = np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=np.float64)
            child = self.links[j.child]
            if j.type == "fixed":
                _add_link(self.bodies[body], placement @ origin, _inertial(child, False))
                self.visit(j.child, body, placement @ origin)
                continue
            if j.type not in _MOVING:
                raise _fail(
                    f"joint {j.name!r} of type {j.type!r} is inside the tree; only a massless "
                    "root link may have a floating joint"
                )
            new = _Body(name=j.child, parent=body, joint=j, origin=placement @ origin)
            self.bodies.append(new)
            _add_link(new, np.eye(4), _inertial(child, True))
            self.visit(j.child, len(self.bodies) - 1, np.eye(4))


def _robot(builder: _Builder, end_effectors: Sequence[str] | None, name: str) -> SpatialRobot:
    bodies = builder.bodies
    for b in bodies:
        if b.mass <= 0:
            raise _fail(f"body {b.name!r} (with the links fixed to it) has no mass")
    if len(bodies) < 2:
        raise _fail("no revolute, continuous or prismatic joint: nothing moves")
    masses = np.array([b.mass for b in bodies])
    coms = np.array([b.first_moment / b.mass for b in bodies])
    inertias = np.array(
        [
            b.inertia_origin - b.mass * (c @ c * np.eye(3) - np.outer(c, c))
            for b, c in zip(bodies, coms, strict=True)
        ]
    )
    inertias = 0.5 * (inertias + inertias.transpose(0, 2, 1))
    body_names = {b.name for b in bodies}
    extra = {k: v for k, v in builder.frames.items() if k not in body_names}
    ee = tuple(end_effectors) if end_effectors is not None else tuple(builder.leaves)
    for e in ee:
        if e not in builder.frames:
            raise ValueError(f"end_effectors: no link named {e!r}")
    joints = [b.joint for b in bodies[1:]]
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
    )


def load_urdf(
    path: str | os.PathLike[str],
    *,
    base_link: str | None = None,
    end_effectors: Sequence[str] | None = None,
) -> SpatialRobot:
    """Load a URDF kinematic tree as a free-floating spatial robot.

    Parameters
    ----------
    path : str or path-like
        The URDF file (meshes are not loaded).
    base_link : str, optional
        Name of the free-floating base link; it must be the root (or the child of a massless
        root's floating joint). Default: that link.
    end_effectors : sequence of str, optional
        Link names of the end-effector frames; default the leaf links, depth-first.

    Returns
    -------
    SpatialRobot
        Named after the URDF's ``<robot name>``.

    Raises
    ------
    ValueError
        ``urdf: ...`` for a file that cannot be parsed, a link without ``<inertial>`` (other
        than a massless frame on a fixed joint), a zero or negative mass, an inertia that is not
        positive semi-definite, a cycle or a link with several parents, several roots, a joint
        naming a missing link, an unknown or unsupported joint type (``planar``, ``floating``
        inside the tree), mimic joints, a zero axis or no moving joint; ``base_link: ...`` and
        ``end_effectors: ...`` for unknown or unsupported choices.
    """
    urdf = _parse(path)
    links: dict[str, Any] = {}
    for link in urdf.robot.links:
        if link.name in links:
            raise _fail(f"two links are named {link.name!r}")
        links[link.name] = link
    parent_of = _check_joints(links, list(urdf.robot.joints))
    children: dict[str, list[Any]] = {name: [] for name in links}
    for j in urdf.robot.joints:
        children[j.parent].append(j)
    base = _base(_root(links, parent_of, children), base_link, links, children)
    builder = _Builder(links, children)
    builder.bodies.append(_Body(name=base, parent=-1))
    _add_link(builder.bodies[0], np.eye(4), _inertial(links[base], True))
    builder.visit(base, 0, np.eye(4))
    return _robot(builder, end_effectors, str(urdf.robot.name))


def model_path(name: str) -> str:
    """Path of a URDF shipped in ``spacerobot/models`` (``"satellite_7dof"``, ...).

    Raises
    ------
    ValueError
        If no such model is shipped.
    """
    resource = importlib.resources.files("spacerobot") / "models" / f"{name}.urdf"
    if not resource.is_file():
        raise ValueError(f"name: no shipped model {name!r}")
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
