"""Readable planar kinematics in plain Python, for the checks that must not compile anything.

Loading and validating a scenario file (``spacerobot validate``) needs a few kinematic values
of one configuration: the end-effector, the system centre of mass (the paper circle's centre
and phase) and the generalized Jacobian (a start at a dynamic singularity). Importing the
compiled kernels for them would cost a second of start-up, so this module computes them with
``math`` in the same order of operations as :mod:`spacerobot.planar._kernels`; the tests check
that they agree bit for bit (positions) and to 1e-12 (the Jacobian).

References
----------
Design notes (``docs/design.md``), sections 1.2, 1.3 and 1.7.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot.planar.model import PlanarRobot

__all__ = ["center_of_mass", "end_effector", "frame_pose", "generalized_jacobian"]


def _floats(q: ArrayLike) -> list[float]:
    return [float(v) for v in np.asarray(q, dtype=np.float64).reshape(-1)]


def _points(
    robot: PlanarRobot, q: list[float]
) -> tuple[list[float], list[float], list[float], list[float]]:
    """Pivots (px, py), n + 2 of them, and body CoMs (cx, cy), n + 1 (design notes section 1.2)."""
    n = robot.n_joints
    ca = [math.cos(q[2])]
    sa = [math.sin(q[2])]
    ang = q[2] + robot.mount_angle
    for i in range(1, n + 1):
        ang += q[2 + i]
        ca.append(math.cos(ang))
        sa.append(math.sin(ang))
    px, py = [q[0], q[0] + robot.b0 * ca[0]], [q[1], q[1] + robot.b0 * sa[0]]
    cx, cy = [q[0]], [q[1]]
    for i in range(1, n + 1):
        ai = robot.a[i - 1]
        li = ai + robot.b[i - 1]
        cx.append(px[i] + ai * ca[i])
        cy.append(py[i] + ai * sa[i])
        px.append(px[i] + li * ca[i])
        py.append(py[i] + li * sa[i])
    return px, py, cx, cy


def _masses(robot: PlanarRobot) -> list[float]:
    return [robot.base_mass, *robot.link_masses]


def end_effector(robot: PlanarRobot, q: ArrayLike) -> NDArray[np.float64]:
    """End-effector position (2,) at one configuration q (3 + n,)."""
    px, py, _, _ = _points(robot, _floats(q))
    return np.array([px[-1], py[-1]])


def frame_pose(robot: PlanarRobot, q: ArrayLike, frame: str | None = None) -> NDArray[np.float64]:
    """End-effector pose (4, 4) at one configuration q (3 + n,), in the z = 0 plane: the
    position of :func:`end_effector`, turned about z by ``theta0 + alpha + q1 + .. + qn``.

    Raises
    ------
    ValueError
        For a ``frame``: a planar robot has one end-effector.
    """
    if frame is not None:
        raise ValueError(
            "frame: applies to spatial robots only (a planar robot has one end-effector); "
            "leave it out"
        )
    qs = _floats(q)
    px, py, _, _ = _points(robot, qs)
    phi = qs[2] + robot.mount_angle + math.fsum(qs[3:])
    c, s = math.cos(phi), math.sin(phi)
    T = np.eye(4)
    T[0, 0], T[0, 1], T[1, 0], T[1, 1] = c, -s, s, c
    T[0, 3], T[1, 3] = px[-1], py[-1]
    return T


def center_of_mass(robot: PlanarRobot, q: ArrayLike) -> NDArray[np.float64]:
    """System centre of mass (2,) at one configuration q (3 + n,)."""
    _, _, cx, cy = _points(robot, _floats(q))
    mt = sx = sy = 0.0
    for mi, x, y in zip(_masses(robot), cx, cy, strict=True):
        mt += mi
        sx += mi * x
        sy += mi * y
    return np.array([sx / mt, sy / mt])


def generalized_jacobian(robot: PlanarRobot, q: ArrayLike) -> NDArray[np.float64]:
    """``J* = J_m - J_b H_b^-1 H_bm`` (2, n) at one configuration (design notes section 1.7)."""
    n = robot.n_joints
    px, py, cx, cy = _points(robot, _floats(q))
    m = _masses(robot)
    Hb = np.zeros((3, 3))
    Hbm = np.zeros((3, n))
    for i in range(n + 1):
        for k in range(i + 1):  # column 2 + k of the base rows: body i about pivot k
            dkx, dky = cx[i] - px[k], cy[i] - py[k]
            col = (-m[i] * dky, m[i] * dkx, m[i] * (dkx * (cx[i] - px[0]) + dky * (cy[i] - py[0])))
            target = Hb[:, 2] if k == 0 else Hbm[:, k - 1]
            target += col
    Hb[0, 0] = Hb[1, 1] = sum(m)
    Hb[2, 2] += robot.base_inertia + sum(robot.link_inertias)
    for k in range(1, n + 1):
        Hbm[2, k - 1] += sum(robot.link_inertias[i - 1] for i in range(k, n + 1))
    Hb[2, 0], Hb[2, 1] = Hb[0, 2], Hb[1, 2]
    X = np.linalg.solve(Hb, Hbm)
    xe, ye = px[-1], py[-1]
    Jm = np.array([[-(ye - py[k]) for k in range(1, n + 1)], [xe - px[k] for k in range(1, n + 1)]])
    Jb = np.array([[1.0, 0.0, -(ye - py[0])], [0.0, 1.0, xe - px[0]]])
    out: NDArray[np.float64] = Jm - Jb @ X
    return out
