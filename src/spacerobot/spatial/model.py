"""Spatial free-floating robot model: a kinematic tree of rigid bodies as frozen data.

Body 0 is the free-floating base; bodies 1..n_t each hang from one single-dof joint (revolute,
continuous or prismatic) on a parent body with a smaller index, so any tree is allowed (several
arms, a branch in the middle of a chain). Fixed joints do not appear: :func:`load_urdf` merges
them into their parent body and keeps the merged links as frames.

A tree joint may follow another one (a URDF mimic joint loaded with ``mimic="follow"``):
``q_j = multiplier * q_master + offset``. Such a robot has n = n_t - (number of followers)
joint coordinates, and every public function takes and returns quantities in those
coordinates: with the constant coupling ``q_tree = G q + offset`` (G of shape (6+n_t, 6+n),
the identity on the base), ``H = G^T H_tree G``, ``c = G^T c_tree``, frame Jacobians
``J_tree G``, and the generalized forces ``tau`` are conjugate to the coordinates
(``tau = G^T tau_tree``: the torque at a master joint with its followers unactuated).

Conventions (those of Pinocchio's free-flyer root joint, so numbers compare directly):

* ``q = [p0 (3), quat0 (4: x, y, z, w), q_1..q_n]``: the base frame's origin in the world, the
  base attitude as a unit quaternion (renormalised wherever it is used; a zero or non-finite
  one is an error), the joint positions (rad or m; continuous joints are plain angles, nq = 1).
* ``v = [v0 (3), w0 (3), qd_1..qd_n]``: the linear velocity of the base frame's origin and the
  base angular velocity, both in the BASE frame, then the joint rates. ``dq/dt`` follows from
  :func:`~spacerobot.spatial.configuration_derivative`.

Glossary
--------
m_i, c_i, I_i : mass (kg), CoM in the body frame (m) and inertia about the CoM in body axes
                (kg m^2) of body i = 0 (base) .. n_t; a body may be massless if the mass matrix
                stays regular (it carries bodies that have mass).
n_t, n        : number of tree joints, and of joint coordinates (n_t less the followers).
G             : constant coupling of the coordinates to the tree joints (identity without
                followers).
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
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from spacerobot._errors import shown
from spacerobot.spatial import _packing as _k
from spacerobot.spatial.coupling import coupling as coupling_of
from spacerobot.spatial.coupling import full_coupling, tree_states
from spacerobot.spatial.regularity import SingularMassMatrixError, check_regular
from spacerobot.spatial.tolerances import PSD_TOL, ROT_TOL

if TYPE_CHECKING:
    from spacerobot.spatial.mount import Spacecraft

__all__ = [
    "JOINT_TYPES",
    "LoadReport",
    "SingularMassMatrixError",
    "SpatialRobot",
    "full_coupling",
    "tree_states",
]

Array = NDArray[np.float64]
JOINT_TYPES = ("revolute", "continuous", "prismatic")
"""Joint types inside the tree; ``continuous`` is a revolute joint without limits."""


_MIMIC_PHRASES = {
    "independent": "loaded as independent joints",
    "follow": "following their masters",
    "lock": "locked",
}


@dataclasses.dataclass(frozen=True)
class LoadReport:
    """What :func:`~spacerobot.spatial.load_urdf` did with a file: merged, locked, mimic, ignored.

    Parameters
    ----------
    source : str
        The file's path.
    merged : tuple of (str, str)
        ``(link, body)``: each link joined to a body by fixed (or locked) joints, whose inertia
        was merged into that body; the link stays a frame.
    locked : tuple of (str, float)
        ``(joint, position)``: each moving joint fixed at that position (``lock_joints``, or a
        mimic joint with ``mimic="lock"``) and merged like a fixed joint.
    mimic : tuple of (str, str, float, float, str)
        ``(joint, master, multiplier, offset, handling)`` for every mimic joint, handling
        ``"independent"``, ``"follow"`` or ``"lock"``.
    ignored : tuple of str
        What was read but has no effect (zero-mass ``<inertial>`` blocks, visuals, collisions,
        limits, ...), one phrase each.
    notes : tuple of str
        What was read otherwise than written, one phrase each (an XML version read as 1.0,
        inertias projected by ``inertia_fix``).
    sources : tuple of str
        The URDF files read, in order, where ``source`` describes more than one (a robot from
        :func:`~spacerobot.mount`: one per arm); default none (``source`` is the file).
    """

    source: str
    merged: tuple[tuple[str, str], ...] = ()
    locked: tuple[tuple[str, float], ...] = ()
    mimic: tuple[tuple[str, str, float, float, str], ...] = ()
    ignored: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    sources: tuple[str, ...] = ()

    def summary(self) -> str:
        """One line for a log or the CLI (counts, and the first few locked joints)."""
        parts = [f"merged {len(self.merged)} link(s) into their bodies"]
        if self.locked:
            shown = ", ".join(f"{j} = {v:g}" for j, v in self.locked[:3])
            parts.append(f"locked {shown}" + (", ..." if len(self.locked) > 3 else ""))
        for how, phrase in _MIMIC_PHRASES.items():
            count = sum(1 for m in self.mimic if m[4] == how)
            if count:
                parts.append(f"{count} mimic joint(s) {phrase}")
        if self.ignored:
            parts.append("ignored " + "; ".join(self.ignored))
        parts.extend(self.notes)
        return f"{self.source}: " + "; ".join(parts)


@dataclasses.dataclass(frozen=True, eq=False)
class SpatialRobot:
    """Parameters of a spatial free-floating robot: a tree of n_t + 1 rigid bodies (SI units).

    Without followers (``mimic``) the number of joint coordinates n equals n_t.

    Use :func:`~spacerobot.spatial.build.spatial_robot` or :func:`~spacerobot.load_urdf` to build one; arrays are
    stored read-only.

    Parameters
    ----------
    body_names : tuple of str, length n_t + 1
        Body 0 is the base. Each body is also a frame (identity placement).
    parents : tuple of int, length n_t
        lambda(i) for bodies i = 1..n_t; ``parents[i - 1] < i``.
    joint_names : tuple of str, length n_t
        Joint i connects body lambda(i) to body i.
    joint_types : tuple of str, length n_t
        Each one of :data:`JOINT_TYPES`.
    joint_axes : ndarray, shape (n_t, 3)
        Unit joint axes in the joint frame.
    joint_origins : ndarray, shape (n_t, 4, 4)
        Homogeneous placement of joint frame i in the parent body frame at q_i = 0.
    masses : ndarray, shape (n_t + 1,)
        m_i in kg, non-negative (a massless body must carry bodies with mass).
    coms : ndarray, shape (n_t + 1, 3)
        c_i, the CoM in the body frame, in m.
    inertias : ndarray, shape (n_t + 1, 3, 3)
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
    mimic : tuple of (str, str, float, float), optional
        Followers: ``(joint, master, multiplier, offset)`` makes tree joint ``joint`` follow
        ``master`` (``q = multiplier * q_master + offset``); a master is not a follower.
        Default none.
    load_report : LoadReport, optional
        What the URDF loader did (None for robots built otherwise).
    spacecraft : Spacecraft, optional
        The spacecraft body that :func:`~spacerobot.mount` made the base of (its mass,
        inertia, picture box and mount), as data; None for other robots. The dynamics read
        the arrays above only.

    Raises
    ------
    ValueError
        For inconsistent lengths, a parent index that is not smaller than its child, an unknown
        joint type, a zero axis, a non-rigid placement, a negative mass, an inertia that is
        not symmetric positive semi-definite, duplicate names, an unknown end-effector or an
        invalid follower; the message names the field. :class:`SingularMassMatrixError` (a
        ValueError) if massless or inertia-free bodies make the mass matrix singular (checked
        at the neutral and at a random configuration).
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
    mimic: tuple[tuple[str, str, float, float], ...] = ()
    load_report: LoadReport | None = None
    spacecraft: Spacecraft | None = None

    #: The engine that runs this robot (:func:`spacerobot.engines.engine_for`).
    ENGINE: ClassVar[str] = "spacerobot.spatial"

    def __post_init__(self) -> None:
        _normalise_fields(self)
        _validate(self)
        tree, geom, frames = _pack(self)
        object.__setattr__(self, "_tree", tree)
        object.__setattr__(self, "_geom", geom)
        object.__setattr__(self, "_frames", frames)
        # the single-state ABA's tree and nv (None where followers need the coupled solve)
        object.__setattr__(self, "_aba_tree", None if self.mimic else (tree, geom, self.nv))
        names = {name: i for i, name in enumerate(self.body_names + self.frame_names)}
        object.__setattr__(self, "_frame_index", names)
        coordinates, coupling, G, offset = coupling_of(self)
        object.__setattr__(self, "_coordinates", coordinates)
        object.__setattr__(self, "_coupling", coupling)
        object.__setattr__(self, "_G", G)
        object.__setattr__(self, "_offset", offset)
        check_regular(self)

    @property
    def n_joints(self) -> int:
        """n, the number of joint coordinates (tree joints less the followers)."""
        return len(self.parents) - len(self.mimic)

    @property
    def n_tree_joints(self) -> int:
        """n_t, the number of tree joints (= bodies after the base)."""
        return len(self.parents)

    def scaled(
        self, mass_factors: Any, inertia_factors: Any, *, name: str | None = None
    ) -> SpatialRobot:
        """A copy with each body's mass and rotational inertia multiplied by a factor (base
        first), named ``name`` (default the same name).

        Parameters
        ----------
        mass_factors, inertia_factors : array_like, shape (n_t + 1,)
            Factors for bodies 0..n_t.
        """
        fm = np.asarray(mass_factors, dtype=np.float64)
        fi = np.asarray(inertia_factors, dtype=np.float64)
        if fm.shape != (self.n_bodies,) or fi.shape != (self.n_bodies,):
            raise ValueError(
                f"mass_factors and inertia_factors need {self.n_bodies} entries (base first)"
            )
        return dataclasses.replace(
            self,
            masses=self.masses * fm,
            inertias=self.inertias * fi[:, None, None],
            name=self.name if name is None else name,
        )

    @property
    def n_bodies(self) -> int:
        """n_t + 1, the number of rigid bodies (base included)."""
        return len(self.parents) + 1

    @property
    def nq(self) -> int:
        """7 + n, the length of the configuration ``q``."""
        return 7 + self.n_joints

    @property
    def nv(self) -> int:
        """6 + n, the length of the velocity ``v``."""
        return 6 + self.n_joints

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """The joints whose positions are ``q[7:]`` (and rates ``v[6:]``): every tree joint but
        the followers, in tree order."""
        names: tuple[str, ...] = self._coordinates  # type: ignore[attr-defined]
        return names

    @property
    def coupled(self) -> bool:
        """Whether some tree joints follow others (``mimic`` is not empty)."""
        return bool(self.mimic)

    @property
    def coupling(self) -> Array:
        """The compiled kernels' coupling table, (n_t, 3) read-only: per tree joint its
        coordinate index, multiplier and offset; shape (0, 3) for a robot without followers."""
        table: Array = self._coupling  # type: ignore[attr-defined]
        return table

    @property
    def coupling_matrix(self) -> Array:
        """G_m, (n_t, n) read-only: tree joint positions ``G_m q[7:] + coupling_offset``."""
        G: Array = self._G  # type: ignore[attr-defined]
        return G

    @property
    def coupling_offset(self) -> Array:
        """The tree joint positions at zero coordinates, (n_t,) read-only."""
        offset: Array = self._offset  # type: ignore[attr-defined]
        return offset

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
            raise ValueError(f"frame: no frame named {shown(name)}; frames: {', '.join(index)}")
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
        raise ValueError(
            f"{field}: expected numbers of shape {shape}, got {shown(value)}"
        ) from None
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
    set_("mimic", _normalise_mimic(robot.mimic))
    for field in ("parents", "frame_bodies"):
        values = getattr(robot, field)
        if not all(isinstance(p, int | np.integer) and not isinstance(p, bool) for p in values):
            raise ValueError(f"{field}: expected integers, got {shown(values)}")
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
            raise ValueError(
                f"joint_axes[{j}]: the axis of joint {shown(robot.joint_names[j])} is zero"
            )
    if n:
        set_("joint_axes", _float_array("joint_axes", axes / norms[:, None], (n, 3)))
    if not robot.end_effectors:
        has_child = set(robot.parents)
        set_(
            "end_effectors", tuple(b for i, b in enumerate(robot.body_names) if i not in has_child)
        )


def _normalise_mimic(mimic: Any) -> tuple[tuple[str, str, float, float], ...]:
    out = []
    for k, entry in enumerate(mimic):
        try:
            joint, master, multiplier, offset = entry
            values = (float(multiplier), float(offset))
        except (TypeError, ValueError):
            raise ValueError(
                f"mimic[{k}]: expected (joint, master, multiplier, offset), got {shown(entry)}"
            ) from None
        if isinstance(multiplier, bool) or isinstance(offset, bool):
            raise ValueError(f"mimic[{k}]: multiplier and offset must be numbers, not booleans")
        if not all(np.isfinite(values)):
            raise ValueError(f"mimic[{k}]: multiplier and offset must be finite")
        out.append((str(joint), str(master), *values))
    return tuple(out)


def _check_placement(field: str, T: Array) -> None:
    R = T[:3, :3]
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], rtol=0.0, atol=ROT_TOL):
        raise ValueError(f"{field}: the last row of a homogeneous transform must be [0, 0, 0, 1]")
    if np.abs(R @ R.T - np.eye(3)).max() > ROT_TOL or np.linalg.det(R) < 0:
        raise ValueError(f"{field}: the rotation block is not a proper rotation matrix")


def _check_inertia(field: str, I: Array) -> None:
    scale = max(1.0, float(np.abs(I).max()))
    if np.abs(I - I.T).max() > PSD_TOL * scale:
        raise ValueError(f"{field}: the inertia matrix must be symmetric")
    if np.linalg.eigvalsh(I).min() < -PSD_TOL * scale:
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
            raise ValueError(f"joint_types[{j}]: unknown joint type {shown(t)}; use {JOINT_TYPES}")
    for j in range(n):
        _check_placement(f"joint_origins[{j}]", robot.joint_origins[j])
    for f, b in enumerate(robot.frame_bodies):
        if not 0 <= b <= n:
            raise ValueError(f"frame_bodies[{f}]: no body {b} (bodies 0..{n})")
        _check_placement(f"frame_placements[{f}]", robot.frame_placements[f])
    for i in range(n + 1):
        if robot.masses[i] < 0:
            raise ValueError(f"masses[{i}]: must be non-negative, got {robot.masses[i]}")
        _check_inertia(f"inertias[{i}]", robot.inertias[i])
    names = robot.body_names + robot.frame_names
    if len(set(names)) != len(names):
        raise ValueError("frame_names: body and frame names must be unique")
    if len(set(robot.joint_names)) != n:
        raise ValueError("joint_names: joint names must be unique")
    for e in robot.end_effectors:
        if e not in names:
            raise ValueError(f"end_effectors: no body or frame named {shown(e)}")
    _validate_mimic(robot)


def _validate_mimic(robot: SpatialRobot) -> None:
    followers = [m[0] for m in robot.mimic]
    if len(set(followers)) != len(followers):
        raise ValueError("mimic: a joint follows two masters")
    for k, (joint, master, _, _) in enumerate(robot.mimic):
        for role, name in (("joint", joint), ("master", master)):
            if name not in robot.joint_names:
                raise ValueError(f"mimic[{k}]: no tree joint named {shown(name)} ({role})")
        if master in followers:
            raise ValueError(
                f"mimic[{k}]: master {shown(master)} of {shown(joint)} is itself a follower; "
                "give the first master of the chain with the multipliers and offsets composed"
            )


# --------------------------------------------------------------------------- coupling


# --------------------------------------------------------------------------- packing


def _pack(robot: SpatialRobot) -> tuple[NDArray[np.int64], Array, Array]:
    """The kernels' (tree, geom, frames) arrays; see the layout in ``_kernels``."""
    n = robot.n_tree_joints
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
