"""The spatial base actuators and the base controller, compiled (the law: :mod:`spacerobot.control.base`).

The base coordinates are the base twist ``[v0, w0]`` in the base frame (Pinocchio's free
flyer); a base wrench ``w_b = [F, T]`` (base axes, torque about the base origin) is their
generalized force, so the law's Q_b is the wrench itself.

Reaction wheels. Wheel j spins about the unit axis a_j (base frame) with spin inertia I_j and
speed Omega_j relative to the base; its absolute spin momentum is ``h_j = I_j (a_j . w0 +
Omega_j)``. The motor torque tau_j changes it, ``dh_j/dt = tau_j``, and the bearings turn it
with the base, so the wheels act on the base with the torque (base frame)

    T_b = -sum_j a_j tau_j - w0 x h,     h = sum_j a_j h_j,                               (1)

and spin up as ``dOmega_j/dt = tau_j / I_j - a_j . dw0/dt``. This is exactly the tree with a
massless rotor of inertia ``I_j a_j a_j^T`` on a revolute joint of the base per wheel
(Pinocchio's model of it is the test), without the rotors' angles, on which nothing depends.
The spacecraft's own mass and inertia include the wheels' but for their spin inertias, which
live in h. The angular momentum about the world origin gains ``R0 h``.

Thrusters. Forces ``0 <= f_i <= f_max_i`` along d_i at p_i give ``w_b = B f``
(:meth:`spacerobot.Thrusters.matrix`). An ideal wrench is clipped in magnitude (force and
torque apart).

Glossary
--------
ba  : the base block (:mod:`spacerobot.control.base`), ``so[SO_SIZE:]``.
xb  : the base states: wheel speeds (k, wheels only), impulse, time saturated.
cmd : the actuators' command: the wrench (6), wheel torques or thruster forces (k).
"""

from __future__ import annotations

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
    BA_K,
    BA_REF,
    BA_TYPE,
    HOLD_NONE,
    TYPE_THRUSTERS,
    TYPE_WHEELS,
    TYPE_WRENCH,
)
from spacerobot.spatial import _kernels as _k

_OPTS: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False}


@njit(**_OPTS)
def wheel_momentum(ba, v, speeds):  # type: ignore[no-untyped-def]
    """h (3,): the wheels' spin momentum in base axes, ``sum_j a_j I_j (a_j . w0 + Omega_j)``."""
    h = np.zeros(3)
    for j in range(int(ba[BA_K])):
        s = speeds[j]
        for i in range(3):
            s += wheel_axis(ba, j, i) * v[3 + i]
        s *= wheel_inertia(ba, j)
        for i in range(3):
            h[i] += wheel_axis(ba, j, i) * s
    return h


@njit(**_OPTS)
def _cross(a, b):  # type: ignore[no-untyped-def]
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@njit(**_OPTS)
def hold_error(ba, q):  # type: ignore[no-untyped-def]
    """e (6,): the base's position error ``R0^T (p0 - p_ref)`` and attitude error
    ``vee(R_ref^T R0 - R0^T R_ref) / 2``, both in base axes."""
    w = np.empty(_k.W_WIDTH)
    _k.base_rotation(q, w)
    R = w[_k.W_R : _k.W_R + 9]
    Rr = ba[BA_REF + 3 : BA_REF + 12]
    e = np.zeros(6)
    for c in range(3):
        for r in range(3):
            e[c] += R[3 * r + c] * (q[r] - ba[BA_REF + r])
    D = np.zeros((3, 3))  # R_ref^T R0
    for i in range(3):
        for j in range(3):
            for k in range(3):
                D[i, j] += Rr[3 * k + i] * R[3 * k + j]
    e[3] = 0.5 * (D[2, 1] - D[1, 2])
    e[4] = 0.5 * (D[0, 2] - D[2, 0])
    e[5] = 0.5 * (D[1, 0] - D[0, 1])
    return e


@njit(**_OPTS)
def held_force(pn, ba, q, v, tau):  # type: ignore[no-untyped-def]
    """The base wrench (6,) the hold asks for: eqs. (4)-(6) of :mod:`spacerobot.control.base` on
    the nominal robot at (q, v) with the arm's commanded torques tau."""
    tree, geom, _, cpl = pn
    ws = _k.workspace(tree)
    d = tree.shape[0] + 5
    H = np.empty((d, d))
    c = np.empty(d)
    if cpl.shape[0] == 0:
        _k.crba_into(tree, geom, q, H, ws)
        _k.bias_into(tree, geom, q, v, c, ws)
    else:
        n = _k.n_coordinates(tree, cpl)
        qt, vt = _k.tree_state(cpl, q, v)
        _k.crba_into(tree, geom, qt, H, ws)
        _k.bias_into(tree, geom, qt, vt, c, ws)
        H = _k.couple_inertia(cpl, H, n)
        c = _k.couple_force(cpl, c, n)
    a_h = hold_acceleration(ba, hold_error(ba, q), v[:6])
    return coordinated_force(H, c, ba, a_h, tau)


@njit(**_OPTS)
def commands(pn, ba, q, v, tau, xb):  # type: ignore[no-untyped-def]
    """The base controller's command to the actuators: the wrench (6,), or the wheel torques or
    thruster forces (k,); zeros without a hold."""
    typ = ba[BA_TYPE]
    k = int(ba[BA_K])
    cmd = np.zeros(6 if typ == TYPE_WRENCH else k)
    if ba[BA_HOLD] == HOLD_NONE:
        return cmd
    Q = held_force(pn, ba, q, v, tau)
    if typ == TYPE_WRENCH:
        cmd[:] = Q
    elif typ == TYPE_WHEELS:
        gyro = _cross(v[3:6], wheel_momentum(ba, v, xb))
        cmd[:] = wheel_distribution(ba, -(Q[3:6] + gyro))
    else:
        cmd[:] = thruster_forces(ba, Q)
    return cmd


@njit(**_OPTS)
def actuated_rate(pt, ba, q, v, tau, cmd, xb, dq, dv, dxb, w):  # type: ignore[no-untyped-def]
    """The plant's rates with the base actuators: the command limited in place (wrench
    magnitude, wheel torque and speed, thrust in [0, f_max]), the base wrench it gives into w
    (6,), dq/dt and dv/dt (articulated bodies), and the base states' rates into dxb (wheel
    accelerations, the impulse rate, 1 while saturated). Returns whether a limit was met."""
    typ = ba[BA_TYPE]
    k = int(ba[BA_K])
    for i in range(6):
        w[i] = 0.0
    impulse = 0.0
    if typ == TYPE_WRENCH:
        for i in range(6):
            w[i] = cmd[i]
        hit = clip_wrench(ba, w, 3)
        for i in range(6):
            cmd[i] = w[i]
        impulse = np.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    elif typ == TYPE_WHEELS:
        hit = limit_wheels(ba, cmd, xb)
        gyro = _cross(v[3:6], wheel_momentum(ba, v, xb))
        for i in range(3):
            s = -gyro[i]
            for j in range(k):
                s -= wheel_axis(ba, j, i) * cmd[j]
            w[3 + i] = s
    elif typ == TYPE_THRUSTERS:
        hit = limit_thrusters(ba, cmd)
        thrust_wrench(ba, cmd, w)
        for j in range(k):
            impulse += cmd[j]
    else:
        hit = False
    tree, geom, _, cpl = pt
    ws = _k.workspace(tree)
    if cpl.shape[0] == 0:
        _k.aba_into(tree, geom, q, v, tau, w, dv, ws)
    else:
        _k.coupled_aba_into(tree, geom, cpl, q, v, tau, w, dv, ws)
    _k.configuration_rate_into(q, v, dq, ws[0])
    o = 0
    if typ == TYPE_WHEELS:
        for j in range(k):
            s = cmd[j] / wheel_inertia(ba, j)
            for i in range(3):
                s -= wheel_axis(ba, j, i) * dv[3 + i]
            dxb[j] = s
        o = k
    dxb[o] = impulse
    dxb[o + 1] = 1.0 if hit else 0.0
    return hit


@njit(**_OPTS)
def batch_actuated(pt, ba, Q, V, TAU, CMD, XB, DV, DXB, W):  # type: ignore[no-untyped-def]
    """:func:`actuated_rate` per state (the configuration rate discarded); CMD is limited in
    place."""
    dq = np.empty(Q.shape[1])
    for k in range(Q.shape[0]):
        actuated_rate(pt, ba, Q[k], V[k], TAU[k], CMD[k], XB[k], dq, DV[k], DXB[k], W[k])
