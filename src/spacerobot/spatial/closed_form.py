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
    "START_BENDS",
    "START_MARGIN",
    "center_of_mass",
    "frame_pose",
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


# The bends tried, in order, where the neutral configuration is singular for the task:
# every revolute coordinate at +a, -a, +a, ... rad (prismatic ones stay at 0).
START_BENDS = (0.5, 1.0, 0.25)
START_MARGIN = 10.0  # the start must clear the run's singularity threshold this many times
_FD_STEP = 1e-6


def position_sigma_min(
    robot: Any, q: Sequence[float], frame: str | None = None,
    task_joints: Sequence[int] | None = None,
) -> float:  # fmt: skip
    """Smallest singular value of the tool position's Jacobian over the task joints, with the
    base held still (central differences of :func:`frame_pose`, step 1e-6), m/rad.

    Zero where the arm is stretched or folded so that the tool cannot move in some direction;
    the free-floating J0 of the run loses the same direction there (the base's reaction moves
    the tool only as the joints do).
    """
    n = robot.n_joints
    cols = range(n) if task_joints is None else task_joints
    J = np.zeros((3, len(cols)))
    for c, j in enumerate(cols):
        qp, qm = [float(v) for v in q], [float(v) for v in q]
        qp[7 + j] += _FD_STEP
        qm[7 + j] -= _FD_STEP
        J[:, c] = (frame_pose(robot, qp, frame)[:3, 3] - frame_pose(robot, qm, frame)[:3, 3]) / (
            2 * _FD_STEP
        )
    if J.shape[1] < 3:
        return 0.0
    return float(np.linalg.svd(J, compute_uv=False)[-1])


def start_configuration(
    robot: Any, home: Sequence[float] | None = None, *, frame: str | None = None,
    task_joints: Sequence[int] | None = None, threshold: float = 1e-3,
) -> tuple[tuple[float, ...], str | None]:  # fmt: skip
    """The default start of a spatial run: the base at the origin with identity attitude and
    the joints at ``home``, else at zero, else bent.

    Where no ``home`` is given and the neutral configuration is singular for the task (the
    position Jacobian's smallest singular value below ``START_MARGIN`` times the run's
    singularity threshold, as for most arms at zero: stretched out), the joints start at the
    first bend of :data:`START_BENDS` that is not (revolute coordinates at +a, -a, +a, ...
    rad); if none is, at zero (the run then stops with status "singularity"). Robots with
    mimic followers (fewer coordinates than tree joints) keep the neutral configuration. Only
    the position rows are judged, for a pose task too (its attitude rows are not).

    Returns
    -------
    q0 : tuple of float, (7 + n,)
    note : str or None
        One line saying where the run starts and why, when bent; else None.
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
    need = START_MARGIN * threshold
    s0 = position_sigma_min(robot, q, frame, task_joints)
    if not s0 < need:
        return tuple(q), None
    revolute = [t != "prismatic" for t in robot.joint_types]
    for a in START_BENDS:
        bent = q[:7] + [a * (-1) ** i if revolute[i] else 0.0 for i in range(n)]
        s = position_sigma_min(robot, bent, frame, task_joints)
        if s >= need:
            shown = ", ".join(f"{v:g}" for v in bent[7:])
            return tuple(bent), (
                f"start: the tool is singular at the neutral configuration (sigma_min "
                f"{s0:.2g} < {need:g}); the joints start bent, home = [{shown}] (sigma_min "
                f"{s:.2g}); set home or initial_condition.q0 to choose"
            )
    return tuple(q), None
