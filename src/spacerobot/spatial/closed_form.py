"""Readable spatial kinematics in plain Python, for the checks that must not compile anything.

Building a spatial scenario from a file (``spacerobot validate``) needs the pose of the tool at
the start (the default circle is placed beside it, the default desired attitude is its
attitude). Importing the compiled kernels for one pose would cost seconds of start-up, so this
module walks the tree of the packed robot (:attr:`SpatialRobot.packed`) with ``math``, in the
same order of operations as ``forward_kinematics`` and ``frame_pose_into`` of
:mod:`spacerobot.spatial._kernels`; the tests check that the poses agree bit for bit.

References
----------
Featherstone (2008), ch. 4; the kernels' layouts in :mod:`spacerobot.spatial._kernels`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "START_MARGIN",
    "center_of_mass",
    "frame_pose",
    "position_jacobian",
    "position_sigma_min",
    "start_configuration",
]

from spacerobot.spatial._packing import G_A as _G_A
from spacerobot.spatial._packing import G_B as _G_B
from spacerobot.spatial._packing import G_C as _G_C
from spacerobot.spatial._packing import G_K as _G_K
from spacerobot.spatial._packing import G_M as _G_M
from spacerobot.spatial._packing import G_P as _G_P
from spacerobot.spatial._packing import G_R as _G_R
from spacerobot.spatial._packing import REVOLUTE as _REVOLUTE


def _base_rotation(q: Sequence[float]) -> list[float]:
    x, y, z, s = q[3], q[4], q[5], q[6]
    k = 1.0 / math.sqrt(x * x + y * y + z * z + s * s)
    x *= k
    y *= k
    z *= k
    s *= k
    return [
        1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * s), 2.0 * (x * z + y * s),
        2.0 * (x * y + z * s), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * s),
        2.0 * (x * z - y * s), 2.0 * (y * z + x * s), 1.0 - 2.0 * (x * x + y * y),
    ]  # fmt: skip


def _joint_local(g: Sequence[float], kind: int, th: float) -> tuple[list[float], list[float]]:
    """Rotation (row-major 9) and origin of a body in its parent at joint position th."""
    if kind == _REVOLUTE:
        c, s = math.cos(th), math.sin(th)
        u = 1.0 - c
        rot = [
            c * g[_G_R + 3 * r + k] + s * g[_G_K + 3 * r + k] + u * g[_G_B + r] * g[_G_A + k]
            for r in range(3)
            for k in range(3)
        ]
        return rot, [g[_G_P], g[_G_P + 1], g[_G_P + 2]]
    return [g[_G_R + r] for r in range(9)], [g[_G_P + r] + th * g[_G_B + r] for r in range(3)]


def _bodies(robot: Any, q: Sequence[float]) -> list[tuple[list[float], list[float]]]:
    """World rotation (row-major) and position relative to p0 of every body."""
    tree, geom, _ = robot.packed
    out = [(_base_rotation(q), [0.0, 0.0, 0.0])]
    for i in range(1, tree.shape[0]):
        g = [float(x) for x in geom[i]]
        Rl, pl = _joint_local(g, int(tree[i, 1]), q[6 + i])
        Rp, pp = out[int(tree[i, 0])]
        R = [0.0] * 9
        p = [0.0] * 3
        for r in range(3):
            a0, a1, a2 = Rp[3 * r], Rp[3 * r + 1], Rp[3 * r + 2]
            for k in range(3):
                R[3 * r + k] = a0 * Rl[k] + a1 * Rl[3 + k] + a2 * Rl[6 + k]
            p[r] = pp[r] + a0 * pl[0] + a1 * pl[1] + a2 * pl[2]
        out.append((R, p))
    return out


def _tree_configuration(robot: Any, q: Sequence[float]) -> list[float]:
    """The tree's configuration of coordinates q (a robot's mimic followers set from their
    masters), as floats."""
    if robot.coupled:
        from spacerobot.spatial.model import tree_states

        QT, _ = tree_states(robot, np.asarray(q, dtype=np.float64).reshape(1, -1), np.zeros((1, 0)))
        q = QT[0]
    return [float(v) for v in q]


def frame_pose(robot: Any, q: Sequence[float], frame: str | None = None) -> NDArray[np.float64]:
    """World placement (4, 4) of a frame (default the first end-effector) at one q (7 + n,)
    (the coordinates: a robot's mimic followers are set from their masters first)."""
    _, _, frames = robot.packed
    qs = _tree_configuration(robot, q)
    f = robot.frame_id(frame)
    fr = [float(x) for x in frames[f]]
    R, p = _bodies(robot, qs)[int(fr[0])]
    T = np.zeros((4, 4))
    for r in range(3):
        for k in range(3):
            T[r, k] = R[3 * r] * fr[1 + k] + R[3 * r + 1] * fr[4 + k] + R[3 * r + 2] * fr[7 + k]
        T[r, 3] = (p[r] + R[3 * r] * fr[10] + R[3 * r + 1] * fr[11] + R[3 * r + 2] * fr[12]) + qs[r]
    T[3, 3] = 1.0
    return T


def center_of_mass(robot: Any, q: Sequence[float]) -> NDArray[np.float64]:
    """System centre of mass (3,) in the world frame at one configuration q (7 + n,)."""
    _, geom, _ = robot.packed
    qs = _tree_configuration(robot, q)
    total = 0.0
    acc = [0.0, 0.0, 0.0]
    for (R, p), g in zip(_bodies(robot, qs), geom, strict=True):
        m = float(g[_G_M])
        c = [float(g[_G_C + k]) for k in range(3)]
        for r in range(3):
            acc[r] += m * (p[r] + R[3 * r] * c[0] + R[3 * r + 1] * c[1] + R[3 * r + 2] * c[2])
        total += m
    return np.array([acc[r] / total + qs[r] for r in range(3)])


# --------------------------------------------------------------------------- the default start
#
# Where no home is given, the joints start at the most dexterous posture a deterministic search
# finds: the largest sigma_min of the tool position's Jacobian (base held) over the task's
# revolute coordinates, each within +-START_SPAN rad of zero, with the tool at least
# START_HEIGHT times the arm's reach on the outer side of the mounting plane. Candidates: the
# neutral configuration, then START_SAMPLES points of a Halton sequence; the best is refined by
# a coordinate search with the steps START_STEPS. Every position is a multiple of START_GRID rad.
START_SAMPLES = 64
START_SPAN = math.pi / 2
START_STEPS = (0.2, 0.1, 0.05)
START_GRID = 0.05
START_HEIGHT = 0.25
START_MARGIN = 10.0  # the start must clear the run's singularity threshold this many times
_PRIMES = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71, 73, 79)
_MAX_SWEEPS = 50


def _cross(a: Sequence[float], b: Sequence[float]) -> list[float]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _rotate(R: Sequence[float], x: Sequence[float]) -> list[float]:
    return [R[3 * r] * x[0] + R[3 * r + 1] * x[1] + R[3 * r + 2] * x[2] for r in range(3)]


def _tool_path(robot: Any, frame: str | None) -> tuple[int, list[int]]:
    """(the frame's row in the packed frames, the bodies from its body down to the base's
    child)."""
    tree, _, frames = robot.packed
    f = robot.frame_id(frame)
    b, path = int(frames[f][0]), []
    while b > 0:
        path.append(b)
        b = int(tree[b, 0])
    return f, path


def position_jacobian(
    robot: Any, q: Sequence[float], frame: str | None = None,
    task_joints: Sequence[int] | None = None,
) -> NDArray[np.float64]:  # fmt: skip
    """The tool position's Jacobian with the base held still, (3, k) for the k task joints
    (default all n), in world axes, m/rad or m/m: column j is ``a_j x (x - p_j)`` for a
    revolute joint (world axis a_j through p_j) and ``a_j`` for a prismatic one, in the
    coordinates (a master's column sums its followers', times their multipliers)."""
    J = _tree_jacobian(robot, _bodies(robot, _tree_configuration(robot, q)), frame)[1]
    if robot.coupled:
        J = J @ robot.coupling_matrix
    cols = range(robot.n_joints) if task_joints is None else task_joints
    return J[:, [int(c) for c in cols]]


def _tree_jacobian(
    robot: Any, bodies: list[tuple[list[float], list[float]]], frame: str | None
) -> tuple[list[float], NDArray[np.float64]]:
    """(the tool position relative to p0, the position Jacobian over the tree joints (3, n_t))
    from the bodies' world placements."""
    tree, geom, frames = robot.packed
    f, path = _tool_path(robot, frame)
    fr = [float(x) for x in frames[f]]
    R, p = bodies[int(fr[0])]
    tip = [p[r] + v for r, v in enumerate(_rotate(R, fr[10:13]))]
    J = np.zeros((3, robot.n_tree_joints))
    for i in path:
        Rp = bodies[int(tree[i, 0])][0]
        axis = _rotate(Rp, [float(geom[i, _G_B + r]) for r in range(3)])
        if int(tree[i, 1]) == _REVOLUTE:
            pi = bodies[i][1]
            J[:, i - 1] = _cross(axis, [tip[r] - pi[r] for r in range(3)])
        else:
            J[:, i - 1] = axis
    return tip, J


def position_sigma_min(
    robot: Any, q: Sequence[float], frame: str | None = None,
    task_joints: Sequence[int] | None = None,
) -> float:  # fmt: skip
    """Smallest singular value of the tool position's Jacobian over the task joints, with the
    base held still (:func:`position_jacobian`), m/rad.

    Zero where the arm is stretched or folded so that the tool cannot move in some direction;
    the free-floating J0 of the run loses the same direction there (the base's reaction moves
    the tool only as the joints do).
    """
    J = position_jacobian(robot, q, frame, task_joints)
    if J.shape[1] < 3:
        return 0.0
    return float(np.linalg.svd(J, compute_uv=False)[-1])


def _halton(count: int, dim: int) -> list[list[float]]:
    """The first ``count`` points (from index 1) of the Halton sequence in [0, 1)^dim."""
    points = []
    for i in range(1, count + 1):
        row = []
        for d in range(dim):
            base, f, r, k = _PRIMES[d % len(_PRIMES)], 1.0, 0.0, i
            while k > 0:
                f /= base
                r += f * (k % base)
                k //= base
            row.append(r)
        points.append(row)
    return points


class _Posture:
    """The search's objective: sigma_min at a posture of grid steps, or -1 where the posture
    leaves the box or puts the tool too close to (or behind) the mounting plane."""

    def __init__(self, robot: Any, frame: str | None, task_joints: Sequence[int] | None) -> None:
        self.robot, self.frame, self.task_joints = robot, frame, task_joints
        n = robot.n_joints
        tasks = range(n) if task_joints is None else task_joints
        names = robot.coordinate_names
        kinds = [robot.joint_types[robot.joint_names.index(c)] for c in names]
        self.free = [int(j) for j in tasks if kinds[int(j)] != "prismatic"]
        self.columns = [int(j) for j in tasks]  # uncoupled: coordinate j is tree joint j
        self.limit = int(START_SPAN / START_GRID)
        self.neutral = [float(v) for v in robot.neutral_configuration()]
        self.first, self.normal, self.height = self._plane()

    def _plane(self) -> tuple[int, list[float] | None, float]:
        """(the tool path's first body, the outward unit normal, the least tool height)."""
        _, geom, frames = self.robot.packed
        f, path = _tool_path(self.robot, self.frame)
        first = path[-1]
        reach = math.dist(frames[f][10:13], (0.0, 0.0, 0.0))
        reach += sum(math.dist(geom[i, _G_P : _G_P + 3], (0.0, 0.0, 0.0)) for i in path[:-1])
        joint = [float(geom[first, _G_P + r]) for r in range(3)]
        out = [joint[r] - float(self.robot.coms[0][r]) for r in range(3)]
        size = math.sqrt(sum(v * v for v in out))
        if size < 1e-9:  # the first joint sits on the base's CoM: no side is outward
            return first, None, 0.0
        return first, [v / size for v in out], START_HEIGHT * reach

    def q(self, steps: Sequence[int]) -> list[float]:
        q = list(self.neutral)
        for j, k in zip(self.free, steps, strict=True):
            q[7 + j] = k * START_GRID
        return q

    def score(self, steps: Sequence[int]) -> float:
        if any(abs(k) > self.limit for k in steps):
            return -1.0
        bodies = _bodies(self.robot, self.q(steps))
        tip, J = _tree_jacobian(self.robot, bodies, self.frame)
        if self.normal is not None:
            p_first = bodies[self.first][1]
            if sum((tip[r] - p_first[r]) * self.normal[r] for r in range(3)) < self.height:
                return -1.0
        return float(np.linalg.svd(J[:, self.columns], compute_uv=False)[-1])


def _dexterous(posture: _Posture) -> tuple[list[int], float]:
    """The best posture (grid steps) and its sigma_min: the candidates, then a coordinate
    search; ties keep the earlier candidate and the current posture."""
    d = len(posture.free)
    candidates = [[0] * d] + [
        [round((2 * h - 1) * posture.limit) for h in point] for point in _halton(START_SAMPLES, d)
    ]
    best, s = candidates[0], posture.score(candidates[0])
    for c in candidates[1:]:
        sc = posture.score(c)
        if sc > s:
            best, s = c, sc
    for step in (round(st / START_GRID) for st in START_STEPS):
        for _ in range(_MAX_SWEEPS):
            moved = False
            for k in range(d):
                for sign in (1, -1):
                    trial = list(best)
                    trial[k] += sign * step
                    sc = posture.score(trial)
                    if sc > s:
                        best, s, moved = trial, sc, True
                        break
            if not moved:
                break
    return best, s


def start_configuration(
    robot: Any, home: Sequence[float] | None = None, *, frame: str | None = None,
    task_joints: Sequence[int] | None = None, threshold: float = 1e-3,
) -> tuple[tuple[float, ...], str | None]:  # fmt: skip
    """The default start of a spatial run: the base at the origin with identity attitude and
    the joints at ``home``, else at the most dexterous posture found.

    Where no ``home`` is given, the task's revolute coordinates start at the posture of largest
    :func:`position_sigma_min` that a deterministic search finds (the module's ``START_*``
    constants): each within +-pi/2 rad of zero, on a 0.05 rad grid, with the tool at least a
    quarter of the arm's reach beyond the mounting plane (the plane through the tool path's
    first joint, normal to the direction from the base's CoM to that joint), so that the
    default circle beside the tool stays clear of both the singular stretched arm and the
    spacecraft. The other coordinates stay at zero. If no posture clears ``START_MARGIN``
    times the run's singularity threshold, the joints stay at zero (the run then stops with
    status "singularity"); so do robots with mimic followers. Only the position rows are
    judged, for a pose task too.

    Returns
    -------
    q0 : tuple of float, (7 + n,)
    note : str or None
        One line saying where the run starts and why, when not at zero; else None.
    """
    n = robot.n_joints
    q = [float(v) for v in robot.neutral_configuration()]
    if home is not None:
        if len(home) != n:
            raise ValueError(f"home: expected {n} joint positions, got {len(home)}")
        q[7:] = [float(v) for v in home]
        return tuple(q), None
    if task_joints is not None and not all(0 <= int(j) < n for j in task_joints):
        raise ValueError(f"task_joints: expected distinct joint indices in 0..{n - 1}")
    if n == 0 or robot.coupled:
        return tuple(q), None
    posture = _Posture(robot, frame, task_joints)
    if len(posture.columns) < 3:  # the tool cannot move in three directions
        return tuple(q), None
    steps, s = _dexterous(posture)
    need = START_MARGIN * threshold
    if not s >= need or not any(steps):
        return tuple(q), None
    s0 = position_sigma_min(robot, q, frame, task_joints)
    start = posture.q(steps)
    shown = ", ".join(f"{v:.4g}" for v in start[7:])
    return tuple(start), (
        f"start: no home given; the joints start at the most dexterous posture found, home = "
        f"[{shown}] (tool sigma_min {s:.2g}, at zero {s0:.2g}); set home or "
        "initial_condition.q0 to choose"
    )


def outward_axis(robot: Any, q: Sequence[float], frame: str | None = None) -> tuple[float, ...]:
    """From the tool path's first joint (where the arm meets the base) to the tool at ``q``,
    in world axes, (3,) m: the default circle's phase axis after a searched start, so that
    the circle lies between the tool and the arm (:func:`spacerobot.circle_scenario`)."""
    _, geom, _ = robot.packed
    _, path = _tool_path(robot, frame)
    R0 = _base_rotation([float(v) for v in q])
    p_first = _rotate(R0, [float(geom[path[-1], _G_P + r]) for r in range(3)])
    tip = frame_pose(robot, q, frame)[:3, 3] - np.asarray(q[:3], dtype=np.float64)
    return tuple(float(tip[r] - p_first[r]) for r in range(3))
