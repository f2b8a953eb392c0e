"""The planar base actuators and the base controller, compiled (the law: :mod:`spacerobot.control.base`).

The base coordinates are ``[x0, y0, theta0]`` (the base CoM in the world, and its angle), so
a base-frame wrench ``w_b = [F_x, F_y, T_z]`` at the base CoM is the generalized force
``Q_b = [R(theta0) F, T_z]``; the law's Q_b is turned into base axes for the actuators and
back.

One reaction wheel about the base's z axis (``a_z = +-1``) with spin inertia I and speed
Omega relative to the base: spin momentum ``h = I (a_z theta0' + Omega)``, ``dh/dt = tau``,
the torque ``-a_z tau`` on the base (no gyroscopic term in the plane) and ``dOmega/dt =
tau / I - a_z theta0''``; the angular momentum gains ``a_z h``. Thrusters in the plane give
``w_b = B f`` (B (3, k)).

The plant's forward dynamics with the base actuated is that of the free-floating robot plus
``H^-1 [Q_b, 0]``, solved with the Cholesky factor the free-floating solve leaves (the
equations are linear in the forces).

The base controller's model is the nominal robot, whose packed parameters end the base block
(``ba[BA_ITEMS + BA_ITEM k :]``), so the plant-side functions need no other argument.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from spacerobot.control._base_kernels import (
    clip_wrench,
    coordinated_force,
    hold_acceleration,
    limit_thrusters,
    limit_wheels,
    thrust_wrench,
    thruster_forces,
    wheel_axis,
    wheel_distribution,
    wheel_inertia,
)
from spacerobot.control.base import (
    BA_HOLD,
    BA_ITEM,
    BA_ITEMS,
    BA_K,
    BA_REF,
    BA_TYPE,
    HOLD_NONE,
    TYPE_THRUSTERS,
    TYPE_WHEELS,
    TYPE_WRENCH,
)
from spacerobot.planar._kernels import (
    MH,
    MLC,
    angular_rates,
    bias_from_kin,
    cholesky_solve,
    forward_dynamics_from_kin,
    kinematics,
    mass_matrix_from_kin,
    n_of,
    workspace,
)

_jit: Callable[..., Any] = njit
_OPTS = {"cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False}


@_jit(**_OPTS)
def nominal_of(ba):  # type: ignore[no-untyped-def]
    """The nominal robot's packed parameters, the end of the base block."""
    return ba[BA_ITEMS + BA_ITEM * int(ba[BA_K]) :]


@_jit(**_OPTS)
def commands(ba, q, qd, tau, xb):  # type: ignore[no-untyped-def]
    """The base controller's command: the base-frame wrench (3,), or the wheel torque or the
    thruster forces (k,); zeros without a hold (eqs. 4-6 of :mod:`spacerobot.control.base` on
    the nominal robot at (q, qd), with the arm's commanded torques tau)."""
    typ = ba[BA_TYPE]
    k = int(ba[BA_K])
    cmd = np.zeros(3 if typ == TYPE_WRENCH else k)
    if ba[BA_HOLD] == HOLD_NONE:
        return cmd
    pn = nominal_of(ba)
    n = n_of(pn)
    d = 3 + n
    K, M = workspace(n)
    kinematics(pn, q, K)
    H = M[MH]
    mass_matrix_from_kin(pn, K, H)
    angular_rates(pn, qd, K)
    c = np.empty(d)
    bias_from_kin(pn, K, c)
    e = np.empty(3)
    for r in range(3):
        e[r] = q[r] - ba[BA_REF + r]
    Q = coordinated_force(H, c, ba, hold_acceleration(ba, e, qd[:3]), tau)
    co, si = np.cos(q[2]), np.sin(q[2])
    wb = np.empty(3)  # R^T Q: the base-frame wrench
    wb[0] = co * Q[0] + si * Q[1]
    wb[1] = -si * Q[0] + co * Q[1]
    wb[2] = Q[2]
    if typ == TYPE_WRENCH:
        cmd[:] = wb
    elif typ == TYPE_WHEELS:
        want = np.zeros(3)
        want[2] = -wb[2]
        cmd[:] = wheel_distribution(ba, want)
    else:
        cmd[:] = thruster_forces(ba, wb)
    return cmd


@_jit(**_OPTS)
def apply_base(ba, q, cmd, xb, qdd, dxb, w, Lc):  # type: ignore[no-untyped-def]
    """Add the base actuators to the free-floating accelerations qdd (Lc: the Cholesky factor
    of H that solved them): the command limited in place, the base-frame wrench into w (3,),
    the base states' rates into dxb. Returns whether a limit was met."""
    typ = ba[BA_TYPE]
    k = int(ba[BA_K])
    d = qdd.shape[0]
    for i in range(3):
        w[i] = 0.0
    impulse = 0.0
    hit = False
    if typ == TYPE_WRENCH:
        for i in range(3):
            w[i] = cmd[i]
        hit = clip_wrench(ba, w, 2)
        for i in range(3):
            cmd[i] = w[i]
        impulse = np.sqrt(w[0] * w[0] + w[1] * w[1])
    elif typ == TYPE_WHEELS:
        hit = limit_wheels(ba, cmd, xb)
        for j in range(k):
            w[2] -= wheel_axis(ba, j, 2) * cmd[j]
    elif typ == TYPE_THRUSTERS:
        hit = limit_thrusters(ba, cmd)
        thrust_wrench(ba, cmd, w)
        for j in range(k):
            impulse += cmd[j]
    co, si = np.cos(q[2]), np.sin(q[2])
    b = np.zeros(d)
    b[0] = co * w[0] - si * w[1]
    b[1] = si * w[0] + co * w[1]
    b[2] = w[2]
    cholesky_solve(Lc, b, d)
    for i in range(d):
        qdd[i] += b[i]
    o = 0
    if typ == TYPE_WHEELS:
        for j in range(k):
            dxb[j] = cmd[j] / wheel_inertia(ba, j) - wheel_axis(ba, j, 2) * qdd[2]
        o = k
    dxb[o] = impulse
    dxb[o + 1] = 1.0 if hit else 0.0
    return hit


@_jit(**_OPTS)
def actuated_rate(pt, ba, q, qd, tau, cmd, xb, qdd, dxb, w):  # type: ignore[no-untyped-def]
    """qdd (3+n,) of the true robot under joint torques tau and the base actuators' command
    (limited in place), the base wrench into w and the base states' rates into dxb, with a
    workspace of its own. Returns whether a limit was met."""
    K, M = workspace(n_of(pt))
    kinematics(pt, q, K)
    forward_dynamics_from_kin(pt, qd, tau, qdd, K, M)
    return apply_base(ba, q, cmd, xb, qdd, dxb, w, M[MLC])


@_jit(**_OPTS)
def batch_actuated(pt, ba, Q, QD, TAU, CMD, XB, QDD, DXB, W):  # type: ignore[no-untyped-def]
    """:func:`actuated_rate` per state."""
    for k in range(Q.shape[0]):
        actuated_rate(pt, ba, Q[k], QD[k], TAU[k], CMD[k], XB[k], QDD[k], DXB[k], W[k])
