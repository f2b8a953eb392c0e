"""The regularity check of a spatial robot's mass matrix, where it can fail.

A robot whose every body has mass and a positive-definite inertia has a regular mass matrix.
One with massless bodies or singular inertias (links a URDF leaves without mass, a joint
between two such links) may not: this module checks the coupled mass matrix ``G^T H G`` at the
neutral and at a seeded random configuration, and names the joints and links that move
without inertia. It runs the compiled CRBA, so only such robots pay for it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from spacerobot._errors import shown
from spacerobot.spatial.coupling import full_coupling, tree_states
from spacerobot.spatial.tolerances import PSD_TOL, SINGULAR_TOL

if TYPE_CHECKING:
    from spacerobot.spatial.model import SpatialRobot

__all__ = ["SingularMassMatrixError", "check_regular"]

Array = NDArray[np.float64]


class SingularMassMatrixError(ValueError):
    """The mass matrix of a robot is singular; ``detail`` names the coordinates at fault."""

    def __init__(self, detail: str) -> None:
        super().__init__(f"masses: the mass matrix is singular: {detail}")
        self.detail = detail


def _degenerate(robot: SpatialRobot) -> bool:
    """Whether some body has no mass or a singular rotational inertia (else H is regular)."""
    for i in range(robot.n_bodies):
        I = robot.inertias[i]
        scale = max(1.0, float(np.abs(I).max()))
        if robot.masses[i] <= 0 or np.linalg.eigvalsh(I).min() <= PSD_TOL * scale:
            return True
    return False


def _test_configurations(robot: SpatialRobot) -> Array:
    """The neutral and one seeded random coordinate configuration, (2, 7+n)."""
    rng = np.random.default_rng(0)
    Q = np.tile(robot.neutral_configuration(), (2, 1))
    quat = rng.standard_normal(4)
    Q[1, 3:7] = quat / np.linalg.norm(quat)
    Q[1, 7:] = rng.uniform(-np.pi, np.pi, robot.n_joints)
    return Q


def _coordinate_label(robot: SpatialRobot, k: int) -> str:
    if k < 6:
        return "the base (with the links fixed to it)"
    name = robot.coordinate_names[k - 6]
    body = robot.body_names[robot.joint_names.index(name) + 1]
    return f"joint {shown(name)} (moving body {shown(body)})"


def _listed(labels: list[str], most: int = 4) -> str:
    """``a``, ``a and b``, ..., at most ``most`` names and then a count."""
    names = list(dict.fromkeys(labels))
    if len(names) > most:
        names = [*names[: most - 1], f"{len(names) - most + 1} more"]
    return " and ".join(names)


def _singular_detail(robot: SpatialRobot, H: Array) -> str | None:
    """None for a regular H, else the coordinates that move no mass or inertia.

    Scale-free: H is regular when its diagonal is positive (relative to the largest entry)
    and the correlation matrix ``D^-1/2 H D^-1/2`` has a Cholesky factor with pivots above
    the tolerance; otherwise the eigenvector of its least eigenvalue names the culprits."""
    d = np.diag(H).copy()
    top = float(d.max())
    if not top > 0 or robot.total_mass <= 0:
        return "the robot has no mass"
    weak = [_coordinate_label(robot, k) for k in range(d.size) if d[k] <= SINGULAR_TOL * top]
    if weak:
        return f"{_listed(weak)} {'moves' if len(weak) == 1 else 'move'} no mass or inertia"
    C = H / np.sqrt(np.outer(d, d))
    try:
        if np.diag(np.linalg.cholesky(C)).min() ** 2 > SINGULAR_TOL * d.size:
            return None
    except np.linalg.LinAlgError:
        pass
    w, U = np.linalg.eigh(C)
    if w[0] > SINGULAR_TOL * d.size:
        return None
    u = np.abs(U[:, 0])
    names = [_coordinate_label(robot, k) for k in range(d.size) if u[k] >= 0.25 * u.max()]
    return f"{_listed(names)} move together without inertia"


def check_regular(robot: SpatialRobot) -> None:
    """Refuse a singular mass matrix, checked where it can happen (massless or inertia-free
    bodies), at the neutral and at a random configuration."""
    if not _degenerate(robot):
        return
    from spacerobot.spatial import _kernels  # compiled: only robots with massless bodies

    tree, geom, _ = robot.packed
    QT, _ = tree_states(robot, _test_configurations(robot))
    H = np.empty((QT.shape[0], 6 + robot.n_tree_joints, 6 + robot.n_tree_joints))
    _kernels.batch_crba(tree, geom, np.ascontiguousarray(QT), H)
    G = full_coupling(robot)
    for Hk, where in zip(H, ("the neutral configuration", "a random configuration"), strict=True):
        detail = _singular_detail(robot, G.T @ Hk @ G)
        if detail is not None:
            raise SingularMassMatrixError(f"at {where}, {detail}")
