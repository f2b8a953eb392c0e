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

__all__ = ["frame_pose"]

from spacerobot.spatial._packing import G_A as _G_A
from spacerobot.spatial._packing import G_B as _G_B
from spacerobot.spatial._packing import G_K as _G_K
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


def frame_pose(robot: Any, q: Sequence[float], frame: str | None = None) -> NDArray[np.float64]:
    """World placement (4, 4) of a frame (default the first end-effector) at one q (7 + n,)."""
    _, _, frames = robot.packed
    qs = [float(v) for v in q]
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
