"""Compiled closed loop: plant (true model) + controller (nominal model) under fixed-step RK4.

The right-hand side is evaluated at every Runge-Kutta stage. Time-only signals (the reference,
the disturbance, the actuator-fault tables) arrive tabulated on the stage grid
``t_j = j dt / 2``: stage 1 of step k reads row 2k, stages 2 and 3 row 2k+1, stage 4 row 2k+2,
so the tables are exact, not interpolated.

Glossary
--------
pt, pn     : packed true and nominal robot parameters.
cp, ip, so : packed controller gains, network input map, simulation options.
x          : augmented state ``[q, qd, vec(W1_hat) (L*2), vec(W2_hat) (L*n), alpha (n, filter)]``.
J0, M0, c0 : nominal J_G0, M0 = H*, c0 = c* (spec 1.9).

References
----------
Zhang et al. (2015), eqs. (8) to (18); design specification sections 2.4, 2.5 and 2.8.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from spacerobot.control.chebyshev import basis_into, basis_rate_into
from spacerobot.control.controllers import (
    CP_ETA1,
    CP_ETA2,
    CP_FILTER,
    CP_K1,
    CP_K2,
    CP_KD,
    CP_KIND,
    CP_KP,
    CP_NETWORKS,
    CP_ORDER,
    CP_RHO1,
    CP_TAU_F,
    CP_XI1,
    CP_XI2,
)
from spacerobot.control.inputs import channels_into
from spacerobot.dynamics._kernels import (
    angular_rates,
    cholesky,
    cholesky_solve,
    forward_dynamics_into,
    generalized_jacobian_rate,
    kinematics,
    n_of,
    reduced_into,
    workspace,
)

_OPTS = {"cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False}

# simulation options ``so``
SO_DT, SO_TAU_LIMIT, SO_LIMIT_ABORT, SO_SING, SO_DIV_Z1, SO_DIV_STATE = range(6)
SO_SIZE = 6

STATUS = ("success", "singularity", "nan", "diverged", "torque_limit")
ST_OK, ST_SING, ST_NAN, ST_DIV, ST_LIMIT = range(5)

# log groups, in order; widths depend on n, d = 3 + n and L (see spacerobot.simulation.layout)
LOG_GROUPS = (
    "t", "q", "qd", "x", "xdot", "xd", "xd_dot", "z1", "z2", "tau", "tau_m", "tau_d",
    "f1", "f2", "f1_hat", "f2_hat", "W1_fro", "W2_fro", "manipulability", "qbar", "qbar_dot",
    "s_hat", "qdd", "theta", "W1", "W2",
)  # fmt: skip
(
    G_T, G_Q, G_QD, G_X, G_XDOT, G_XD, G_XD1, G_Z1, G_Z2, G_TAU, G_TAUM, G_TAUD, G_F1, G_F2,
    G_F1H, G_F2H, G_W1F, G_W2F, G_MANIP, G_QBAR, G_QBARD, G_SHAT, G_QDD, G_THETA, G_W1, G_W2,
) = range(26)  # fmt: skip


@njit(**_OPTS)
def cl_workspace(n, L, p_inputs):  # type: ignore[no-untyped-def]
    """Scratch arrays of one closed-loop right-hand side."""
    d = 3 + n
    L1 = max(L, 1)
    return (
        workspace(n),  # 0 true plant
        workspace(n),  # 1 nominal model
        np.empty((2, n)),  # 2 J0
        np.empty((n, n)),  # 3 M0
        np.empty(n),  # 4 c0
        np.empty(3),  # 5 qd_b scratch
        np.empty(0),  # 6 unused
        np.empty(0),  # 7 unused
        np.empty((2, n)),  # 8 J0dot
        np.empty(max(p_inputs, 1)),  # 9 X
        np.empty(max(p_inputs, 1)),  # 10 Xd
        np.empty(L1),  # 11 theta
        np.empty(L1),  # 12 thetad
        np.empty(2),  # 13 x (end-effector)
        np.empty(2),  # 14 xdot
        np.empty((n, n)),  # 15 Cholesky of M0
        np.empty(d),  # 16 q shifted
        np.empty(n),  # 17 qbar
        np.empty(n),  # 18 z2
        np.empty(n),  # 19 u / qbar_dot
        np.empty(n),  # 20 tau
        np.empty(n),  # 21 tau_m
        np.empty(n),  # 22 tau applied
        np.empty(d),  # 23 qdd
        np.zeros(2),  # 24 flags: [torque limit met, unused]
        np.empty(n),  # 25 scratch n
        np.empty((n + 2, 2)),  # 26 pivot velocities
        np.empty((n + 1, 2)),  # 27 CoM velocities
        np.empty((3, d)),  # 28 rows 0..2 of dH/dt
        np.empty((3, n)),  # 29 dX/dt
    )


@njit(**_OPTS)
def _end_effector_motion(p, q, qd, ws, x, xdot):  # type: ignore[no-untyped-def]
    """Measured x and xdot = J qd (fills ws kinematics and angular rates)."""
    piv, com, phi, om = ws[0], ws[1], ws[2], ws[3]
    n = n_of(p)
    kinematics(p, q, piv, com, phi)
    angular_rates(p, qd, om)
    x[0] = piv[n + 1, 0]
    x[1] = piv[n + 1, 1]
    xdot[0] = qd[0]
    xdot[1] = qd[1]
    for k in range(n + 1):  # column 2 + k of the Jacobian is S (x - pivot k)
        xdot[0] -= qd[2 + k] * (x[1] - piv[k, 1])
        xdot[1] += qd[2 + k] * (x[0] - piv[k, 0])


@njit(**_OPTS)
def _inverse_gram(J):  # type: ignore[no-untyped-def]
    """(A^-1 entries, sqrt(det A)) for A = J J^T (2 x 2); sqrt(det A) = |det J| when n = 2."""
    a00 = 0.0
    a01 = 0.0
    a11 = 0.0
    for k in range(J.shape[1]):
        a00 += J[0, k] * J[0, k]
        a01 += J[0, k] * J[1, k]
        a11 += J[1, k] * J[1, k]
    det = a00 * a11 - a01 * a01
    return a11 / det, -a01 / det, a00 / det, np.sqrt(max(det, 0.0))


@njit(**_OPTS)
def _jdot(pn, qd, ws):  # type: ignore[no-untyped-def]
    """dJ_G0/dt along the measured motion, analytic (spec 2.5); needs reduced_into done first."""
    wsn = ws[1]
    generalized_jacobian_rate(
        pn, qd, wsn[0], wsn[1], wsn[4], wsn[6], wsn[7], ws[8], ws[26], ws[27], ws[28], ws[29]
    )
    return ws[8]


@njit(**_OPTS)
def _cnn_law(cp, ip, n, L, q, qd, x, ref, dx, ws, pn):  # type: ignore[no-untyped-def]
    """The corrected control law (16) with adaptive laws (17), (18); fills ws[20] with tau.

    Returns (f1_hat, s_hat) as 2-tuples for the log; qbar is left in ws[17], z2 in ws[18] and
    dqbar/dt in ws[19].
    """
    d = 3 + n
    J0, M0, c0 = ws[2], ws[3], ws[4]
    X, Xd, theta, thetad, xe, xdot = ws[9], ws[10], ws[11], ws[12], ws[13], ws[14]
    qbar, z2, qbd, tau = ws[17], ws[18], ws[19], ws[20]
    k1, k2, rho1 = cp[CP_K1], cp[CP_K2], cp[CP_RHO1]
    nets = cp[CP_NETWORKS] != 0.0
    filt = cp[CP_FILTER] != 0.0
    qdm = qd[3:]
    W1 = x[2 * d : 2 * d + 2 * L].reshape((L, 2))
    W2 = x[2 * d + 2 * L : 2 * d + 2 * L + n * L].reshape((L, n))
    dW1 = dx[2 * d : 2 * d + 2 * L].reshape((L, 2))
    dW2 = dx[2 * d + 2 * L : 2 * d + 2 * L + n * L].reshape((L, n))
    order = int(cp[CP_ORDER])
    ws0 = ws[0]
    channels_into(ip, n, q, qd, ws0[2], ws0[3], xe, xdot, ref, X, Xd)
    if filt:
        basis_into(X, order, theta)
    else:
        basis_rate_into(X, Xd, order, theta, thetad)
    z10 = xe[0] - ref[0, 0]
    z11 = xe[1] - ref[0, 1]
    e0 = xdot[0] - ref[1, 0]
    e1 = xdot[1] - ref[1, 1]
    f10 = 0.0
    f11 = 0.0
    if nets:
        for i in range(L):
            f10 += W1[i, 0] * theta[i]
            f11 += W1[i, 1] * theta[i]
    v0 = -k1 * z10 + ref[1, 0] - f10
    v1 = -k1 * z11 + ref[1, 1] - f11
    i00, i01, i11, _ = _inverse_gram(J0)
    w0 = i00 * v0 + i01 * v1
    w1 = i01 * v0 + i11 * v1
    for k in range(n):
        qbar[k] = J0[0, k] * w0 + J0[1, k] * w1
        z2[k] = qdm[k] - qbar[k]
    s0 = -v0
    s1 = -v1
    for k in range(n):
        s0 += J0[0, k] * qdm[k]
        s1 += J0[1, k] * qdm[k]
    # adaptive laws (17) and (18)
    nz1 = z10 * z10 + z11 * z11
    nz2 = 0.0
    for k in range(n):
        nz2 += z2[k] * z2[k]
    g1 = 1.0 / cp[CP_XI1]
    g2 = 1.0 / cp[CP_XI2]
    l1 = cp[CP_ETA1] * nz1
    l2 = cp[CP_ETA2] * nz2
    for i in range(L):
        th = theta[i]
        if nets:
            dW1[i, 0] = g1 * (th * z10 - l1 * W1[i, 0])
            dW1[i, 1] = g1 * (th * z11 - l1 * W1[i, 1])
            for k in range(n):
                dW2[i, k] = g2 * (th * z2[k] - l2 * W2[i, k])
        else:
            dW1[i, 0] = 0.0
            dW1[i, 1] = 0.0
            for k in range(n):
                dW2[i, k] = 0.0
    # dq_bar/dt: option A (exact) or B (command filter)
    if filt:
        alpha = x[2 * d + (2 + n) * L : 2 * d + (2 + n) * L + n]
        dalpha = dx[2 * d + (2 + n) * L : 2 * d + (2 + n) * L + n]
        tf = cp[CP_TAU_F]
        for k in range(n):
            qbd[k] = (qbar[k] - alpha[k]) / tf
            dalpha[k] = qbd[k]
    else:
        Jd = _jdot(pn, qd, ws)
        vd0 = -k1 * e0 + ref[2, 0]
        vd1 = -k1 * e1 + ref[2, 1]
        if nets:
            for i in range(L):
                vd0 -= dW1[i, 0] * theta[i] + W1[i, 0] * thetad[i]
                vd1 -= dW1[i, 1] * theta[i] + W1[i, 1] * thetad[i]
        # Adot w = Jd J^T w + J Jd^T w
        jt0 = 0.0
        jt1 = 0.0
        for k in range(n):
            jtw = J0[0, k] * w0 + J0[1, k] * w1
            jdtw = Jd[0, k] * w0 + Jd[1, k] * w1
            jt0 += Jd[0, k] * jtw + J0[0, k] * jdtw
            jt1 += Jd[1, k] * jtw + J0[1, k] * jdtw
        r0 = vd0 - jt0
        r1 = vd1 - jt1
        y0 = i00 * r0 + i01 * r1
        y1 = i01 * r0 + i11 * r1
        for k in range(n):
            qbd[k] = Jd[0, k] * w0 + Jd[1, k] * w1 + J0[0, k] * y0 + J0[1, k] * y1
    # control law (16): tau = c0 + M0 (-k2 z2 - J0^T z1 - rho1 J0^T s_hat - W2^T theta + dqbar)
    u = ws[25]
    for k in range(n):
        f2k = 0.0
        if nets:
            for i in range(L):
                f2k += W2[i, k] * theta[i]
        u[k] = (
            -k2 * z2[k]
            - (J0[0, k] * z10 + J0[1, k] * z11)
            - rho1 * (J0[0, k] * s0 + J0[1, k] * s1)
            - f2k
            + qbd[k]
        )
    for j in range(n):
        s = c0[j]
        for k in range(n):
            s += M0[j, k] * u[k]
        tau[j] = s
    return f10, f11, s0, s1


@njit(**_OPTS)
def _baseline_law(cp, n, q, qd, ref, ws, pn):  # type: ignore[no-untyped-def]
    """Task-space PD through J0^T, or nominal computed torque; fills ws[20] with tau."""
    J0, M0, c0, xe, xdot, tau = ws[2], ws[3], ws[4], ws[13], ws[14], ws[20]
    kp, kd = cp[CP_KP], cp[CP_KD]
    z10 = xe[0] - ref[0, 0]
    z11 = xe[1] - ref[0, 1]
    e0 = xdot[0] - ref[1, 0]
    e1 = xdot[1] - ref[1, 1]
    if cp[CP_KIND] == 1.0:
        for k in range(n):
            tau[k] = -J0[0, k] * (kp * z10 + kd * e0) - J0[1, k] * (kp * z11 + kd * e1)
        return
    Jd = _jdot(pn, qd, ws)
    a0 = ref[2, 0] - kd * e0 - kp * z10
    a1 = ref[2, 1] - kd * e1 - kp * z11
    for k in range(n):
        a0 -= Jd[0, k] * qd[3 + k]
        a1 -= Jd[1, k] * qd[3 + k]
    i00, i01, i11, _ = _inverse_gram(J0)
    w0 = i00 * a0 + i01 * a1
    w1 = i01 * a0 + i11 * a1
    acc = ws[19]
    for k in range(n):
        acc[k] = J0[0, k] * w0 + J0[1, k] * w1
    for j in range(n):
        s = c0[j]
        for k in range(n):
            s += M0[j, k] * acc[k]
        tau[j] = s


@njit(**_OPTS)
def rhs(pt, pn, cp, ip, so, ref, taud, eff, bias, t, x, dx, ws, L, lo, log, want_log):  # type: ignore[no-untyped-def]
    """Augmented-state derivative; returns |det J_G0| (sqrt det J0 J0^T for n > 2)."""
    n = n_of(pt)
    d = 3 + n
    q = x[:d]
    qd = x[d : 2 * d]
    qdm = qd[3:]
    J0, M0, c0 = ws[2], ws[3], ws[4]
    xe, xdot = ws[13], ws[14]
    _end_effector_motion(pt, q, qd, ws[0], xe, xdot)
    reduced_into(pn, q, qdm, J0, M0, c0, ws[5], ws[1])
    manip = _inverse_gram(J0)[3]
    kind = cp[CP_KIND]
    f10 = f11 = s0 = s1 = 0.0
    if kind == 0.0:
        f10, f11, s0, s1 = _cnn_law(cp, ip, n, L, q, qd, x, ref, dx, ws, pn)
    else:
        _baseline_law(cp, n, q, qd, ref, ws, pn)
    tau, taum, taua, qdd = ws[20], ws[21], ws[22], ws[23]
    lim = so[SO_TAU_LIMIT]
    for k in range(n):
        if abs(tau[k]) > lim:
            ws[24][0] = 1.0
            tau[k] = lim if tau[k] > 0 else -lim
        taum[k] = eff[k] * tau[k] + bias[k]
        taua[k] = taum[k] + taud[k]
    forward_dynamics_into(pt, q, qd, taua, qdd, ws[0])
    for i in range(d):
        dx[i] = qd[i]
        dx[d + i] = qdd[i]
    if want_log:
        _log_row(n, d, L, t, x, ref, taud, ws, lo, log, f10, f11, s0, s1, manip, kind == 0.0)
    return manip


@njit(**_OPTS)
def _log_row(n, d, L, t, x, ref, taud, ws, lo, log, f10, f11, s0, s1, manip, cnn):  # type: ignore[no-untyped-def]
    """Write one row of the decimated log (groups ``LOG_GROUPS`` at offsets ``lo``)."""
    J0, M0, c0, xe, xdot = ws[2], ws[3], ws[4], ws[13], ws[14]
    tau, taum, qdd, ML, tmp = ws[20], ws[21], ws[23], ws[15], ws[25]
    log[lo[G_T]] = t
    for i in range(d):
        log[lo[G_Q] + i] = x[i]
        log[lo[G_QD] + i] = x[d + i]
        log[lo[G_QDD] + i] = qdd[i]
    for a in range(2):
        log[lo[G_X] + a] = xe[a]
        log[lo[G_XDOT] + a] = xdot[a]
        log[lo[G_XD] + a] = ref[0, a]
        log[lo[G_XD1] + a] = ref[1, a]
        log[lo[G_Z1] + a] = xe[a] - ref[0, a]
        f1 = xdot[a]
        for k in range(n):
            f1 -= J0[a, k] * x[d + 3 + k]
        log[lo[G_F1] + a] = f1
    log[lo[G_F1H]] = f10
    log[lo[G_F1H] + 1] = f11
    log[lo[G_SHAT]] = s0
    log[lo[G_SHAT] + 1] = s1
    # f2 = qdd_m - M0^-1 (tau_m + tau_d - c0)
    for k in range(n):
        tmp[k] = taum[k] + taud[k] - c0[k]
    cholesky(M0, ML, n)
    cholesky_solve(ML, tmp, n)
    for k in range(n):
        log[lo[G_TAU] + k] = tau[k]
        log[lo[G_TAUM] + k] = taum[k]
        log[lo[G_TAUD] + k] = taud[k]
        log[lo[G_F2] + k] = qdd[3 + k] - tmp[k]
        log[lo[G_Z2] + k] = ws[18][k] if cnn else 0.0
        log[lo[G_QBAR] + k] = ws[17][k] if cnn else 0.0
        log[lo[G_QBARD] + k] = ws[19][k] if cnn else 0.0
    log[lo[G_MANIP]] = manip
    w1 = 0.0
    w2 = 0.0
    o1 = 2 * d
    o2 = 2 * d + 2 * L
    for i in range(2 * L):
        w1 += x[o1 + i] * x[o1 + i]
    for i in range(n * L):
        w2 += x[o2 + i] * x[o2 + i]
    log[lo[G_W1F]] = np.sqrt(w1)
    log[lo[G_W2F]] = np.sqrt(w2)
    theta = ws[11]
    f2h_off = lo[G_F2H]
    for k in range(n):
        s = 0.0
        if cnn:
            for i in range(L):
                s += x[o2 + i * n + k] * theta[i]
        log[f2h_off + k] = s
    if lo[G_THETA] >= 0 and cnn:
        for i in range(L):
            log[lo[G_THETA] + i] = theta[i]
    if lo[G_W1] >= 0:
        for i in range(2 * L):
            log[lo[G_W1] + i] = x[o1 + i]
        for i in range(n * L):
            log[lo[G_W2] + i] = x[o2 + i]


@njit(**_OPTS)
def run(pt, pn, cp, ip, so, REF, TAUD, EFF, BIAS, x0, n_steps, log_every, L, p_inputs, lo, LOG):  # type: ignore[no-untyped-def]
    """Integrate the closed loop with RK4; returns (status, rows logged, steps done)."""
    n = n_of(pt)
    d = 3 + n
    N = x0.shape[0]
    dt = so[SO_DT]
    ws = cl_workspace(n, L, p_inputs)
    x = x0.copy()
    xs = np.empty(N)
    k1 = np.empty(N)
    k2 = np.empty(N)
    k3 = np.empty(N)
    k4 = np.empty(N)
    dummy = LOG[0]
    n_log = 0
    status = ST_OK
    k = 0
    for k in range(n_steps + 1):
        t = k * dt
        j = 2 * k
        want = k % log_every == 0
        row = LOG[n_log] if want else dummy
        m = rhs(
            pt, pn, cp, ip, so, REF[j], TAUD[j], EFF[j], BIAS[j], t, x, k1, ws, L, lo, row, want
        )
        if want:
            n_log += 1
        if not (m >= so[SO_SING]):
            status = ST_SING if m == m else ST_NAN
            break
        if ws[24][0] != 0.0 and so[SO_LIMIT_ABORT] != 0.0:
            status = ST_LIMIT
            break
        if k == n_steps:
            break
        h2 = 0.5 * dt
        for i in range(N):
            xs[i] = x[i] + h2 * k1[i]
        rhs(
            pt,
            pn,
            cp,
            ip,
            so,
            REF[j + 1],
            TAUD[j + 1],
            EFF[j + 1],
            BIAS[j + 1],
            t + h2,
            xs,
            k2,
            ws,
            L,
            lo,
            dummy,
            False,
        )
        for i in range(N):
            xs[i] = x[i] + h2 * k2[i]
        rhs(
            pt,
            pn,
            cp,
            ip,
            so,
            REF[j + 1],
            TAUD[j + 1],
            EFF[j + 1],
            BIAS[j + 1],
            t + h2,
            xs,
            k3,
            ws,
            L,
            lo,
            dummy,
            False,
        )
        for i in range(N):
            xs[i] = x[i] + dt * k3[i]
        rhs(
            pt,
            pn,
            cp,
            ip,
            so,
            REF[j + 2],
            TAUD[j + 2],
            EFF[j + 2],
            BIAS[j + 2],
            t + dt,
            xs,
            k4,
            ws,
            L,
            lo,
            dummy,
            False,
        )
        big = 0.0
        for i in range(N):
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            a = abs(x[i])
            if a > big or a != a:
                big = a
        if big != big:
            status = ST_NAN
            k += 1
            break
        z = 0.0
        xe = ws[13]
        for a in range(2):
            z += (xe[a] - REF[j + 2, 0, a]) ** 2
        if big > so[SO_DIV_STATE] or np.sqrt(z) > so[SO_DIV_Z1]:
            status = ST_DIV
            k += 1
            break
    return status, n_log, k, x
