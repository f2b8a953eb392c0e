"""Compiled kernels of spatial free-floating dynamics on kinematic trees.

Every kernel takes the packed model of :attr:`SpatialRobot.packed` and writes into caller-owned
arrays; the per-state scratch is one 2-D array ``ws`` of shape (n+1, W_WIDTH), one row per body,
so the batched loops allocate nothing per state and pass few arrays.

All spatial quantities are expressed in WORLD axes at ONE point, the base origin p0
(Featherstone's spatial vectors, ordered linear then angular like Pinocchio's). Then a body's
motion subspace is fixed to the body and moves with it, and neither velocities,
accelerations, forces nor inertias need a change of frame between parent and child: each
recursion is a plain sum. Positions in ``ws`` are relative to p0 (stored in ``W_O``), so the
round-off does not grow with the distance of the robot from the world origin; the interface
functions (frame poses, WORLD Jacobians, momentum about the world origin, CoM) add p0 back.
The base velocity of ``v`` is in the base frame (Pinocchio's free-flyer convention); the
matrix ``S0 = [[R0, [p] R0], [0, R0]]`` (p = 0 at the base origin) maps it to spatial motion.

Glossary
--------
tree  : (n+1, 2) int64, per body: parent body (-1 for the base) and joint type code.
geom  : (n+1, G_WIDTH) float64, per body: joint origin ``Ro`` (9), ``po`` (3), unit axis ``a``
        (3, joint frame), ``Ro [a]x`` (9) and ``Ro a`` (3), mass (1), CoM (3), inertia about
        the CoM (9, body axes). Offsets ``G_*``.
frames: (n+1+k, 13) float64, per frame: body index, rotation (9) and position (3) in the body.
ws    : (n+1, W_WIDTH) float64, per body: world rotation ``R`` and origin ``p`` (relative to p0,
        which row 0 keeps in ``W_O``), motion subspace
        ``S``, velocity ``V``, bias acceleration ``c = V_parent x S qd``, 6x6 inertia
        (rigid, composite or articulated), force or bias force ``F``, ABA's ``U``, ``D``,
        ``u`` and acceleration ``A``, the world CoM ``G`` and a 3x3 scratch ``T``.
q, v  : configuration (7+n) and velocity (6+n), see :mod:`spacerobot.spatial.model`.

References
----------
Featherstone (2008), *Rigid Body Dynamics Algorithms*: RNEA (table 5.1), CRBA (table 6.2),
ABA (table 7.1), here in world coordinates as in Pinocchio 3.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from spacerobot.spatial._packing import (  # noqa: F401  (the kernels' layout, re-exported)
    BASE,
    G_A,
    G_B,
    G_C,
    G_I,
    G_K,
    G_M,
    G_P,
    G_R,
    G_WIDTH,
    PRISMATIC,
    REVOLUTE,
)

_OPTS: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False}

# workspace columns
W_R = 0
W_P = 9
W_S = 12
W_V = 18
W_C = 24
W_I = 30
W_F = 66
W_U = 72
W_D = 78
W_UU = 79
W_A = 80
W_G = 86
W_T = 89
W_O = 98
W_WIDTH = 101

# Jacobian reference frames (Pinocchio's names)
LOCAL_WORLD_ALIGNED = 0
LOCAL = 1
WORLD = 2


@njit(**_OPTS)
def workspace(tree):  # type: ignore[no-untyped-def]
    """Scratch for one state, (n+1, W_WIDTH)."""
    return np.zeros((tree.shape[0], W_WIDTH))


# --------------------------------------------------------------------------- kinematics


@njit(**_OPTS)
def base_rotation(q, w):  # type: ignore[no-untyped-def]
    """R0 of the renormalised quaternion ``q[3:7]`` (x, y, z, w) into ``w[W_R:W_R+9]``."""
    x, y, z, s = q[3], q[4], q[5], q[6]
    k = 1.0 / np.sqrt(x * x + y * y + z * z + s * s)
    x *= k
    y *= k
    z *= k
    s *= k
    w[W_R + 0] = 1.0 - 2.0 * (y * y + z * z)
    w[W_R + 1] = 2.0 * (x * y - z * s)
    w[W_R + 2] = 2.0 * (x * z + y * s)
    w[W_R + 3] = 2.0 * (x * y + z * s)
    w[W_R + 4] = 1.0 - 2.0 * (x * x + z * z)
    w[W_R + 5] = 2.0 * (y * z - x * s)
    w[W_R + 6] = 2.0 * (x * z - y * s)
    w[W_R + 7] = 2.0 * (y * z + x * s)
    w[W_R + 8] = 1.0 - 2.0 * (x * x + y * y)


@njit(**_OPTS)
def joint_local(g, kind, th, w):  # type: ignore[no-untyped-def]
    """Rotation of body i in its parent into ``w[W_T:W_T+9]``; returns its origin there."""
    if kind == REVOLUTE:
        c = np.cos(th)
        s = np.sin(th)
        u = 1.0 - c
        for r in range(3):
            for k in range(3):
                w[W_T + 3 * r + k] = (
                    c * g[G_R + 3 * r + k] + s * g[G_K + 3 * r + k] + u * g[G_B + r] * g[G_A + k]
                )
        return g[G_P], g[G_P + 1], g[G_P + 2]
    for r in range(9):
        w[W_T + r] = g[G_R + r]
    return g[G_P] + th * g[G_B], g[G_P + 1] + th * g[G_B + 1], g[G_P + 2] + th * g[G_B + 2]


@njit(**_OPTS)
def forward_kinematics(tree, geom, q, ws):  # type: ignore[no-untyped-def]
    """World rotations ``R``, positions ``p`` relative to p0 and motion subspaces ``S``."""
    w0 = ws[0]
    base_rotation(q, w0)
    for r in range(3):
        w0[W_O + r] = q[r]
        w0[W_P + r] = 0.0
    for i in range(1, tree.shape[0]):
        g = geom[i]
        w = ws[i]
        pw = ws[tree[i, 0]]
        lx, ly, lz = joint_local(g, tree[i, 1], q[6 + i], w)
        for r in range(3):
            a0 = pw[W_R + 3 * r]
            a1 = pw[W_R + 3 * r + 1]
            a2 = pw[W_R + 3 * r + 2]
            for k in range(3):
                w[W_R + 3 * r + k] = a0 * w[W_T + k] + a1 * w[W_T + 3 + k] + a2 * w[W_T + 6 + k]
            w[W_P + r] = pw[W_P + r] + a0 * lx + a1 * ly + a2 * lz
            w[W_S + 3 + r] = a0 * g[G_B] + a1 * g[G_B + 1] + a2 * g[G_B + 2]
        sx, sy, sz = w[W_S + 3], w[W_S + 4], w[W_S + 5]
        if tree[i, 1] == REVOLUTE:
            px, py, pz = w[W_P], w[W_P + 1], w[W_P + 2]
            w[W_S] = py * sz - pz * sy
            w[W_S + 1] = pz * sx - px * sz
            w[W_S + 2] = px * sy - py * sx
        else:
            w[W_S] = sx
            w[W_S + 1] = sy
            w[W_S + 2] = sz
            w[W_S + 3] = 0.0
            w[W_S + 4] = 0.0
            w[W_S + 5] = 0.0


@njit(**_OPTS)
def base_motion(w0, lin, ang, out, o):  # type: ignore[no-untyped-def]
    """``out[o:o+6] = S0 [lin; ang]``: base-frame motion (3-tuples) to world spatial motion."""
    R = w0[W_R : W_R + 9]
    wx = R[0] * ang[0] + R[1] * ang[1] + R[2] * ang[2]
    wy = R[3] * ang[0] + R[4] * ang[1] + R[5] * ang[2]
    wz = R[6] * ang[0] + R[7] * ang[1] + R[8] * ang[2]
    px, py, pz = w0[W_P], w0[W_P + 1], w0[W_P + 2]
    out[o] = R[0] * lin[0] + R[1] * lin[1] + R[2] * lin[2] + py * wz - pz * wy
    out[o + 1] = R[3] * lin[0] + R[4] * lin[1] + R[5] * lin[2] + pz * wx - px * wz
    out[o + 2] = R[6] * lin[0] + R[7] * lin[1] + R[8] * lin[2] + px * wy - py * wx
    out[o + 3] = wx
    out[o + 4] = wy
    out[o + 5] = wz


@njit(**_OPTS)
def base_force(w0, f, o, out, k):  # type: ignore[no-untyped-def]
    """``out[k:k+6] = S0^T f[o:o+6]``: world wrench at the origin to the base-frame wrench."""
    R = w0[W_R : W_R + 9]
    px, py, pz = w0[W_P], w0[W_P + 1], w0[W_P + 2]
    fx, fy, fz = f[o], f[o + 1], f[o + 2]
    nx = f[o + 3] - (py * fz - pz * fy)
    ny = f[o + 4] - (pz * fx - px * fz)
    nz = f[o + 5] - (px * fy - py * fx)
    out[k] = R[0] * fx + R[3] * fy + R[6] * fz
    out[k + 1] = R[1] * fx + R[4] * fy + R[7] * fz
    out[k + 2] = R[2] * fx + R[5] * fy + R[8] * fz
    out[k + 3] = R[0] * nx + R[3] * ny + R[6] * nz
    out[k + 4] = R[1] * nx + R[4] * ny + R[7] * nz
    out[k + 5] = R[2] * nx + R[5] * ny + R[8] * nz


@njit(**_OPTS)
def base_motion_inverse(w0, a, o, out, k):  # type: ignore[no-untyped-def]
    """``out[k:k+6] = S0^-1 a[o:o+6]``: world spatial motion to base-frame motion."""
    R = w0[W_R : W_R + 9]
    px, py, pz = w0[W_P], w0[W_P + 1], w0[W_P + 2]
    ax, ay, az = a[o + 3], a[o + 4], a[o + 5]
    lx = a[o] - (py * az - pz * ay)
    ly = a[o + 1] - (pz * ax - px * az)
    lz = a[o + 2] - (px * ay - py * ax)
    out[k] = R[0] * lx + R[3] * ly + R[6] * lz
    out[k + 1] = R[1] * lx + R[4] * ly + R[7] * lz
    out[k + 2] = R[2] * lx + R[5] * ly + R[8] * lz
    out[k + 3] = R[0] * ax + R[3] * ay + R[6] * az
    out[k + 4] = R[1] * ax + R[4] * ay + R[7] * az
    out[k + 5] = R[2] * ax + R[5] * ay + R[8] * az


@njit(**_OPTS)
def velocities(tree, v, ws):  # type: ignore[no-untyped-def]
    """Spatial velocities ``V`` and bias accelerations ``c = V_parent x (S qd)``."""
    w0 = ws[0]
    base_motion(w0, v[0:3], v[3:6], w0, W_V)
    for r in range(6):
        w0[W_C + r] = 0.0
    for i in range(1, tree.shape[0]):
        w = ws[i]
        pw = ws[tree[i, 0]]
        qd = v[5 + i]
        lx, ly, lz = w[W_S] * qd, w[W_S + 1] * qd, w[W_S + 2] * qd
        ax, ay, az = w[W_S + 3] * qd, w[W_S + 4] * qd, w[W_S + 5] * qd
        vx, vy, vz = pw[W_V], pw[W_V + 1], pw[W_V + 2]
        ox, oy, oz = pw[W_V + 3], pw[W_V + 4], pw[W_V + 5]
        w[W_V] = vx + lx
        w[W_V + 1] = vy + ly
        w[W_V + 2] = vz + lz
        w[W_V + 3] = ox + ax
        w[W_V + 4] = oy + ay
        w[W_V + 5] = oz + az
        w[W_C] = oy * lz - oz * ly + vy * az - vz * ay
        w[W_C + 1] = oz * lx - ox * lz + vz * ax - vx * az
        w[W_C + 2] = ox * ly - oy * lx + vx * ay - vy * ax
        w[W_C + 3] = oy * az - oz * ay
        w[W_C + 4] = oz * ax - ox * az
        w[W_C + 5] = ox * ay - oy * ax


@njit(**_OPTS)
def rigid_inertia(geom, ws, i):  # type: ignore[no-untyped-def]
    """Body i's 6x6 spatial inertia at the world origin into ``W_I``; world CoM into ``W_G``.

    ``[[m 1, -m [c]], [m [c], R Ic R^T - m [c][c]]]`` with c the CoM in the world.
    """
    g = geom[i]
    w = ws[i]
    m = g[G_M]
    for r in range(3):
        w[W_G + r] = (
            w[W_P + r]
            + w[W_R + 3 * r] * g[G_C]
            + w[W_R + 3 * r + 1] * g[G_C + 1]
            + w[W_R + 3 * r + 2] * g[G_C + 2]
        )
        for k in range(3):
            w[W_T + 3 * r + k] = (
                w[W_R + 3 * r] * g[G_I + k]
                + w[W_R + 3 * r + 1] * g[G_I + 3 + k]
                + w[W_R + 3 * r + 2] * g[G_I + 6 + k]
            )
    cx, cy, cz = w[W_G], w[W_G + 1], w[W_G + 2]
    cc = cx * cx + cy * cy + cz * cz
    for r in range(3):
        for k in range(r, 3):
            val = (
                w[W_T + 3 * r] * w[W_R + 3 * k]
                + w[W_T + 3 * r + 1] * w[W_R + 3 * k + 1]
                + w[W_T + 3 * r + 2] * w[W_R + 3 * k + 2]
                - m * w[W_G + r] * w[W_G + k]
            )
            if r == k:
                val += m * cc
            w[W_I + 6 * (3 + r) + 3 + k] = val
            w[W_I + 6 * (3 + k) + 3 + r] = val
            w[W_I + 6 * r + k] = m if r == k else 0.0
            w[W_I + 6 * k + r] = m if r == k else 0.0
    mx, my, mz = m * cx, m * cy, m * cz
    o = W_I
    w[o + 3], w[o + 4], w[o + 5] = 0.0, mz, -my
    w[o + 9], w[o + 10], w[o + 11] = -mz, 0.0, mx
    w[o + 15], w[o + 16], w[o + 17] = my, -mx, 0.0
    w[o + 18], w[o + 19], w[o + 20] = 0.0, -mz, my
    w[o + 24], w[o + 25], w[o + 26] = mz, 0.0, -mx
    w[o + 30], w[o + 31], w[o + 32] = -my, mx, 0.0


@njit(**_OPTS)
def inertia_times(w, x, o, out, k):  # type: ignore[no-untyped-def]
    """``out[k:k+6] = I x[o:o+6]`` with I the 6x6 inertia in ``w[W_I:]``."""
    for r in range(6):
        s = 0.0
        for c in range(6):
            s += w[W_I + 6 * r + c] * x[o + c]
        out[k + r] = s


@njit(**_OPTS)
def velocity_cross_force(w, h, o, out, k):  # type: ignore[no-untyped-def]
    """``out[k:k+6] = V x* h[o:o+6]`` with V the velocity in ``w[W_V:]``."""
    vx, vy, vz = w[W_V], w[W_V + 1], w[W_V + 2]
    ox, oy, oz = w[W_V + 3], w[W_V + 4], w[W_V + 5]
    fx, fy, fz = h[o], h[o + 1], h[o + 2]
    nx, ny, nz = h[o + 3], h[o + 4], h[o + 5]
    out[k] = oy * fz - oz * fy
    out[k + 1] = oz * fx - ox * fz
    out[k + 2] = ox * fy - oy * fx
    out[k + 3] = oy * nz - oz * ny + vy * fz - vz * fy
    out[k + 4] = oz * nx - ox * nz + vz * fx - vx * fz
    out[k + 5] = ox * ny - oy * nx + vx * fy - vy * fx


@njit(**_OPTS)
def bias_force(w):  # type: ignore[no-untyped-def]
    """``F = V x* (I V)``, the gyroscopic bias force, into ``W_F`` (``W_U`` as scratch)."""
    inertia_times(w, w, W_V, w, W_U)
    velocity_cross_force(w, w, W_U, w, W_F)


# --------------------------------------------------------------------------- linear algebra


@njit(**_OPTS)
def cholesky_flat(A, o, d):  # type: ignore[no-untyped-def]
    """In-place lower Cholesky factor of the row-major d x d block ``A[o:o+d*d]``."""
    for j in range(d):
        s = A[o + d * j + j]
        for k in range(j):
            s -= A[o + d * j + k] * A[o + d * j + k]
        ljj = np.sqrt(s)
        A[o + d * j + j] = ljj
        for i in range(j + 1, d):
            t = A[o + d * i + j]
            for k in range(j):
                t -= A[o + d * i + k] * A[o + d * j + k]
            A[o + d * i + j] = t / ljj


@njit(**_OPTS)
def cholesky_solve_flat(L, o, d, b, k):  # type: ignore[no-untyped-def]
    """Solve ``(L L^T) x = b[k:k+d]`` in place, L the factor from :func:`cholesky_flat`."""
    for i in range(d):
        s = b[k + i]
        for j in range(i):
            s -= L[o + d * i + j] * b[k + j]
        b[k + i] = s / L[o + d * i + i]
    for i in range(d - 1, -1, -1):
        s = b[k + i]
        for j in range(i + 1, d):
            s -= L[o + d * j + i] * b[k + j]
        b[k + i] = s / L[o + d * i + i]


# --------------------------------------------------------------------------- dynamics


@njit(**_OPTS)
def aba_into(tree, geom, q, v, tau, wb, out, ws):  # type: ignore[no-untyped-def]
    """Articulated-body forward dynamics, O(n): ``out = dv/dt`` under joint forces tau and the
    base wrench ``wb`` (6,: force and torque about the base origin, base axes; Pinocchio's
    ``tau[:6]`` of a free flyer), or none (``wb`` empty: the free-floating base).

    No gravity. Featherstone table 7.1 in world coordinates: the articulated inertias pass to
    the parent without a change of frame.
    """
    nb = tree.shape[0]
    forward_kinematics(tree, geom, q, ws)
    velocities(tree, v, ws)
    for i in range(nb):
        rigid_inertia(geom, ws, i)
        bias_force(ws[i])
    for i in range(nb - 1, 0, -1):
        w = ws[i]
        pw = ws[tree[i, 0]]
        D = 0.0
        u = tau[i - 1]
        for r in range(6):
            s = 0.0
            for c in range(6):
                s += w[W_I + 6 * r + c] * w[W_S + c]
            w[W_U + r] = s
            D += w[W_S + r] * s
            u -= w[W_S + r] * w[W_F + r]
        w[W_D] = D
        w[W_UU] = u
        inv = 1.0 / D
        for r in range(6):
            ur = w[W_U + r] * inv
            acc = 0.0
            for c in range(6):
                ia = w[W_I + 6 * r + c] - ur * w[W_U + c]
                pw[W_I + 6 * r + c] += ia
                acc += ia * w[W_C + c]
            pw[W_F + r] += w[W_F + r] + acc + ur * u
    w0 = ws[0]
    for r in range(6):
        w0[W_A + r] = -w0[W_F + r]
    if wb.shape[0] > 0:  # the base wrench in world axes (the base origin is the point p0)
        R = w0[W_R : W_R + 9]
        for r in range(3):
            for c in range(3):
                w0[W_A + r] += R[3 * r + c] * wb[c]
                w0[W_A + 3 + r] += R[3 * r + c] * wb[3 + c]
    cholesky_flat(w0, W_I, 6)
    cholesky_solve_flat(w0, W_I, 6, w0, W_A)
    for i in range(1, nb):
        w = ws[i]
        pw = ws[tree[i, 0]]
        s = w[W_UU]
        for r in range(6):
            a = pw[W_A + r] + w[W_C + r]
            w[W_A + r] = a
            s -= w[W_U + r] * a
        qdd = s / w[W_D]
        for r in range(6):
            w[W_A + r] += w[W_S + r] * qdd
        out[5 + i] = qdd
    base_motion_inverse(w0, w0, W_A, out, 0)


@njit(**_OPTS)
def bias_into(tree, geom, q, v, out, ws):  # type: ignore[no-untyped-def]
    """Nonlinear terms ``c(q, v) = RNEA(q, v, 0)`` without gravity, (6+n,)."""
    nb = tree.shape[0]
    forward_kinematics(tree, geom, q, ws)
    velocities(tree, v, ws)
    for i in range(nb):
        w = ws[i]
        if i == 0:
            for r in range(6):
                w[W_A + r] = 0.0
        else:
            pw = ws[tree[i, 0]]
            for r in range(6):
                w[W_A + r] = pw[W_A + r] + w[W_C + r]
        rigid_inertia(geom, ws, i)
        bias_force(w)
        inertia_times(w, w, W_A, w, W_U)
        for r in range(6):
            w[W_F + r] += w[W_U + r]
    for i in range(nb - 1, 0, -1):
        w = ws[i]
        pw = ws[tree[i, 0]]
        s = 0.0
        for r in range(6):
            s += w[W_S + r] * w[W_F + r]
            pw[W_F + r] += w[W_F + r]
        out[5 + i] = s
    base_force(ws[0], ws[0], W_F, out, 0)


@njit(**_OPTS)
def crba_into(tree, geom, q, H, ws):  # type: ignore[no-untyped-def]
    """Composite-rigid-body mass matrix H(q), (6+n, 6+n), both triangles filled."""
    nb = tree.shape[0]
    forward_kinematics(tree, geom, q, ws)
    for i in range(nb):
        rigid_inertia(geom, ws, i)
    for r in range(H.shape[0]):
        for c in range(H.shape[1]):
            H[r, c] = 0.0
    w0 = ws[0]
    for i in range(nb - 1, 0, -1):
        w = ws[i]
        pw = ws[tree[i, 0]]
        inertia_times(w, w, W_S, w, W_U)
        s = 0.0
        for r in range(6):
            s += w[W_S + r] * w[W_U + r]
        H[5 + i, 5 + i] = s
        j = tree[i, 0]
        while j > 0:
            wj = ws[j]
            s = 0.0
            for r in range(6):
                s += wj[W_S + r] * w[W_U + r]
            H[5 + j, 5 + i] = s
            H[5 + i, 5 + j] = s
            j = tree[j, 0]
        base_force(w0, w, W_U, w, W_A)
        for r in range(6):
            H[r, 5 + i] = w[W_A + r]
            H[5 + i, r] = w[W_A + r]
        for r in range(36):
            pw[W_I + r] += w[W_I + r]
    e = w0[W_T : W_T + 6]
    for k in range(6):
        for r in range(6):
            e[r] = 0.0
        e[k] = 1.0
        base_motion(w0, e[0:3], e[3:6], w0, W_A)
        inertia_times(w0, w0, W_A, w0, W_U)
        base_force(w0, w0, W_U, w0, W_A)
        for r in range(6):
            H[r, k] = w0[W_A + r]


# --------------------------------------------------------------------------- frames


@njit(**_OPTS)
def frame_pose_into(frames, f, ws, T):  # type: ignore[no-untyped-def]
    """Placement (4, 4) of frame f relative to p0 (world axes), from filled kinematics."""
    w = ws[int(frames[f, 0])]
    fr = frames[f]
    for r in range(3):
        for k in range(3):
            T[r, k] = (
                w[W_R + 3 * r] * fr[1 + k]
                + w[W_R + 3 * r + 1] * fr[4 + k]
                + w[W_R + 3 * r + 2] * fr[7 + k]
            )
        T[r, 3] = (
            w[W_P + r]
            + w[W_R + 3 * r] * fr[10]
            + w[W_R + 3 * r + 1] * fr[11]
            + w[W_R + 3 * r + 2] * fr[12]
        )
        T[3, r] = 0.0
    T[3, 3] = 1.0


@njit(**_OPTS)
def _jacobian_column(J, col, lin, ang, ref, T, o):  # type: ignore[no-untyped-def]
    """Write the spatial motion (lin, ang) at p0 as column col of J in frame ``ref``; T is
    the frame's placement relative to p0, o the row holding p0 (``W_O``)."""
    if ref == WORLD:
        ox, oy, oz = o[W_O], o[W_O + 1], o[W_O + 2]
        J[0, col] = lin[0] + oy * ang[2] - oz * ang[1]
        J[1, col] = lin[1] + oz * ang[0] - ox * ang[2]
        J[2, col] = lin[2] + ox * ang[1] - oy * ang[0]
        for r in range(3):
            J[3 + r, col] = ang[r]
        return
    px, py, pz = T[0, 3], T[1, 3], T[2, 3]
    vx = lin[0] + ang[1] * pz - ang[2] * py
    vy = lin[1] + ang[2] * px - ang[0] * pz
    vz = lin[2] + ang[0] * py - ang[1] * px
    if ref == LOCAL_WORLD_ALIGNED:
        J[0, col], J[1, col], J[2, col] = vx, vy, vz
        for r in range(3):
            J[3 + r, col] = ang[r]
        return
    for r in range(3):
        J[r, col] = T[0, r] * vx + T[1, r] * vy + T[2, r] * vz
        J[3 + r, col] = T[0, r] * ang[0] + T[1, r] * ang[1] + T[2, r] * ang[2]


@njit(**_OPTS)
def frame_jacobian_into(tree, frames, f, ref, ws, T, J):  # type: ignore[no-untyped-def]
    """Frame Jacobian (6, 6+n) of frame f with respect to v, from filled kinematics.

    ``ref``: LOCAL_WORLD_ALIGNED (velocity of the frame origin and angular velocity, world
    axes), LOCAL (the same in the frame's axes) or WORLD (spatial velocity at the world
    origin). ``T`` receives the frame's world placement.
    """
    frame_pose_into(frames, f, ws, T)
    w0 = ws[0]
    for r in range(6):
        for c in range(J.shape[1]):
            J[r, c] = 0.0
    i = int(frames[f, 0])
    while i > 0:
        w = ws[i]
        _jacobian_column(J, 5 + i, w[W_S : W_S + 3], w[W_S + 3 : W_S + 6], ref, T, w0)
        i = tree[i, 0]
    e = w0[W_T : W_T + 6]
    for k in range(6):
        for r in range(6):
            e[r] = 0.0
        e[k] = 1.0
        base_motion(w0, e[0:3], e[3:6], w0, W_A)
        _jacobian_column(J, k, w0[W_A : W_A + 3], w0[W_A + 3 : W_A + 6], ref, T, w0)
    for r in range(3):
        T[r, 3] += w0[W_O + r]


# --------------------------------------------------------------------------- invariants


@njit(**_OPTS)
def invariants_into(tree, geom, q, v, out, ws):  # type: ignore[no-untyped-def]
    """``out = [P (3), L_O (3), r_G (3), T]``: momentum at the world origin, CoM, energy."""
    nb = tree.shape[0]
    forward_kinematics(tree, geom, q, ws)
    velocities(tree, v, ws)
    for r in range(10):
        out[r] = 0.0
    mt = 0.0
    for i in range(nb):
        w = ws[i]
        rigid_inertia(geom, ws, i)
        inertia_times(w, w, W_V, w, W_U)
        m = geom[i, G_M]
        mt += m
        for r in range(6):
            out[r] += w[W_U + r]
            out[9] += 0.5 * w[W_V + r] * w[W_U + r]
        for r in range(3):
            out[6 + r] += m * w[W_G + r]
    ox, oy, oz = ws[0, W_O], ws[0, W_O + 1], ws[0, W_O + 2]
    out[3] += oy * out[2] - oz * out[1]
    out[4] += oz * out[0] - ox * out[2]
    out[5] += ox * out[1] - oy * out[0]
    for r in range(3):
        out[6 + r] = out[6 + r] / mt + ws[0, W_O + r]


@njit(**_OPTS)
def configuration_rate_into(q, v, out, w):  # type: ignore[no-untyped-def]
    """``out = dq/dt`` (7+n): ``p' = R0 v0``, ``quat' = quat (x) [w0, 0] / 2``, joint rates.

    The quaternion rate uses ``q[3:7]`` as given (not renormalised), so its norm is a first
    integral of the exact flow. ``w`` is a workspace row for R0.
    """
    base_rotation(q, w)
    for r in range(3):
        out[r] = w[W_R + 3 * r] * v[0] + w[W_R + 3 * r + 1] * v[1] + w[W_R + 3 * r + 2] * v[2]
    x, y, z, s = q[3], q[4], q[5], q[6]
    ox, oy, oz = v[3], v[4], v[5]
    out[3] = 0.5 * (s * ox + y * oz - z * oy)
    out[4] = 0.5 * (s * oy + z * ox - x * oz)
    out[5] = 0.5 * (s * oz + x * oy - y * ox)
    out[6] = -0.5 * (x * ox + y * oy + z * oz)
    for k in range(7, q.shape[0]):
        out[k] = v[k - 1]


# --------------------------------------------------------------------------- batched drivers


@njit(**_OPTS)
def _finite(x):  # type: ignore[no-untyped-def]
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return False
    return True


@njit(**_OPTS)
def all_finite(x):  # type: ignore[no-untyped-def]
    """Whether every entry of the 1-D array x is finite (no NaN, no infinity)."""
    return _finite(x)


@njit(**_OPTS)
def configuration_problem(Q):  # type: ignore[no-untyped-def]
    """0 if every row of Q (N, 7+n) is finite with a base quaternion of norm >= 1e-12;
    1 for a non-finite entry; 2 for a zero quaternion."""
    for k in range(Q.shape[0]):
        if not _finite(Q[k]):
            return 1
        s = Q[k, 3] * Q[k, 3] + Q[k, 4] * Q[k, 4] + Q[k, 5] * Q[k, 5] + Q[k, 6] * Q[k, 6]
        if s < 1e-24:
            return 2
    return 0


@njit(**_OPTS)
def aba_one(tree, geom, q, v, tau, out):  # type: ignore[no-untyped-def]
    """dv/dt for one state (one compiled call from Python); False if a length is wrong, a
    value is not finite or the base quaternion is zero (norm below 1e-12)."""
    nb = tree.shape[0]
    if q.shape[0] != nb + 6 or v.shape[0] != nb + 5 or tau.shape[0] != nb - 1:
        return False
    if out.shape[0] != nb + 5:
        return False
    if not (_finite(q) and _finite(v) and _finite(tau)):
        return False
    if q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6] < 1e-24:
        return False
    aba_into(tree, geom, q, v, tau, np.zeros(0), out, np.empty((nb, W_WIDTH)))
    return True


@njit(**_OPTS)
def batch_aba(tree, geom, Q, V, TAU, WB, OUT):  # type: ignore[no-untyped-def]
    """Per state, :func:`aba_into`; WB (N, 6) base wrenches, or (N, 0): none."""
    ws = np.empty((tree.shape[0], W_WIDTH))
    for k in range(Q.shape[0]):
        aba_into(tree, geom, Q[k], V[k], TAU[k], WB[k], OUT[k], ws)


@njit(**_OPTS)
def batch_crba(tree, geom, Q, OUT):  # type: ignore[no-untyped-def]
    ws = np.empty((tree.shape[0], W_WIDTH))
    for k in range(Q.shape[0]):
        crba_into(tree, geom, Q[k], OUT[k], ws)


@njit(**_OPTS)
def batch_bias(tree, geom, Q, V, OUT):  # type: ignore[no-untyped-def]
    ws = np.empty((tree.shape[0], W_WIDTH))
    for k in range(Q.shape[0]):
        bias_into(tree, geom, Q[k], V[k], OUT[k], ws)


@njit(**_OPTS)
def batch_frame(tree, geom, frames, f, ref, Q, POSE, JAC, want_jac):  # type: ignore[no-untyped-def]
    ws = np.empty((tree.shape[0], W_WIDTH))
    for k in range(Q.shape[0]):
        forward_kinematics(tree, geom, Q[k], ws)
        if want_jac:
            frame_jacobian_into(tree, frames, f, ref, ws, POSE[k], JAC[k])
        else:
            frame_pose_into(frames, f, ws, POSE[k])
            for r in range(3):
                POSE[k, r, 3] += ws[0, W_O + r]


@njit(**_OPTS)
def batch_invariants(tree, geom, Q, V, OUT):  # type: ignore[no-untyped-def]
    ws = np.empty((tree.shape[0], W_WIDTH))
    for k in range(Q.shape[0]):
        invariants_into(tree, geom, Q[k], V[k], OUT[k], ws)


@njit(**_OPTS)
def batch_configuration_rate(Q, V, OUT):  # type: ignore[no-untyped-def]
    w = np.empty(W_WIDTH)
    for k in range(Q.shape[0]):
        configuration_rate_into(Q[k], V[k], OUT[k], w)


@njit(**_OPTS)
def base_elimination(H, L, X):  # type: ignore[no-untyped-def]
    """``X = H_b^-1 H_bm`` (6, n); L (36,) receives the Cholesky factor of H_b."""
    n = X.shape[1]
    for r in range(6):
        for c in range(6):
            L[6 * r + c] = H[r, c]
    cholesky_flat(L, 0, 6)
    col = L[36:42]
    for k in range(n):
        for r in range(6):
            col[r] = H[r, 6 + k]
        cholesky_solve_flat(L, 0, 6, col, 0)
        for r in range(6):
            X[r, k] = col[r]


@njit(**_OPTS)
def held_elimination(H, L, X, free):  # type: ignore[no-untyped-def]
    """:func:`base_elimination` with the held base coordinates (``free[r] == 0``) removed:
    ``X_f = H_ff^-1 H_fm`` on the free rows, zero on the held ones (the elimination of
    :mod:`spacerobot.control.base`, eq. 2). L (42,) receives the factor of the masked H_b."""
    n = X.shape[1]
    for r in range(6):
        for c in range(6):
            L[6 * r + c] = H[r, c] if free[r] * free[c] != 0.0 else (1.0 if r == c else 0.0)
    cholesky_flat(L, 0, 6)
    col = L[36:42]
    for k in range(n):
        for r in range(6):
            col[r] = H[r, 6 + k] if free[r] != 0.0 else 0.0
        cholesky_solve_flat(L, 0, 6, col, 0)
        for r in range(6):
            X[r, k] = col[r]


@njit(**_OPTS)
def batch_reduced(tree, geom, frames, f, Q, VM, JS, HS, CS, VB, want_c):  # type: ignore[no-untyped-def]
    """Per state: J* (6, n) of frame f (LOCAL_WORLD_ALIGNED), H* (n, n), the zero-momentum
    base velocity ``v_b = -X v_m`` (6,) and, if ``want_c``, ``c* = c_m - X^T c_b`` at
    ``[v_b, v_m]``; X = H_b^-1 H_bm."""
    nb = tree.shape[0]
    n = nb - 1
    d = 6 + n
    ws = np.empty((nb, W_WIDTH))
    H = np.empty((d, d))
    J = np.empty((6, d))
    X = np.empty((6, n))
    T = np.empty((4, 4))
    L = np.empty(42)
    vel = np.empty(d)
    c = np.empty(d)
    for k in range(Q.shape[0]):
        crba_into(tree, geom, Q[k], H, ws)
        frame_jacobian_into(tree, frames, f, LOCAL_WORLD_ALIGNED, ws, T, J)
        base_elimination(H, L, X)
        for r in range(6):
            for j in range(n):
                s = J[r, 6 + j]
                for b in range(6):
                    s -= J[r, b] * X[b, j]
                JS[k, r, j] = s
        for i in range(n):
            for j in range(n):
                s = H[6 + i, 6 + j]
                for b in range(6):
                    s -= H[b, 6 + i] * X[b, j]
                HS[k, i, j] = s
        for r in range(6):
            s = 0.0
            for j in range(n):
                s -= X[r, j] * VM[k, j]
            VB[k, r] = s
            vel[r] = s
        if want_c:
            for j in range(n):
                vel[6 + j] = VM[k, j]
            bias_into(tree, geom, Q[k], vel, c, ws)
            for j in range(n):
                s = c[6 + j]
                for b in range(6):
                    s -= X[b, j] * c[b]
                CS[k, j] = s


# --------------------------------------------------------------------------- coupled trees
#
# A robot whose tree joints follow others (mimic joints) has the coordinates q (7+n), v (6+n)
# and the coupling table ``cpl`` (n_t, 3): per tree joint j its coordinate index k_j, the
# multiplier m_j and the offset o_j, so ``q_tree[7+j] = m_j q[7+k_j] + o_j`` and
# ``v_tree[6+j] = m_j v[6+k_j]``; G = d v_tree / d v (identity on the base). An uncoupled robot
# has an empty table (0, 3) and never reaches these kernels.


@njit(**_OPTS)
def n_coordinates(tree, cpl):  # type: ignore[no-untyped-def]
    """n, the number of joint coordinates: n_t for an empty table."""
    if cpl.shape[0] == 0:
        return tree.shape[0] - 1
    n = 0
    for j in range(cpl.shape[0]):
        n = max(n, int(cpl[j, 0]) + 1)
    return n


@njit(**_OPTS)
def tree_state(cpl, q, v):  # type: ignore[no-untyped-def]
    """(q_tree (7+n_t), v_tree (6+n_t)) of the coordinates (q, v)."""
    nt = cpl.shape[0]
    qt = np.empty(7 + nt)
    vt = np.empty(6 + nt)
    for r in range(7):
        qt[r] = q[r]
    for r in range(6):
        vt[r] = v[r]
    for j in range(nt):
        k = int(cpl[j, 0])
        qt[7 + j] = cpl[j, 1] * q[7 + k] + cpl[j, 2]
        vt[6 + j] = cpl[j, 1] * v[6 + k]
    return qt, vt


@njit(**_OPTS)
def couple_columns(cpl, A, n):  # type: ignore[no-untyped-def]
    """``A G_m`` for A (r, n_t) whose columns are tree joints: (r, n)."""
    out = np.zeros((A.shape[0], n))
    for j in range(cpl.shape[0]):
        k = int(cpl[j, 0])
        for r in range(A.shape[0]):
            out[r, k] += cpl[j, 1] * A[r, j]
    return out


@njit(**_OPTS)
def couple_force(cpl, f, n):  # type: ignore[no-untyped-def]
    """``G^T f`` for a generalized force f (6+n_t): (6+n)."""
    out = np.zeros(6 + n)
    for r in range(6):
        out[r] = f[r]
    for j in range(cpl.shape[0]):
        out[6 + int(cpl[j, 0])] += cpl[j, 1] * f[6 + j]
    return out


@njit(**_OPTS)
def couple_inertia(cpl, H, n):  # type: ignore[no-untyped-def]
    """``G^T H G`` for a tree mass matrix H (6+n_t, 6+n_t): (6+n, 6+n)."""
    nt = cpl.shape[0]
    HG = np.zeros((6 + nt, 6 + n))  # H G
    for r in range(6 + nt):
        for c in range(6):
            HG[r, c] = H[r, c]
        for j in range(nt):
            HG[r, 6 + int(cpl[j, 0])] += cpl[j, 1] * H[r, 6 + j]
    out = np.zeros((6 + n, 6 + n))
    for c in range(6 + n):
        for r in range(6):
            out[r, c] = HG[r, c]
        for j in range(nt):
            out[6 + int(cpl[j, 0]), c] += cpl[j, 1] * HG[6 + j, c]
    return out


@njit(**_OPTS)
def coupled_aba_into(tree, geom, cpl, q, v, tau, wb, out, ws):  # type: ignore[no-untyped-def]
    """Forward dynamics of a coupled tree in its coordinates, by the projected solve:
    ``(G^T H G) dv/dt = [wb (6), tau] - G^T c`` with H (CRBA) and c (RNEA) of the tree at the
    tree state; tau (n) is conjugate to the coordinates, wb the base wrench as in
    :func:`aba_into` (empty: none). O(n_t^2 + n^3)."""
    n = tau.shape[0]
    d = 6 + n
    qt, vt = tree_state(cpl, q, v)
    H = np.empty((tree.shape[0] + 5, tree.shape[0] + 5))
    crba_into(tree, geom, qt, H, ws)
    c = np.empty(tree.shape[0] + 5)
    bias_into(tree, geom, qt, vt, c, ws)
    Hc = couple_inertia(cpl, H, n)
    b = couple_force(cpl, c, n)
    L = np.empty(d * d)
    for r in range(d):
        for k in range(d):
            L[d * r + k] = Hc[r, k]
    for r in range(d):
        out[r] = -b[r] + (tau[r - 6] if r >= 6 else (wb[r] if wb.shape[0] > 0 else 0.0))
    cholesky_flat(L, 0, d)
    cholesky_solve_flat(L, 0, d, out, 0)


@njit(**_OPTS)
def batch_coupled_aba(tree, geom, cpl, Q, V, TAU, WB, OUT):  # type: ignore[no-untyped-def]
    """Per state, :func:`coupled_aba_into`; WB as in :func:`batch_aba`."""
    ws = np.empty((tree.shape[0], W_WIDTH))
    for k in range(Q.shape[0]):
        coupled_aba_into(tree, geom, cpl, Q[k], V[k], TAU[k], WB[k], OUT[k], ws)
