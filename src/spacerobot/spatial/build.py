"""Spatial robots from numbers: :func:`spatial_robot` (a tree given as plain arrays),
:func:`random_spatial_robot` (a random tree, for tests and benchmarks) and :func:`from_planar`
(a planar robot as a special case of a spatial one). URDF files are read by
:mod:`spacerobot.spatial.urdf`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot._errors import shown
from spacerobot.planar.model import PlanarRobot
from spacerobot.spatial.model import SpatialRobot

__all__ = ["from_planar", "random_spatial_robot", "spatial_robot"]

Array = NDArray[np.float64]


def spatial_robot(
    parents: Sequence[int],
    joint_types: Sequence[str],
    joint_axes: ArrayLike,
    joint_origins: ArrayLike,
    masses: ArrayLike,
    coms: ArrayLike,
    inertias: ArrayLike,
    *,
    body_names: Sequence[str] | None = None,
    joint_names: Sequence[str] | None = None,
    frames: Mapping[str, tuple[int, ArrayLike]] | None = None,
    end_effectors: Sequence[str] | None = None,
    name: str = "spatial",
    mimic: Sequence[tuple[str, str, float, float]] = (),
) -> SpatialRobot:
    """Build a spatial free-floating robot from plain numbers (SI units).

    Parameters
    ----------
    parents : sequence of int, length n
        Parent body of each body 1..n (0 is the base); each smaller than its child.
    joint_types : sequence of str, length n
        ``"revolute"``, ``"continuous"`` or ``"prismatic"``.
    joint_axes : array_like, shape (n, 3)
        Joint axes in the joint frames (normalised here).
    joint_origins : array_like, shape (n, 4, 4)
        Joint frame placements in the parent body frames at zero joint position.
    masses : array_like, shape (n + 1,)
        Body masses in kg, base first; zero is allowed where the mass matrix stays regular.
    coms : array_like, shape (n + 1, 3)
        CoMs in the body frames (m).
    inertias : array_like, shape (n + 1, 3, 3)
        Inertias about the CoMs in body axes (kg m^2).
    body_names, joint_names : sequence of str, optional
        Default ``base, body1..bodyn`` and ``joint1..jointn``.
    frames : dict, optional
        Extra frames, ``name -> (body, placement (4, 4))``.
    end_effectors : sequence of str, optional
        End-effector frame names; default the leaf bodies.
    name : str, optional
        A label.
    mimic : sequence of (str, str, float, float), optional
        Followers ``(joint, master, multiplier, offset)``; see :class:`SpatialRobot`.

    Returns
    -------
    SpatialRobot
    """
    n = len(parents)
    frames = frames or {}
    return SpatialRobot(
        body_names=tuple(body_names or ["base", *(f"body{i}" for i in range(1, n + 1))]),
        parents=tuple(parents),
        joint_names=tuple(joint_names or [f"joint{i}" for i in range(1, n + 1)]),
        joint_types=tuple(joint_types),
        joint_axes=np.asarray(joint_axes, dtype=np.float64).reshape(-1, 3),
        joint_origins=np.asarray(joint_origins, dtype=np.float64).reshape(-1, 4, 4),
        masses=np.asarray(masses, dtype=np.float64),
        coms=np.asarray(coms, dtype=np.float64),
        inertias=np.asarray(inertias, dtype=np.float64),
        frame_names=tuple(frames),
        frame_bodies=tuple(b for b, _ in frames.values()),
        frame_placements=np.array([T for _, T in frames.values()], dtype=np.float64).reshape(
            len(frames), 4, 4
        ),
        end_effectors=tuple(end_effectors or ()),
        name=name,
        mimic=tuple(mimic),
    )


def _random_rotation(rng: np.random.Generator) -> Array:
    Q, R = np.linalg.qr(rng.standard_normal((3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


def _random_placement(rng: np.random.Generator, reach: float) -> Array:
    T = np.eye(4)
    T[:3, :3] = _random_rotation(rng)
    T[:3, 3] = rng.uniform(-reach, reach, 3)
    return T


def _random_inertia(rng: np.random.Generator, scale: float) -> Array:
    """R diag(d) R^T with principal moments that satisfy the triangle inequality."""
    x = rng.uniform(0.2, 1.0, 3) * scale  # second moments of the mass distribution
    d = np.array([x[1] + x[2], x[0] + x[2], x[0] + x[1]])
    R = _random_rotation(rng)
    return R @ np.diag(d) @ R.T


def _random_preorder_parents(rng: np.random.Generator, n: int) -> list[int]:
    """Random parents with bodies numbered depth-first (every subtree is a contiguous range).

    Each body hangs from a random body on the path from the root to the previous body, which
    is the order Pinocchio's algorithms require.
    """
    parents: list[int] = []
    path = [0]
    for i in range(1, n + 1):
        parent = path[int(rng.integers(0, len(path)))]
        parents.append(parent)
        path = [*path[: path.index(parent) + 1], i]
    return parents


def random_spatial_robot(
    rng: np.random.Generator,
    n_joints: int,
    *,
    parents: Sequence[int] | None = None,
    prismatic: float = 0.2,
    name: str | None = None,
) -> SpatialRobot:
    """A random tree: random parents, joint types, axes, placements and inertial data.

    Masses: base 100-500 kg, links 2-10 kg; joint origins rotated at random and offset up to
    0.5 m per axis; CoMs offset up to 0.3 m (the base up to 0.1 m); inertias rotated, with
    principal moments satisfying the triangle inequality. Each leaf body carries an extra
    frame ``ee<k>`` at a random placement, and these are the end-effectors.

    Parameters
    ----------
    rng : numpy.random.Generator
        The only source of randomness.
    n_joints : int
        n >= 1.
    parents : sequence of int, optional
        Fix the topology (``parents[i - 1] < i``); default random, bodies numbered
        depth-first (each subtree a contiguous range of indices, as Pinocchio needs).
    prismatic : float, optional
        Probability that a joint is prismatic (the others are revolute or continuous).
    name : str, optional
        A label; default ``random-<n>``.

    Returns
    -------
    SpatialRobot
    """
    n = int(n_joints)
    if n < 1:
        raise ValueError(f"n_joints: expected a positive integer, got {shown(n_joints)}")
    par = _random_preorder_parents(rng, n) if parents is None else list(parents)
    types = [
        "prismatic" if rng.uniform() < prismatic else str(rng.choice(["revolute", "continuous"]))
        for _ in range(n)
    ]
    masses = np.concatenate([[rng.uniform(100.0, 500.0)], rng.uniform(2.0, 10.0, n)])
    coms = np.concatenate([rng.uniform(-0.1, 0.1, (1, 3)), rng.uniform(-0.3, 0.3, (n, 3))])
    inertias = [_random_inertia(rng, 0.5 * masses[0])] + [
        _random_inertia(rng, 0.05 * m) for m in masses[1:]
    ]
    leaves = [i for i in range(n + 1) if i not in set(par)]
    frames = {f"ee{k}": (b, _random_placement(rng, 0.3)) for k, b in enumerate(leaves)}
    return spatial_robot(
        par,
        types,
        rng.standard_normal((n, 3)),
        [_random_placement(rng, 0.5) for _ in range(n)],
        masses,
        coms,
        inertias,
        frames=frames,
        end_effectors=tuple(frames),
        name=name or f"random-{n}",
    )


def from_planar(robot: PlanarRobot, *, out_of_plane_inertia: float | None = None) -> SpatialRobot:
    """A planar robot as a spatial one: revolute-z joints in the base's xy-plane.

    Body 0 (``base``) has its frame at the base CoM; joint 1 sits at ``(b0, 0, 0)`` turned by
    the mount angle about z; joint i+1 at ``(L_i, 0, 0)`` in link i; link i's CoM at
    ``(a_i, 0, 0)``; the end-effector frame ``end_effector`` at ``(L_n, 0, 0)`` in link n.
    Planar motion is the special case ``q = [x0, y0, 0, 0, 0, sin(theta0/2), cos(theta0/2),
    q_m]`` with ``v`` having no z, roll or pitch components.

    Parameters
    ----------
    robot : PlanarRobot
    out_of_plane_inertia : float, optional
        Ixx = Iyy of every body in kg m^2 (they cannot affect planar motion); default each
        body's Izz.

    Returns
    -------
    SpatialRobot
    """
    n = robot.n_joints
    izz = (robot.base_inertia, *robot.link_inertias)
    inertias = [np.diag([out_of_plane_inertia or I, out_of_plane_inertia or I, I]) for I in izz]
    origins = []
    for i in range(n):
        T = np.eye(4)
        if i == 0:
            c, s = np.cos(robot.mount_angle), np.sin(robot.mount_angle)
            T[:2, :2] = [[c, -s], [s, c]]
            T[0, 3] = robot.b0
        else:
            T[0, 3] = robot.link_lengths[i - 1]
        origins.append(T)
    tip = np.eye(4)
    tip[0, 3] = robot.link_lengths[-1]
    coms = np.zeros((n + 1, 3))
    coms[1:, 0] = robot.a
    return spatial_robot(
        list(range(n)),
        ["revolute"] * n,
        np.tile([0.0, 0.0, 1.0], (n, 1)),
        origins,
        np.array([robot.base_mass, *robot.link_masses]),
        coms,
        inertias,
        body_names=["base", *(f"link{i}" for i in range(1, n + 1))],
        frames={"end_effector": (n, tip)},
        end_effectors=("end_effector",),
        name=f"{robot.name}-spatial",
    )
