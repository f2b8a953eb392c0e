"""Spatial free-floating robot model: a kinematic tree of rigid bodies as frozen data.

Body 0 is the free-floating base; bodies 1..n each hang from one single-dof joint (revolute,
continuous or prismatic) on a parent body with a smaller index, so any tree is allowed (several
arms, a branch in the middle of a chain). Fixed joints do not appear: :func:`load_urdf` merges
them into their parent body and keeps the merged links as frames.

Conventions (those of Pinocchio's free-flyer root joint, so numbers compare directly):

* ``q = [p0 (3), quat0 (4: x, y, z, w), q_1..q_n]``: the base frame's origin in the world, the
  base attitude as a unit quaternion (renormalised wherever it is used), the joint positions
  (rad or m; continuous joints are plain angles, nq = 1).
* ``v = [v0 (3), w0 (3), qd_1..qd_n]``: the linear velocity of the base frame's origin and the
  base angular velocity, both in the BASE frame, then the joint rates. ``dq/dt`` follows from
  :func:`~spacerobot.spatial.configuration_derivative`.

Glossary
--------
m_i, c_i, I_i : mass (kg), CoM in the body frame (m) and inertia about the CoM in body axes
                (kg m^2) of body i = 0 (base) .. n.
lambda(i)     : parent body of body i (``parents[i - 1]``), ``lambda(i) < i``.
X_i(q_i)      : placement of body i in its parent: the joint origin (``joint_origins[i - 1]``,
                parent frame to joint frame at q_i = 0), then the joint motion along or about
                the unit axis ``joint_axes[i - 1]`` (joint-frame coordinates).

References
----------
Featherstone (2008), *Rigid Body Dynamics Algorithms*, ch. 4 (kinematic trees); Pinocchio
``JointModelFreeFlyer`` (Carpentier et al. 2019).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot.planar.model import PlanarRobot
from spacerobot.spatial import _packing as _k

__all__ = ["JOINT_TYPES", "SpatialRobot", "from_planar", "random_spatial_robot", "spatial_robot"]

Array = NDArray[np.float64]
JOINT_TYPES = ("revolute", "continuous", "prismatic")
"""Joint types inside the tree; ``continuous`` is a revolute joint without limits."""

_ROT_TOL = 1e-9  # orthonormality of joint origins and frame placements
_PSD_TOL = 1e-12  # relative tolerance on inertia eigenvalues and symmetry


@dataclasses.dataclass(frozen=True, eq=False)
class SpatialRobot:
    """Parameters of a spatial free-floating robot: a tree of n + 1 rigid bodies (SI units).

    Use :func:`spatial_robot` or :func:`~spacerobot.spatial.load_urdf` to build one; arrays are
    stored read-only.

    Parameters
    ----------
    body_names : tuple of str, length n + 1
        Body 0 is the base. Each body is also a frame (identity placement).
    parents : tuple of int, length n
        lambda(i) for bodies i = 1..n; ``parents[i - 1] < i``.
    joint_names : tuple of str, length n
        Joint i connects body lambda(i) to body i.
    joint_types : tuple of str, length n
        Each one of :data:`JOINT_TYPES`.
    joint_axes : ndarray, shape (n, 3)
        Unit joint axes in the joint frame.
    joint_origins : ndarray, shape (n, 4, 4)
        Homogeneous placement of joint frame i in the parent body frame at q_i = 0.
    masses : ndarray, shape (n + 1,)
        m_i in kg, positive.
    coms : ndarray, shape (n + 1, 3)
        c_i, the CoM in the body frame, in m.
    inertias : ndarray, shape (n + 1, 3, 3)
        I_i about the CoM in body axes, in kg m^2; symmetric positive semi-definite.
    frame_names : tuple of str, optional
        Extra frames (for example links merged by fixed joints, tool points).
    frame_bodies : tuple of int, optional
        The body each extra frame is fixed to.
    frame_placements : ndarray, shape (k, 4, 4), optional
        Each extra frame's placement in its body frame.
    end_effectors : tuple of str, optional
        Names of the end-effector frames (body or extra frames); the first is the default of
        the kinematics functions. Default: the leaf bodies.
    name : str, optional
        A label used in reports.

    Raises
    ------
    ValueError
        For inconsistent lengths, a parent index that is not smaller than its child, an unknown
        joint type, a zero axis, a non-rigid placement, a non-positive mass, an inertia that is
        not symmetric positive semi-definite, duplicate names or an unknown end-effector; the
        message names the field.
    """

    body_names: tuple[str, ...]
    parents: tuple[int, ...]
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]
    joint_axes: Array
    joint_origins: Array
    masses: Array
    coms: Array
    inertias: Array
    frame_names: tuple[str, ...] = ()
    frame_bodies: tuple[int, ...] = ()
    frame_placements: Array = dataclasses.field(default_factory=lambda: np.zeros((0, 4, 4)))
    end_effectors: tuple[str, ...] = ()
    name: str = "spatial"

    def __post_init__(self) -> None:
        _normalise_fields(self)
        _validate(self)
        tree, geom, frames = _pack(self)
        object.__setattr__(self, "_tree", tree)
        object.__setattr__(self, "_geom", geom)
        object.__setattr__(self, "_frames", frames)
        names = {name: i for i, name in enumerate(self.body_names + self.frame_names)}
        object.__setattr__(self, "_frame_index", names)

    @property
    def n_joints(self) -> int:
        """n, the number of joint dofs (= bodies after the base)."""
        return len(self.parents)

    @property
    def n_bodies(self) -> int:
        """n + 1, the number of rigid bodies (base included)."""
        return len(self.parents) + 1

    @property
    def nq(self) -> int:
        """7 + n, the length of the configuration ``q``."""
        return 7 + len(self.parents)

    @property
    def nv(self) -> int:
        """6 + n, the length of the velocity ``v``."""
        return 6 + len(self.parents)

    @property
    def total_mass(self) -> float:
        """M, the total mass in kg."""
        return float(self.masses.sum())

    @property
    def all_frames(self) -> tuple[str, ...]:
        """Every frame name: the bodies, then the extra frames."""
        return self.body_names + self.frame_names

    @property
    def packed(self) -> tuple[NDArray[np.int64], Array, Array]:
        """The compiled kernels' inputs ``(tree, geom, frames)``, read-only.

        ``tree`` (n+1, 2) int64: parent body and joint type code per body; ``geom`` (n+1, 40):
        joint origin, axis and inertial data per body; ``frames`` (n+1+k, 13): body index and
        placement of every frame. Layouts: :mod:`spacerobot.spatial._kernels`.
        """
        return self._tree, self._geom, self._frames  # type: ignore[attr-defined]

    def frame_id(self, frame: str | None) -> int:
        """Row of ``frame`` in the packed frames (None: the first end-effector).

        Raises
        ------
        ValueError
            If no frame has that name.
        """
        name = self.end_effectors[0] if frame is None else frame
        index: dict[str, int] = self._frame_index  # type: ignore[attr-defined]
        if not isinstance(name, str) or name not in index:
            raise ValueError(f"frame: no frame named {name!r}; frames: {', '.join(index)}")
        return index[name]

    def neutral_configuration(self) -> Array:
        """q with the base at the origin, identity attitude and all joints at zero, (7+n,)."""
        q = np.zeros(self.nq)
        q[6] = 1.0
        return q


# --------------------------------------------------------------------------- validation


def _float_array(field: str, value: Any, shape: tuple[int, ...]) -> Array:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{field}: expected numbers of shape {shape}, got {value!r}") from None
    if arr.shape != shape:
        raise ValueError(f"{field}: expected shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{field}: must be finite")
    arr.setflags(write=False)
    return arr


def _normalise_fields(robot: SpatialRobot) -> None:
    n = len(robot.parents)
    k = len(robot.frame_names)
    set_ = lambda f, v: object.__setattr__(robot, f, v)
    for field in ("body_names", "joint_names", "joint_types", "frame_names", "end_effectors"):
        set_(field, tuple(str(s) for s in getattr(robot, field)))
    for field in ("parents", "frame_bodies"):
        values = getattr(robot, field)
        if not all(isinstance(p, int | np.integer) and not isinstance(p, bool) for p in values):
            raise ValueError(f"{field}: expected integers, got {values!r}")
        set_(field, tuple(int(p) for p in values))
    shapes = {
        "joint_axes": (n, 3),
        "joint_origins": (n, 4, 4),
        "masses": (n + 1,),
        "coms": (n + 1, 3),
        "inertias": (n + 1, 3, 3),
        "frame_placements": (k, 4, 4),
    }
    for field, shape in shapes.items():
        set_(field, _float_array(field, getattr(robot, field), shape))
    axes = robot.joint_axes
    norms = np.linalg.norm(axes, axis=1) if n else np.zeros(0)
    for j, nrm in enumerate(norms):
        if nrm < 1e-12:
            raise ValueError(f"joint_axes[{j}]: the axis of joint {robot.joint_names[j]!r} is zero")
    if n:
        set_("joint_axes", _float_array("joint_axes", axes / norms[:, None], (n, 3)))
    if not robot.end_effectors:
        has_child = set(robot.parents)
        set_(
            "end_effectors", tuple(b for i, b in enumerate(robot.body_names) if i not in has_child)
        )


def _check_placement(field: str, T: Array) -> None:
    R = T[:3, :3]
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], rtol=0.0, atol=_ROT_TOL):
        raise ValueError(f"{field}: the last row of a homogeneous transform must be [0, 0, 0, 1]")
    if np.abs(R @ R.T - np.eye(3)).max() > _ROT_TOL or np.linalg.det(R) < 0:
        raise ValueError(f"{field}: the rotation block is not a proper rotation matrix")


def _check_inertia(field: str, I: Array) -> None:
    scale = max(1.0, float(np.abs(I).max()))
    if np.abs(I - I.T).max() > _PSD_TOL * scale:
        raise ValueError(f"{field}: the inertia matrix must be symmetric")
    if np.linalg.eigvalsh(I).min() < -_PSD_TOL * scale:
        raise ValueError(f"{field}: the inertia matrix must be positive semi-definite")


def _validate_lengths(robot: SpatialRobot) -> None:
    n = len(robot.parents)
    if n < 1:
        raise ValueError("parents: the tree needs at least one joint (n >= 1)")
    for field, size in (("body_names", n + 1), ("joint_names", n), ("joint_types", n)):
        if len(getattr(robot, field)) != size:
            raise ValueError(f"{field}: expected {size} entries, got {len(getattr(robot, field))}")
    if len(robot.frame_bodies) != len(robot.frame_names):
        raise ValueError("frame_bodies: give one body per entry of frame_names")


def _validate(robot: SpatialRobot) -> None:
    _validate_lengths(robot)
    n = len(robot.parents)
    for i, p in enumerate(robot.parents, start=1):
        if not 0 <= p < i:
            raise ValueError(f"parents[{i - 1}]: body {i} needs a parent in 0..{i - 1}, got {p}")
    for j, t in enumerate(robot.joint_types):
        if t not in JOINT_TYPES:
            raise ValueError(f"joint_types[{j}]: unknown joint type {t!r}; use {JOINT_TYPES}")
    for j in range(n):
        _check_placement(f"joint_origins[{j}]", robot.joint_origins[j])
    for f, b in enumerate(robot.frame_bodies):
        if not 0 <= b <= n:
            raise ValueError(f"frame_bodies[{f}]: no body {b} (bodies 0..{n})")
        _check_placement(f"frame_placements[{f}]", robot.frame_placements[f])
    for i in range(n + 1):
        if robot.masses[i] <= 0:
            raise ValueError(f"masses[{i}]: must be positive, got {robot.masses[i]}")
        _check_inertia(f"inertias[{i}]", robot.inertias[i])
    names = robot.body_names + robot.frame_names
    if len(set(names)) != len(names):
        raise ValueError("frame_names: body and frame names must be unique")
    if len(set(robot.joint_names)) != n:
        raise ValueError("joint_names: joint names must be unique")
    for e in robot.end_effectors:
        if e not in names:
            raise ValueError(f"end_effectors: no body or frame named {e!r}")


# --------------------------------------------------------------------------- packing


def _pack(robot: SpatialRobot) -> tuple[NDArray[np.int64], Array, Array]:
    """The kernels' (tree, geom, frames) arrays; see the layout in ``_kernels``."""
    n = robot.n_joints
    tree = np.zeros((n + 1, 2), dtype=np.int64)
    tree[0] = (-1, _k.BASE)
    geom = np.zeros((n + 1, _k.G_WIDTH))
    for i in range(1, n + 1):
        kind = _k.PRISMATIC if robot.joint_types[i - 1] == "prismatic" else _k.REVOLUTE
        tree[i] = (robot.parents[i - 1], kind)
        T, a = robot.joint_origins[i - 1], robot.joint_axes[i - 1]
        Ro = T[:3, :3]
        hat = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
        geom[i, _k.G_R : _k.G_R + 9] = Ro.ravel()
        geom[i, _k.G_P : _k.G_P + 3] = T[:3, 3]
        geom[i, _k.G_A : _k.G_A + 3] = a
        geom[i, _k.G_K : _k.G_K + 9] = (Ro @ hat).ravel()
        geom[i, _k.G_B : _k.G_B + 3] = Ro @ a
    geom[:, _k.G_M] = robot.masses
    geom[:, _k.G_C : _k.G_C + 3] = robot.coms
    geom[:, _k.G_I : _k.G_I + 9] = robot.inertias.reshape(n + 1, 9)
    k = len(robot.frame_names)
    frames = np.zeros((n + 1 + k, 13))
    frames[: n + 1, 0] = np.arange(n + 1)
    frames[: n + 1, 1:10] = np.eye(3).ravel()
    for f in range(k):
        T = robot.frame_placements[f]
        frames[n + 1 + f] = np.concatenate([[robot.frame_bodies[f]], T[:3, :3].ravel(), T[:3, 3]])
    for arr in (tree, geom, frames):
        arr.setflags(write=False)
    return tree, geom, frames


# --------------------------------------------------------------------------- constructors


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
        Body masses in kg, base first.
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
        raise ValueError(f"n_joints: expected a positive integer, got {n_joints!r}")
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
