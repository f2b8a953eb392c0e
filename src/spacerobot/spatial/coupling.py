"""The mimic coupling of a spatial robot: its coordinates and the tree joints they drive.

A URDF's mimic joints loaded with ``mimic="follow"`` are followers: each tree joint j is at
``q_j = G[j, k] q_k + offset_j`` of a coordinate k (its master, or itself), so the robot has
fewer coordinates (n) than tree joints (n_t). This module builds that coupling from the
robot's mimic table and maps coordinate states to tree states; :class:`SpatialRobot` keeps its
results (:attr:`~SpatialRobot.coupling`, :attr:`~SpatialRobot.coupling_matrix`).

Glossary
--------
G, G_m : the (6 + n_t, 6 + n) map of velocities (identity on the base), and its joint block.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from spacerobot.spatial.model import SpatialRobot

__all__ = ["coupling", "full_coupling", "tree_states"]

Array = NDArray[np.float64]


def coupling(robot: SpatialRobot) -> tuple[tuple[str, ...], Array, Array, Array]:
    """(coordinate joint names, kernel table (n_t, 3) or (0, 3), G_m (n_t, n), offset (n_t,))."""
    n_t = len(robot.parents)
    follow = {joint: (master, mul, off) for joint, master, mul, off in robot.mimic}
    coordinates = tuple(j for j in robot.joint_names if j not in follow)
    index = {name: k for k, name in enumerate(coordinates)}
    G, offset = np.zeros((n_t, len(coordinates))), np.zeros(n_t)
    table = np.zeros((n_t, 3))
    for j, name in enumerate(robot.joint_names):
        master, mul, off = follow.get(name, (name, 1.0, 0.0))
        G[j, index[master]] = mul
        offset[j] = off
        table[j] = (index[master], mul, off)
    if not follow:
        table = np.zeros((0, 3))
    for arr in (table, G, offset):
        arr.setflags(write=False)
    return coordinates, table, G, offset


def tree_states(robot: SpatialRobot, Q: Array, V: Array | None = None) -> tuple[Array, Array]:
    """Tree configurations and velocities of coordinate states (the same arrays if uncoupled).

    Parameters
    ----------
    robot : SpatialRobot
    Q : ndarray, shape (N, 7+n)
    V : ndarray, shape (N, 6+n), optional
        Default zeros; a (N, 0) array comes back as it is (configurations only).

    Returns
    -------
    QT : ndarray, shape (N, 7+n_t)
    VT : ndarray, shape (N, 6+n_t)
    """
    if V is None:
        V = np.zeros((Q.shape[0], robot.nv))
    if not robot.coupled:
        return Q, V
    G, off = robot.coupling_matrix, robot.coupling_offset
    QT = np.concatenate([Q[:, :7], Q[:, 7:] @ G.T + off], axis=1)
    VT = np.concatenate([V[:, :6], V[:, 6:] @ G.T], axis=1) if V.shape[1] else V
    return QT, VT


def full_coupling(robot: SpatialRobot) -> Array:
    """G, (6+n_t, 6+n): the identity on the base block, G_m on the joints."""
    n_t, n = robot.n_tree_joints, robot.n_joints
    G = np.zeros((6 + n_t, 6 + n))
    G[:6, :6] = np.eye(6)
    G[6:, 6:] = robot.coupling_matrix
    return G
