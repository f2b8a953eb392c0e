"""Compiled closed loop: plant (true model) + controller (nominal model) under fixed-step RK4.

The right-hand side is evaluated at every Runge-Kutta stage. Time-only signals (the reference,
the disturbance, the actuator-fault tables) arrive tabulated on the stage grid
``t_j = j dt / 2``: stage 1 of step k reads row 2k, stages 2 and 3 row 2k+1, stage 4 row 2k+2,
so the tables are exact, not interpolated.

One right-hand side reads as its stages: measure the plant (true kinematics, x, xdot), the
nominal reduced model (J0, M0, c0), the control law, the actuators (limit, faults), the
plant's forward dynamics (reusing the measured kinematics) and, every ``log_every`` steps, the
log row.

Workspace
---------
``ws = (Kt, Mt, Kn, Mn, R, V)`` from :func:`cl_workspace`: the kinematic tables and matrix
stacks of the true plant and of the nominal model (layouts in
:mod:`spacerobot.planar._kernels`), the reduced-model stack ``R`` (``R_*`` slots of shape
(n, n): J0 (2, n), M0, its Cholesky factor, dJ0/dt (2, n)) and the vector table ``V`` (``V_*``
rows of width ``max(3 + n, L, p)``). Functions get these few arrays and pick rows and slots
themselves. :func:`run` works on borrowed views (``_kernels.borrowed``) of all its arrays, so
none of the views and argument passes of a right-hand side pays numba's atomic reference
counting (a third of the time before).

Glossary
--------
pt, pn     : packed true and nominal robot parameters.
cp, ip, so : packed controller gains, network input map, simulation options.
x          : augmented state ``[q, qd, vec(W1_hat) (L*2), vec(W2_hat) (L*n), alpha (n, filter)]``.
J0, M0, c0 : nominal J_G0, M0 = H*, c0 = c* (design notes section 1.9).

References
----------
Zhang et al. (2015), eqs. (8) to (18); design notes (``docs/design.md``) sections 2.4, 2.5 and 2.8.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from spacerobot.control.base import BA_K, BA_TYPE, TYPE_WHEELS
from spacerobot.control.chebyshev import basis_into, basis_rate_into
from spacerobot.planar import _base
from spacerobot.planar._inputs import channels_from_kin
from spacerobot.planar._kernels import (
    COS,
    MLC,
    PHI,
    PX,
    PY,
    SIN,
    angular_rates,
    borrowed,
    cholesky,
    cholesky_solve,
    forward_dynamics_from_kin,
    generalized_jacobian_rate,
    kinematics,
    n_of,
    points_into,
    reduced_from_kin,
    release,
    workspace,
)
from spacerobot.planar.layout import (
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
    CP_SIZE,
    CP_TAU_F,
    CP_XI1,
    CP_XI2,
    G_BC,
    G_BT,
    G_BW,
    G_F1,
    G_F1H,
    G_F2,
    G_F2H,
    G_MANIP,
    G_Q,
    G_QBAR,
    G_QBARD,
    G_QD,
    G_QDD,
    G_SHAT,
    G_T,
    G_TAU,
    G_TAUD,
    G_TAUM,
    G_THETA,
    G_W1,
    G_W1F,
    G_W2,
    G_W2F,
    G_WS,
    G_X,
    G_XD,
    G_XD1,
    G_XDOT,
    G_Z1,
    G_Z2,
    LOG_GROUPS,
)
from spacerobot.simulation._shared import (
    SO_DIV_STATE,
    SO_DIV_Z1,
    SO_DT,
    SO_LIMIT_ABORT,
    SO_SING,
    SO_TAU_LIMIT,
    ST_DIV,
    ST_LIMIT,
    ST_NAN,
    ST_OK,
    ST_SING,
)

# numba's type stubs know neither no_cpython_wrapper nor no_cfunc_wrapper, nor what an
# intrinsic returns: decorate through Any
_jit: Callable[..., Any] = njit
_OPTS = {
    "cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False,
    "no_cfunc_wrapper": True,
}  # fmt: skip
# helpers only called from compiled code: no Python or C entry points (they cost compile time)
_INNER = {**_OPTS, "no_cpython_wrapper": True, "no_cfunc_wrapper": True}

# slots of the reduced-model stack R, each (n, n)
R_J0, R_M0, R_ML, R_JD = range(4)
R_SLOTS = 4
# rows of the vector table V
(
    V_C0, V_XE, V_XDOT, V_QBAR, V_Z2, V_QBD, V_F2, V_U, V_TAU, V_TAUM, V_TAUA, V_QDD, V_TMP,
    V_QDB, V_NX, V_NXD, V_TH, V_THD, V_FLAG,
) = range(19)  # fmt: skip
V_ROWS = 19


@_jit(**_INNER)
def cl_workspace(n, L, p_inputs):  # type: ignore[no-untyped-def]
    """Scratch of one closed-loop right-hand side: ``(Kt, Mt, Kn, Mn, R, V)``.

    ``V[V_FLAG, 0]`` becomes 1 once a torque command met the limit and stays so.
    """
    Kt, Mt = workspace(n)
    Kn, Mn = workspace(n)
    V = np.zeros((V_ROWS, max(3 + n, L, p_inputs, 3)))
    return Kt, Mt, Kn, Mn, np.zeros((R_SLOTS, n, n)), V


# --------------------------------------------------------------------------- stages


@_jit(inline="always", **_INNER)
def _measure(p, q, qd, K, V):  # type: ignore[no-untyped-def]
    """True-plant kinematics and rates into K; measured x and xdot = J qd into V."""
    n = n_of(p)
    px, py = K[PX], K[PY]
    x, xdot = V[V_XE], V[V_XDOT]
    kinematics(p, q, K)
    angular_rates(p, qd, K)
    x[0] = px[n + 1]
    x[1] = py[n + 1]
    xdot[0] = qd[0]
    xdot[1] = qd[1]
    for k in range(n + 1):  # column 2 + k of the Jacobian is S (x - pivot k)
        xdot[0] -= qd[2 + k] * (x[1] - py[k])
        xdot[1] += qd[2 + k] * (x[0] - px[k])


@_jit(inline="always", **_INNER)
def _nominal_model(pt, pn, q, qd_m, Kt, Kn, Mn, R, V, free):  # type: ignore[no-untyped-def]
    """J0, M0 into R and c0 into V: the nominal reduced model at q (design notes section 1.9); ``free``: the
    held base's mask (``cp[CP_SIZE:]``, empty free-floating; see ``reduced_from_kin``).

    The absolute angles depend on q and the mount angle only: when the nominal and true mount
    angles agree, their cosines and sines are copied from the plant's table Kt.
    """
    if pn[1] == pt[1]:
        for r in (PHI, COS, SIN):
            for i in range(n_of(pn) + 1):
                Kn[r, i] = Kt[r, i]
        points_into(pn, q, Kn)
    else:
        kinematics(pn, q, Kn)
    reduced_from_kin(pn, qd_m, Kn, Mn, R[R_J0], R[R_M0], V[V_C0], V[V_QDB], free)


@_jit(**_INNER)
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


@_jit(**_INNER)
def _actuate(so, eff, bias, taud, V):  # type: ignore[no-untyped-def]
    """Saturate the command at the limit (raising the flag), then the actuator faults and the
    disturbance: tau_m = eta tau + b, applied tau_m + tau_d."""
    tau, taum, taua = V[V_TAU], V[V_TAUM], V[V_TAUA]
    lim = so[SO_TAU_LIMIT]
    for k in range(eff.shape[0]):
        if abs(tau[k]) > lim:
            V[V_FLAG, 0] = 1.0
            tau[k] = lim if tau[k] > 0 else -lim
        taum[k] = eff[k] * tau[k] + bias[k]
        taua[k] = taum[k] + taud[k]


# --------------------------------------------------------------------------- CNN L2 law


@_jit(**_INNER)
def _virtual_command(cp, L, x, ref, R, V, i00, i01, i11):  # type: ignore[no-untyped-def]
    """f1_hat = W1^T Theta, the virtual command qbar = J0^T A^-1 v (into V), z2 = qdot_m - qbar
    (into V) and s_hat = J0 qdot_m - v (eqs. (11) to (16)).

    Returns ``(z1, f1_hat, w, s_hat)`` as four scalar pairs, with w = A^-1 v.
    """
    J0 = R[R_J0]
    xe, theta, qbar, z2 = V[V_XE], V[V_TH], V[V_QBAR], V[V_Z2]
    n = J0.shape[1]
    d = 3 + n
    k1 = cp[CP_K1]
    z10 = xe[0] - ref[0, 0]
    z11 = xe[1] - ref[0, 1]
    f10 = 0.0
    f11 = 0.0
    if cp[CP_NETWORKS] != 0.0:
        o1 = 2 * d  # W1_hat[i, a] = x[o1 + 2 i + a]
        for i in range(L):
            f10 += x[o1 + 2 * i] * theta[i]
            f11 += x[o1 + 2 * i + 1] * theta[i]
    v0 = -k1 * z10 + ref[1, 0] - f10
    v1 = -k1 * z11 + ref[1, 1] - f11
    w0 = i00 * v0 + i01 * v1
    w1 = i01 * v0 + i11 * v1
    for k in range(n):
        qbar[k] = J0[0, k] * w0 + J0[1, k] * w1
        z2[k] = x[d + 3 + k] - qbar[k]
    s0 = -v0
    s1 = -v1
    for k in range(n):
        s0 += J0[0, k] * x[d + 3 + k]
        s1 += J0[1, k] * x[d + 3 + k]
    return z10, z11, f10, f11, w0, w1, s0, s1


@_jit(**_INNER)
def _adaptation(cp, n, L, x, dx, V, z10, z11, vd0, vd1):  # type: ignore[no-untyped-def]
    """Adaptive laws (17), (18) into dx and f2_hat = W2^T Theta into V.

    Returns ``vd - d(W1^T Theta)/dt``, the rate of v without the J0 terms (for option A),
    given ``vd = -k1 z1dot + xddot_d``.
    """
    theta, thetad, z2, f2 = V[V_TH], V[V_THD], V[V_Z2], V[V_F2]
    d = 3 + n
    o1 = 2 * d  # W1_hat[i, a] = x[o1 + 2 i + a]
    o2 = o1 + 2 * L  # W2_hat[i, k] = x[o2 + n i + k]
    nz2 = 0.0
    for k in range(n):
        nz2 += z2[k] * z2[k]
        f2[k] = 0.0
    if cp[CP_NETWORKS] == 0.0:
        for i in range(o1, o2 + n * L):
            dx[i] = 0.0
        return vd0, vd1
    g1 = 1.0 / cp[CP_XI1]
    g2 = 1.0 / cp[CP_XI2]
    l1 = cp[CP_ETA1] * (z10 * z10 + z11 * z11)
    l2 = cp[CP_ETA2] * nz2
    for i in range(L):
        th = theta[i]
        dw0 = g1 * (th * z10 - l1 * x[o1 + 2 * i])
        dw1 = g1 * (th * z11 - l1 * x[o1 + 2 * i + 1])
        dx[o1 + 2 * i] = dw0
        dx[o1 + 2 * i + 1] = dw1
        vd0 -= dw0 * th + x[o1 + 2 * i] * thetad[i]
        vd1 -= dw1 * th + x[o1 + 2 * i + 1] * thetad[i]
        for k in range(n):
            w2 = x[o2 + n * i + k]
            dx[o2 + n * i + k] = g2 * (th * z2[k] - l2 * w2)
            f2[k] += w2 * th
    return vd0, vd1


@_jit(**_INNER)
def _qbar_rate_exact(R, V, w0, w1, vd0, vd1, i00, i01, i11):  # type: ignore[no-untyped-def]
    """Option A: dqbar/dt = Jd^T w + J0^T A^-1 (vd - Adot w), Adot w = Jd J0^T w + J0 Jd^T w."""
    J0, Jd = R[R_J0], R[R_JD]
    qbd = V[V_QBD]
    n = J0.shape[1]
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


@_jit(**_INNER)
def _qbar_rate_filter(cp, n, L, x, dx, V):  # type: ignore[no-untyped-def]
    """Option B: the command filter tau_f dalpha/dt = qbar - alpha, dqbar/dt ~ dalpha/dt."""
    qbar, qbd = V[V_QBAR], V[V_QBD]
    o = 2 * (3 + n) + (2 + n) * L  # alpha = x[o : o + n]
    tf = cp[CP_TAU_F]
    for k in range(n):
        qbd[k] = (qbar[k] - x[o + k]) / tf
        dx[o + k] = qbd[k]


@_jit(**_INNER)
def _cnn_torque(cp, R, V, z10, z11, s0, s1):  # type: ignore[no-untyped-def]
    """Control law (16): tau = c0 + M0 (-k2 z2 - J0^T z1 - rho1 J0^T s_hat - f2_hat + dqbar)."""
    J0, M0 = R[R_J0], R[R_M0]
    c0, z2, qbd, f2, u, tau = V[V_C0], V[V_Z2], V[V_QBD], V[V_F2], V[V_U], V[V_TAU]
    n = J0.shape[1]
    k2, rho1 = cp[CP_K2], cp[CP_RHO1]
    for k in range(n):
        u[k] = (
            -k2 * z2[k]
            - (J0[0, k] * z10 + J0[1, k] * z11)
            - rho1 * (J0[0, k] * s0 + J0[1, k] * s1)
            - f2[k]
            + qbd[k]
        )
    for j in range(n):
        s = c0[j]
        for k in range(n):
            s += M0[j, k] * u[k]
        tau[j] = s


@_jit(inline="always", **_INNER)
def _cnn_law(cp, ip, L, pn, x, ref, dx, ws, i00, i01, i11):  # type: ignore[no-untyped-def]
    """The corrected control law (16) with adaptive laws (17), (18); tau into V.

    Returns (f1_hat, s_hat) as 2-tuples for the log; qbar, z2 and dqbar/dt are left in V.
    """
    Kt, Kn, Mn, R, V = ws[0], ws[2], ws[3], ws[4], ws[5]
    n = R.shape[1]
    d = 3 + n
    q = x[:d]
    qd = x[d : 2 * d]
    order = int(cp[CP_ORDER])
    X, Xd = V[V_NX, : (L - 1) // order], V[V_NXD, : (L - 1) // order]  # p = (L - 1) / N inputs
    channels_from_kin(ip, n, q, qd, Kt, V[V_XE], V[V_XDOT], ref, X, Xd)
    if cp[CP_FILTER] != 0.0:
        basis_into(X, order, V[V_TH])
    else:
        basis_rate_into(X, Xd, order, V[V_TH], V[V_THD])
    z10, z11, f10, f11, w0, w1, s0, s1 = _virtual_command(cp, L, x, ref, R, V, i00, i01, i11)
    xdot = V[V_XDOT]
    k1 = cp[CP_K1]
    vd0 = -k1 * (xdot[0] - ref[1, 0]) + ref[2, 0]
    vd1 = -k1 * (xdot[1] - ref[1, 1]) + ref[2, 1]
    vd0, vd1 = _adaptation(cp, n, L, x, dx, V, z10, z11, vd0, vd1)
    if cp[CP_FILTER] != 0.0:
        _qbar_rate_filter(cp, n, L, x, dx, V)
    else:
        generalized_jacobian_rate(pn, qd, Kn, Mn, R[R_JD], cp[CP_SIZE:])
        _qbar_rate_exact(R, V, w0, w1, vd0, vd1, i00, i01, i11)
    _cnn_torque(cp, R, V, z10, z11, s0, s1)
    return f10, f11, s0, s1


# --------------------------------------------------------------------------- baselines


@_jit(**_INNER)
def _baseline_law(cp, pn, qd, ref, ws, i00, i01, i11):  # type: ignore[no-untyped-def]
    """Task-space PD through J0^T, or nominal computed torque; tau into V."""
    Kn, Mn, R, V = ws[2], ws[3], ws[4], ws[5]
    J0, M0, Jd = R[R_J0], R[R_M0], R[R_JD]
    c0, xe, xdot, tau, acc = V[V_C0], V[V_XE], V[V_XDOT], V[V_TAU], V[V_QBD]
    n = J0.shape[1]
    kp, kd = cp[CP_KP], cp[CP_KD]
    z10 = xe[0] - ref[0, 0]
    z11 = xe[1] - ref[0, 1]
    e0 = xdot[0] - ref[1, 0]
    e1 = xdot[1] - ref[1, 1]
    if cp[CP_KIND] == 1.0:
        for k in range(n):
            tau[k] = -J0[0, k] * (kp * z10 + kd * e0) - J0[1, k] * (kp * z11 + kd * e1)
        return
    generalized_jacobian_rate(pn, qd, Kn, Mn, Jd, cp[CP_SIZE:])
    a0 = ref[2, 0] - kd * e0 - kp * z10
    a1 = ref[2, 1] - kd * e1 - kp * z11
    for k in range(n):
        a0 -= Jd[0, k] * qd[3 + k]
        a1 -= Jd[1, k] * qd[3 + k]
    w0 = i00 * a0 + i01 * a1
    w1 = i01 * a0 + i11 * a1
    for k in range(n):
        acc[k] = J0[0, k] * w0 + J0[1, k] * w1
    for j in range(n):
        s = c0[j]
        for k in range(n):
            s += M0[j, k] * acc[k]
        tau[j] = s


# --------------------------------------------------------------------------- right-hand side


@_jit(inline="always", **_INNER)
def law_at(pt, pn, cp, ip, ref, x, dx, ws, L):  # type: ignore[no-untyped-def]
    """The controller at the augmented state x: the measurement (tool x, xdot through the
    kinematics of ``pt``), the nominal reduced model, the law; the command tau into V, the
    controller states' rates into dx. Returns ``(|det J_G0|, f1_hat, s_hat)`` (the last two
    as scalar pairs, zero for the baselines).
    """
    Kt, Kn, Mn, R, V = ws[0], ws[2], ws[3], ws[4], ws[5]
    n = n_of(pt)
    d = 3 + n
    q = x[:d]
    qd = x[d : 2 * d]
    _measure(pt, q, qd, Kt, V)
    _nominal_model(pt, pn, q, qd[3:], Kt, Kn, Mn, R, V, cp[CP_SIZE:])
    i00, i01, i11, manip = _inverse_gram(R[R_J0])
    f10 = f11 = s0 = s1 = 0.0
    if cp[CP_KIND] == 0.0:
        f10, f11, s0, s1 = _cnn_law(cp, ip, L, pn, x, ref, dx, ws, i00, i01, i11)
    else:
        _baseline_law(cp, pn, qd, ref, ws, i00, i01, i11)
    return manip, f10, f11, s0, s1


@_jit(inline="always", **_OPTS)
def rhs(pt, pn, cp, ip, so, ba, ref, taud, eff, bias, t, x, dx, ws, L, lo, log, want_log):  # type: ignore[no-untyped-def]
    """Augmented-state derivative; returns |det J_G0| (sqrt det J0 J0^T for n > 2).

    ``ws`` is :func:`cl_workspace`'s; ``log`` the row written when ``want_log``.
    """
    Kt, Mt, R, V = ws[0], ws[1], ws[4], ws[5]
    n = n_of(pt)
    d = 3 + n
    qd = x[d : 2 * d]
    manip, f10, f11, s0, s1 = law_at(pt, pn, cp, ip, ref, x, dx, ws, L)
    cnn = cp[CP_KIND] == 0.0
    _actuate(so, eff, bias, taud, V)
    qdd = V[V_QDD]
    forward_dynamics_from_kin(pt, qd, V[V_TAUA], qdd, Kt, Mt)  # Kt holds the kinematics of q
    if ba is not None:  # (None: the free-floating base; numba prunes the branch)
        w, cmd = based_rates(ba, x, dx, V[V_TAU][:n], qdd, Mt)
        if want_log:
            log_base(log, lo, x, w, cmd, base_states(ba))
    for i in range(d):
        dx[i] = qd[i]
        dx[d + i] = qdd[i]
    if want_log:
        _log_row(n, L, t, x, ref, taud, R, V, lo, log, f10, f11, s0, s1, manip, cnn)
    return manip


@_jit(**_INNER)
def base_states(ba):  # type: ignore[no-untyped-def]
    """How many base states end the augmented state: 0 free-floating (``ba`` None), else the
    wheel speed (a wheel) and the two totals (:mod:`spacerobot.control.base`)."""
    if ba is None:
        return 0
    return (int(ba[BA_K]) if ba[BA_TYPE] == TYPE_WHEELS else 0) + 2


@_jit(**_INNER)
def based_rates(ba, x, dx, tau, qdd, Mt):  # type: ignore[no-untyped-def]
    """The base actuators on top of the free-floating accelerations qdd (its first 3 + n
    entries; Mt: the plant's stack, with the factor of H): the base controller's command for
    the arm's command tau (n,),
    limited; the base states' rates into the end of dx. Returns (base-frame wrench (3,),
    command)."""
    N = x.shape[0]
    nbs = base_states(ba)
    d = 3 + tau.shape[0]
    q, qd, xb = x[:d], x[d : 2 * d], x[N - nbs :]
    cmd = _base.commands(ba, q, qd, tau, xb)
    w = np.empty(3)
    _base.apply_base(ba, q, cmd, xb, qdd[:d], dx[N - nbs :], w, Mt[MLC])
    return w, cmd


@_jit(**_INNER)
def log_base(log, lo, x, w, cmd, nbs):  # type: ignore[no-untyped-def]
    """The base groups of a log row: the base-frame wrench, the actuators' command, the wheel
    speed and the totals (impulse, time saturated)."""
    N = x.shape[0]
    for i in range(3):
        log[lo[G_BW] + i] = w[i]
    for i in range(cmd.shape[0]):
        log[lo[G_BC] + i] = cmd[i]
    for i in range(nbs - 2):
        log[lo[G_WS] + i] = x[N - nbs + i]
    log[lo[G_BT]] = x[N - 2]
    log[lo[G_BT] + 1] = x[N - 1]


@_jit(**_INNER)
def _log_row(n, L, t, x, ref, taud, R, V, lo, log, f10, f11, s0, s1, manip, cnn):  # type: ignore[no-untyped-def]
    """Write one row of the decimated log (groups ``LOG_GROUPS`` at offsets ``lo``)."""
    d = 3 + n
    J0, M0, ML = R[R_J0], R[R_M0], R[R_ML]
    c0, xe, xdot, tau, taum, qdd, tmp = (
        V[V_C0], V[V_XE], V[V_XDOT], V[V_TAU], V[V_TAUM], V[V_QDD], V[V_TMP]
    )  # fmt: skip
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
        log[lo[G_Z2] + k] = V[V_Z2, k] if cnn else 0.0
        log[lo[G_QBAR] + k] = V[V_QBAR, k] if cnn else 0.0
        log[lo[G_QBARD] + k] = V[V_QBD, k] if cnn else 0.0
    log[lo[G_MANIP]] = manip
    _log_network(n, L, x, V[V_TH], lo, log, cnn)


@_jit(**_INNER)
def _log_network(n, L, x, theta, lo, log, cnn):  # type: ignore[no-untyped-def]
    """The weight norms, f2_hat = W2^T Theta, and (if asked for) Theta and the weights."""
    o1 = 2 * (3 + n)
    o2 = o1 + 2 * L
    w1 = 0.0
    w2 = 0.0
    for i in range(2 * L):
        w1 += x[o1 + i] * x[o1 + i]
    for i in range(n * L):
        w2 += x[o2 + i] * x[o2 + i]
    log[lo[G_W1F]] = np.sqrt(w1)
    log[lo[G_W2F]] = np.sqrt(w2)
    for k in range(n):
        s = 0.0
        if cnn:
            for i in range(L):
                s += x[o2 + i * n + k] * theta[i]
        log[lo[G_F2H] + k] = s
    if lo[G_THETA] >= 0 and cnn:
        for i in range(L):
            log[lo[G_THETA] + i] = theta[i]
    if lo[G_W1] >= 0:
        for i in range(2 * L):
            log[lo[G_W1] + i] = x[o1 + i]
        for i in range(n * L):
            log[lo[G_W2] + i] = x[o2 + i]


@_jit(**_OPTS)
def rhs_at(pt, pn, cp, ip, so, ref, taud, eff, bias, t, x, L, p_inputs):  # type: ignore[no-untyped-def]
    """:func:`rhs` at one state with a fresh workspace, from Python: ``(dx, |det J_G0|)``.

    For tests and benchmarks (compiled on first use); ``ref`` (4, 2), ``taud``, ``eff`` and
    ``bias`` (n,) are one row of the tables of :func:`run`.
    """
    ws = cl_workspace(n_of(pt), L, p_inputs)
    dx = np.zeros(x.shape[0])
    no_log = np.full(len(LOG_GROUPS), -1, dtype=np.int64)
    manip = rhs(pt, pn, cp, ip, so, None, ref, taud, eff, bias, t, x, dx, ws, L, no_log, dx, False)
    return dx, manip


# --------------------------------------------------------------------------- integration


@_jit(**_INNER)
def _first_stage_status(m, so, V, k, n_steps):  # type: ignore[no-untyped-def]
    """After the first stage of step k: a stop status, ST_OK to stop at the end, or -1."""
    if not (m >= so[SO_SING]):
        return ST_SING if m == m else ST_NAN
    if V[V_FLAG, 0] != 0.0 and so[SO_LIMIT_ABORT] != 0.0:
        return ST_LIMIT
    if k == n_steps:
        return ST_OK
    return -1


@_jit(**_INNER)
def _advance(x, dt, KS):  # type: ignore[no-untyped-def]
    """x += dt/6 (k1 + 2 k2 + 2 k3 + k4); returns max |x_i| (NaN if any entry is NaN)."""
    big = 0.0
    for i in range(x.shape[0]):
        x[i] += dt / 6.0 * (KS[0, i] + 2.0 * KS[1, i] + 2.0 * KS[2, i] + KS[3, i])
        a = abs(x[i])
        if a > big or a != a:
            big = a
    return big


@_jit(**_OPTS)
def run(pt, pn, cp, ip, so, ba, REF, TAUD, EFF, BIAS, x0, n_steps, log_every, L, p_inputs, lo, LOG):  # type: ignore[no-untyped-def]
    """Integrate the closed loop with RK4; returns (status, rows logged, steps done, x).

    The loop works on :func:`~spacerobot.planar._kernels.borrowed` views (no reference
    counting) of the arguments, which the caller holds, and of the local arrays, which
    ``release`` keeps alive to the end. The four stages of a step go through one call site of
    :func:`rhs`, so its code is emitted once: stage s evaluates at ``x + a_s k_{s-1}`` into
    row s of KS.
    """
    n = n_of(pt)
    N = x0.shape[0]
    dt = so[SO_DT]
    x = x0.copy()
    owners = (cl_workspace(n, L, p_inputs), np.empty((5, N)))
    ws, KS, xb = borrowed((owners[0], owners[1], x))
    xs = KS[4]  # rows 0..3 of KS: the stage derivatives k1..k4; row 4: a stage state
    pt, pn, cp, ip, so, REF, TAUD, EFF, BIAS, lo, LOG = borrowed(
        (pt, pn, cp, ip, so, REF, TAUD, EFF, BIAS, lo, LOG)
    )
    V = ws[5]
    dummy = LOG[0]
    n_log = 0
    status = ST_OK
    k = 0
    for k in range(n_steps + 1):
        stop = -1
        for stage in range(4):
            a = 0.0 if stage == 0 else (dt if stage == 3 else 0.5 * dt)  # time offset
            j = 2 * k + (0 if stage == 0 else (2 if stage == 3 else 1))  # table row
            want = stage == 0 and k % log_every == 0
            if stage > 0:
                for i in range(N):
                    xs[i] = xb[i] + a * KS[stage - 1, i]
            m = rhs(
                pt, pn, cp, ip, so, ba, REF[j], TAUD[j], EFF[j], BIAS[j], k * dt + a,
                xb if stage == 0 else xs, KS[stage], ws, L, lo, LOG[n_log] if want else dummy,
                want,
            )  # fmt: skip
            if stage == 0:
                n_log += 1 if want else 0
                stop = _first_stage_status(m, so, V, k, n_steps)
                if stop >= 0:
                    break
        if stop >= 0:
            status = stop
            break
        big = _advance(xb, dt, KS)
        if big != big:
            status = ST_NAN
            k += 1
            break
        z = 0.0
        xe = V[V_XE]  # from the last stage
        for c in range(2):
            z += (xe[c] - REF[2 * k + 2, 0, c]) ** 2
        if big > so[SO_DIV_STATE] or np.sqrt(z) > so[SO_DIV_Z1]:
            status = ST_DIV
            k += 1
            break
    release(owners)
    return status, n_log, k, x


@_jit(**_OPTS)
def nominal_at(pt, pn, cp, x, p_inputs):  # type: ignore[no-untyped-def]
    """The controller's nominal model at the augmented state x, from Python: ``(J0 (2, n), M0
    (n, n), c0 (n,))``, of the arm on the held base where ``cp`` ends with the free base
    coordinates (for tests and users' checks; compiled on first use)."""
    n = n_of(pt)
    d = 3 + n
    ws = cl_workspace(n, 0, p_inputs)
    Kt, Kn, Mn, R, V = ws[0], ws[2], ws[3], ws[4], ws[5]
    q = x[:d]
    qd = x[d : 2 * d]
    _measure(pt, q, qd, Kt, V)
    _nominal_model(pt, pn, q, qd[3:], Kt, Kn, Mn, R, V, cp[CP_SIZE:])
    return R[R_J0][:2].copy(), R[R_M0].copy(), V[V_C0][:n].copy()
