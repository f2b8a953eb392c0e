"""Compiled kernels of planar free-floating dynamics, one algorithm for every n.

All kernels take the packed parameter vector ``p`` of :attr:`PlanarRobot.packed` and write
into caller-owned arrays, so the batched loops and the closed-loop simulator allocate nothing
per state. Bodies are 0 (base) .. n; "pivots" are the points about which each body's rotation
coordinate turns: pivot 0 is the base CoM, pivot j the joint j, pivot n+1 the end-effector.

Glossary
--------
p     : packed parameters ``[b0, alpha, m0..mn, I0..In, a1..an, b1..bn]``.
q     : ``[x0, y0, theta0, q1..qn]``;  qd its time derivative.
piv   : (n+2, 2) pivot points;  com: (n+1, 2) body CoMs;  phi: (n+1,) absolute angles.
H     : (3+n, 3+n) generalized inertia;  c: (3+n,) Coriolis and centrifugal terms.

The mass matrix is the composite sum ``H = sum_i m_i Jv_i^T Jv_i + I_i Jw_i^T Jw_i`` and the
bias vector is ``c = sum_i Jv_i^T m_i (dJv_i/dt qd)``: in the plane the angular Jacobians are
constant and no gyroscopic term exists, so these are the exact Lagrangian terms (spec 1.3-1.4).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_OPTS = {"cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False}


@njit(**_OPTS)
def n_of(p):  # type: ignore[no-untyped-def]
    """Number of joints encoded in a packed parameter vector."""
    return (p.shape[0] - 4) // 4


@njit(**_OPTS)
def workspace(n):  # type: ignore[no-untyped-def]
    """Scratch views for one state, carved from one allocation.

    Returns ``(piv, com, phi, om, H, c, Lc, X, tmp)`` with shapes (n+2, 2), (n+1, 2), (n+1,),
    (n+1,), (d, d), (d,), (d, d), (3, d), (d,) where d = 3 + n.
    """
    d = 3 + n
    sizes = (2 * (n + 2), 2 * (n + 1), n + 1, n + 1, d * d, d, d * d, 3 * d, d)
    total = 0
    for s in sizes:
        total += s
    buf = np.empty(total)
    o0 = 0
    o1 = o0 + sizes[0]
    o2 = o1 + sizes[1]
    o3 = o2 + sizes[2]
    o4 = o3 + sizes[3]
    o5 = o4 + sizes[4]
    o6 = o5 + sizes[5]
    o7 = o6 + sizes[6]
    o8 = o7 + sizes[7]
    return (
        buf[o0:o1].reshape((n + 2, 2)),
        buf[o1:o2].reshape((n + 1, 2)),
        buf[o2:o3],
        buf[o3:o4],
        buf[o4:o5].reshape((d, d)),
        buf[o5:o6],
        buf[o6:o7].reshape((d, d)),
        buf[o7:o8].reshape((3, d)),
        buf[o8 : o8 + sizes[8]],
    )


@njit(**_OPTS)
def kinematics(p, q, piv, com, phi):  # type: ignore[no-untyped-def]
    """Fill pivots, CoMs and absolute angles (spec 1.2)."""
    n = n_of(p)
    b0 = p[0]
    phi[0] = q[2]
    piv[0, 0] = q[0]
    piv[0, 1] = q[1]
    com[0, 0] = q[0]
    com[0, 1] = q[1]
    piv[1, 0] = q[0] + b0 * np.cos(q[2])
    piv[1, 1] = q[1] + b0 * np.sin(q[2])
    ang = q[2] + p[1]
    for i in range(1, n + 1):
        ang += q[2 + i]
        phi[i] = ang
        ai = p[2 * n + 3 + i]
        li = ai + p[3 * n + 3 + i]
        ca = np.cos(ang)
        sa = np.sin(ang)
        com[i, 0] = piv[i, 0] + ai * ca
        com[i, 1] = piv[i, 1] + ai * sa
        piv[i + 1, 0] = piv[i, 0] + li * ca
        piv[i + 1, 1] = piv[i, 1] + li * sa


@njit(**_OPTS)
def mass_matrix_from_kin(p, piv, com, H):  # type: ignore[no-untyped-def]
    """Generalized inertia H from filled kinematics (composite-body sums)."""
    n = n_of(p)
    d = 3 + n
    for r in range(d):
        for s in range(d):
            H[r, s] = 0.0
    mtot = 0.0
    for i in range(n + 1):
        mi = p[2 + i]
        Ii = p[3 + n + i]
        mtot += mi
        for k in range(i + 1):
            dkx = com[i, 0] - piv[k, 0]
            dky = com[i, 1] - piv[k, 1]
            H[0, 2 + k] -= mi * dky
            H[1, 2 + k] += mi * dkx
            for j in range(k + 1):
                djx = com[i, 0] - piv[j, 0]
                djy = com[i, 1] - piv[j, 1]
                H[2 + j, 2 + k] += mi * (djx * dkx + djy * dky) + Ii
    H[0, 0] = mtot
    H[1, 1] = mtot
    for r in range(d):
        for s in range(r):
            H[r, s] = H[s, r]


@njit(**_OPTS)
def angular_rates(p, qd, om):  # type: ignore[no-untyped-def]
    """Absolute angular rates Omega_0..Omega_n."""
    n = n_of(p)
    w = qd[2]
    om[0] = w
    for i in range(1, n + 1):
        w += qd[2 + i]
        om[i] = w


@njit(**_OPTS)
def bias_from_kin(p, piv, com, om, c):  # type: ignore[no-untyped-def]
    """Coriolis and centrifugal vector c from filled kinematics and rates."""
    n = n_of(p)
    d = 3 + n
    for r in range(d):
        c[r] = 0.0
    # running centripetal acceleration of the current pivot
    ax = 0.0
    ay = 0.0
    for i in range(n + 1):
        w2 = om[i] * om[i]
        mi = p[2 + i]
        fx = mi * (ax - w2 * (com[i, 0] - piv[i, 0]))
        fy = mi * (ay - w2 * (com[i, 1] - piv[i, 1]))
        c[0] += fx
        c[1] += fy
        for j in range(i + 1):
            c[2 + j] += (com[i, 0] - piv[j, 0]) * fy - (com[i, 1] - piv[j, 1]) * fx
        ax -= w2 * (piv[i + 1, 0] - piv[i, 0])
        ay -= w2 * (piv[i + 1, 1] - piv[i, 1])


@njit(**_OPTS)
def point_jacobian(p, piv, x, y, J):  # type: ignore[no-untyped-def]
    """Jacobian (2, 3+n) of the point (x, y) fixed on the last body."""
    n = n_of(p)
    J[0, 0] = 1.0
    J[0, 1] = 0.0
    J[1, 0] = 0.0
    J[1, 1] = 1.0
    for k in range(n + 1):
        J[0, 2 + k] = -(y - piv[k, 1])
        J[1, 2 + k] = x - piv[k, 0]


@njit(**_OPTS)
def cholesky(A, L, d):  # type: ignore[no-untyped-def]
    """Lower Cholesky factor of the leading d x d block of A into L."""
    for j in range(d):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        ljj = np.sqrt(s)
        L[j, j] = ljj
        for i in range(j + 1, d):
            t = A[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / ljj
        for i in range(j):
            L[i, j] = 0.0


@njit(**_OPTS)
def cholesky_solve(L, b, d):  # type: ignore[no-untyped-def]
    """Solve (L L^T) x = b in place for the leading d entries of b."""
    for i in range(d):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * b[k]
        b[i] = s / L[i, i]
    for i in range(d - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, d):
            s -= L[k, i] * b[k]
        b[i] = s / L[i, i]


@njit(**_OPTS)
def forward_dynamics_into(p, q, qd, tau, out, ws):  # type: ignore[no-untyped-def]
    """qdd of the free-floating robot: H qdd + c = [0, 0, 0, tau] (spec 1.5)."""
    piv, com, phi, om, H, c, Lc, _, _ = ws
    n = n_of(p)
    d = 3 + n
    kinematics(p, q, piv, com, phi)
    mass_matrix_from_kin(p, piv, com, H)
    angular_rates(p, qd, om)
    bias_from_kin(p, piv, com, om, c)
    for r in range(3):
        out[r] = -c[r]
    for r in range(n):
        out[3 + r] = tau[r] - c[3 + r]
    cholesky(H, Lc, d)
    cholesky_solve(Lc, out, d)


@njit(**_OPTS)
def base_elimination(p, H, Lc, X):  # type: ignore[no-untyped-def]
    """X = Hb^-1 Hbm (3, n), with Lc the Cholesky factor of Hb."""
    n = n_of(p)
    cholesky(H, Lc, 3)
    col = Lc[3]  # row 3 of Lc is free: only the 3 x 3 block is factorised (d >= 4)
    for k in range(n):
        for r in range(3):
            col[r] = H[r, 3 + k]
        cholesky_solve(Lc, col, 3)
        for r in range(3):
            X[r, k] = col[r]


@njit(**_OPTS)
def generalized_jacobian_into(p, q, Jstar, ws):  # type: ignore[no-untyped-def]
    """J* = J_m - J_b H_b^-1 H_bm (2, n); leaves kinematics, H and X = H_b^-1 H_bm in ws."""
    piv, com, phi, _, H, _, Lc, X, _ = ws
    n = n_of(p)
    kinematics(p, q, piv, com, phi)
    mass_matrix_from_kin(p, piv, com, H)
    base_elimination(p, H, Lc, X)
    xe = piv[n + 1, 0]
    ye = piv[n + 1, 1]
    # J_b = [I2 | S(x - r0)], J_m columns S(x - J_k)
    for k in range(n):
        jx = -(ye - piv[1 + k, 1])
        jy = xe - piv[1 + k, 0]
        Jstar[0, k] = jx - X[0, k] + (ye - piv[0, 1]) * X[2, k]
        Jstar[1, k] = jy - X[1, k] - (xe - piv[0, 0]) * X[2, k]


@njit(**_OPTS)
def generalized_jacobian_rate(p, qd, piv, com, H, Lc, X, Jd, vp, vc, Hd, Xd):  # type: ignore[no-untyped-def]
    """dJ*/dt along the motion qd, from the kinematics, H, the Cholesky factor of H_b and
    X = H_b^-1 H_bm left by :func:`generalized_jacobian_into`.

    ``dJ*/dt = dJ_m/dt - dJ_b/dt X - J_b dX/dt`` with ``dX/dt = H_b^-1 (dH_bm/dt - dH_b/dt X)``;
    the rows 0..2 of dH/dt come from the point velocities of the chain. Scratch: vp (n+2, 2),
    vc (n+1, 2), Hd (3, 3+n), Xd (3, n).
    """
    n = n_of(p)
    d = 3 + n
    vp[0, 0] = qd[0]
    vp[0, 1] = qd[1]
    w = 0.0
    for i in range(n + 1):
        w += qd[2 + i]
        vc[i, 0] = vp[i, 0] - w * (com[i, 1] - piv[i, 1])
        vc[i, 1] = vp[i, 1] + w * (com[i, 0] - piv[i, 0])
        vp[i + 1, 0] = vp[i, 0] - w * (piv[i + 1, 1] - piv[i, 1])
        vp[i + 1, 1] = vp[i, 1] + w * (piv[i + 1, 0] - piv[i, 0])
    for r in range(3):
        for c in range(d):
            Hd[r, c] = 0.0
    for i in range(n + 1):
        mi = p[2 + i]
        d0x = com[i, 0] - piv[0, 0]
        d0y = com[i, 1] - piv[0, 1]
        v0x = vc[i, 0] - vp[0, 0]
        v0y = vc[i, 1] - vp[0, 1]
        for k in range(i + 1):
            dvx = vc[i, 0] - vp[k, 0]
            dvy = vc[i, 1] - vp[k, 1]
            Hd[0, 2 + k] -= mi * dvy
            Hd[1, 2 + k] += mi * dvx
            dkx = com[i, 0] - piv[k, 0]
            dky = com[i, 1] - piv[k, 1]
            Hd[2, 2 + k] += mi * (v0x * dkx + v0y * dky + d0x * dvx + d0y * dvy)
    Hd[2, 0] = Hd[0, 2]
    Hd[2, 1] = Hd[1, 2]
    col = Lc[3]
    for k in range(n):
        for r in range(3):
            s = Hd[r, 3 + k]
            for c in range(3):
                s -= Hd[r, c] * X[c, k]
            col[r] = s
        cholesky_solve(Lc, col, 3)
        for r in range(3):
            Xd[r, k] = col[r]
    xe = piv[n + 1, 0]
    ye = piv[n + 1, 1]
    vx = vp[n + 1, 0]
    vy = vp[n + 1, 1]
    for k in range(n):
        Jd[0, k] = -(vy - vp[1 + k, 1]) + (vy - vp[0, 1]) * X[2, k] - Xd[0, k] + (ye - piv[0, 1]) * Xd[2, k]
        Jd[1, k] = (vx - vp[1 + k, 0]) - (vx - vp[0, 0]) * X[2, k] - Xd[1, k] - (xe - piv[0, 0]) * Xd[2, k]


@njit(**_OPTS)
def reduced_into(p, q, qd_m, Jstar, Hstar, cstar, qd_b, ws):  # type: ignore[no-untyped-def]
    """J* (2, n), H* (n, n), c* (n,) and the zero-momentum base rates (3,) (spec 1.7-1.8)."""
    piv, com, phi, om, H, c, Lc, X, qd = ws
    n = n_of(p)
    generalized_jacobian_into(p, q, Jstar, ws)
    for j in range(n):
        for k in range(n):
            s = H[3 + j, 3 + k]
            for r in range(3):
                s -= H[r, 3 + j] * X[r, k]
            Hstar[j, k] = s
    for r in range(3):
        s = 0.0
        for k in range(n):
            s -= X[r, k] * qd_m[k]
        qd_b[r] = s
        qd[r] = s
    for k in range(n):
        qd[3 + k] = qd_m[k]
    angular_rates(p, qd, om)
    bias_from_kin(p, piv, com, om, c)
    for k in range(n):
        s = c[3 + k]
        for r in range(3):
            s -= X[r, k] * c[r]
        cstar[k] = s


@njit(**_OPTS)
def momentum_into(p, q, qd, out, ws):  # type: ignore[no-untyped-def]
    """[Px, Py, L_O]: linear momentum and angular momentum about the world origin."""
    piv, com, phi, _, H, _, _, _, _ = ws
    n = n_of(p)
    d = 3 + n
    kinematics(p, q, piv, com, phi)
    mass_matrix_from_kin(p, piv, com, H)
    h = np.zeros(3)
    for r in range(3):
        for s in range(d):
            h[r] += H[r, s] * qd[s]
    out[0] = h[0]
    out[1] = h[1]
    out[2] = h[2] + q[0] * h[1] - q[1] * h[0]


@njit(**_OPTS)
def kinetic_energy_of(p, q, qd, ws):  # type: ignore[no-untyped-def]
    """T = 1/2 qd^T H qd."""
    piv, com, phi, _, H, _, _, _, _ = ws
    n = n_of(p)
    d = 3 + n
    kinematics(p, q, piv, com, phi)
    mass_matrix_from_kin(p, piv, com, H)
    t = 0.0
    for r in range(d):
        for s in range(d):
            t += qd[r] * H[r, s] * qd[s]
    return 0.5 * t


@njit(**_OPTS)
def center_of_mass_into(p, com, out):  # type: ignore[no-untyped-def]
    """System CoM from filled body CoMs."""
    n = n_of(p)
    mt = 0.0
    sx = 0.0
    sy = 0.0
    for i in range(n + 1):
        mi = p[2 + i]
        mt += mi
        sx += mi * com[i, 0]
        sy += mi * com[i, 1]
    out[0] = sx / mt
    out[1] = sy / mt


@njit(**_OPTS)
def forward_dynamics_one(p, q, qd, tau, out):  # type: ignore[no-untyped-def]
    """qdd for one state into ``out`` (returning an array from numba costs more than this)."""
    forward_dynamics_into(p, q, qd, tau, out, workspace(n_of(p)))


# --------------------------------------------------------------------------- batched drivers


@njit(**_OPTS)
def batch_forward_dynamics(p, Q, QD, TAU, OUT):  # type: ignore[no-untyped-def]
    ws = workspace(n_of(p))
    for k in range(Q.shape[0]):
        forward_dynamics_into(p, Q[k], QD[k], TAU[k], OUT[k], ws)


@njit(**_OPTS)
def batch_mass_matrix(p, Q, OUT):  # type: ignore[no-untyped-def]
    piv, com, phi, _, _, _, _, _, _ = workspace(n_of(p))
    for k in range(Q.shape[0]):
        kinematics(p, Q[k], piv, com, phi)
        mass_matrix_from_kin(p, piv, com, OUT[k])


@njit(**_OPTS)
def batch_nonlinear_terms(p, Q, QD, OUT):  # type: ignore[no-untyped-def]
    piv, com, phi, om, _, _, _, _, _ = workspace(n_of(p))
    for k in range(Q.shape[0]):
        kinematics(p, Q[k], piv, com, phi)
        angular_rates(p, QD[k], om)
        bias_from_kin(p, piv, com, om, OUT[k])


@njit(**_OPTS)
def batch_end_effector(p, Q, X, JAC, want_jac):  # type: ignore[no-untyped-def]
    n = n_of(p)
    piv, com, phi, _, _, _, _, _, _ = workspace(n)
    for k in range(Q.shape[0]):
        kinematics(p, Q[k], piv, com, phi)
        X[k, 0] = piv[n + 1, 0]
        X[k, 1] = piv[n + 1, 1]
        if want_jac:
            point_jacobian(p, piv, piv[n + 1, 0], piv[n + 1, 1], JAC[k])


@njit(**_OPTS)
def batch_reduced(p, Q, QDM, JS, HS, CS, QDB):  # type: ignore[no-untyped-def]
    ws = workspace(n_of(p))
    for k in range(Q.shape[0]):
        reduced_into(p, Q[k], QDM[k], JS[k], HS[k], CS[k], QDB[k], ws)


@njit(**_OPTS)
def batch_momentum(p, Q, QD, OUT):  # type: ignore[no-untyped-def]
    ws = workspace(n_of(p))
    for k in range(Q.shape[0]):
        momentum_into(p, Q[k], QD[k], OUT[k], ws)


@njit(**_OPTS)
def batch_kinetic_energy(p, Q, QD, OUT):  # type: ignore[no-untyped-def]
    ws = workspace(n_of(p))
    for k in range(Q.shape[0]):
        OUT[k] = kinetic_energy_of(p, Q[k], QD[k], ws)


@njit(**_OPTS)
def batch_center_of_mass(p, Q, OUT):  # type: ignore[no-untyped-def]
    piv, com, phi, _, _, _, _, _, _ = workspace(n_of(p))
    for k in range(Q.shape[0]):
        kinematics(p, Q[k], piv, com, phi)
        center_of_mass_into(p, com, OUT[k])
