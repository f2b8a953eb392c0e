"""Compiled spatial closed loop: the true free-floating tree under a nominal-model controller.

One right-hand side :func:`rhs` evaluates, at every Runge-Kutta stage, the measurement (true
kinematics), the nominal reduced model (J*, H*, c*), the control law and the plant (true
articulated-body dynamics). :func:`run` integrates it with fixed-step RK4 and renormalises the
base quaternion after every step. Time-only signals (the reference, the disturbance and the
actuator-fault tables) arrive tabulated on the stage grid ``t_j = j dt / 2`` (stage 1 of step k
reads row 2k, stages 2 and 3 row 2k+1, stage 4 row 2k+2), so they are exact.

Packed inputs (built by :mod:`spacerobot.spatial.engine`; layouts in
:mod:`spacerobot.spatial.layout`):

* ``pt``, ``pn``: ``(tree, geom, frames, coupling)`` of the true and the nominal robot
  (:attr:`SpatialRobot.packed` and :attr:`SpatialRobot.coupling`, the table of joints that
  follow others: empty for most robots; with followers, q and v are the robot's coordinates
  and the kernels project the tree's quantities on them, see :mod:`spacerobot.spatial._kernels`).
* ``tk``: the task, offsets ``TK_*``: frame row, task dimension m (3: position, 6: position and
  attitude), the desired tool attitude R_d (9, row-major), then the task-joint mask (n) and the
  home configuration q_home (n).
* ``cp``: controller gains, offsets ``CP_*``.
* ``ip``: network input scaling, offsets ``IP_*``.
* ``so``: simulation options, offsets ``SO_*``.
* ``x``: the augmented state ``[q (7+n), v (6+n), vec(W1) (L m), vec(W2) (L n), alpha (n)]``,
  ``alpha`` only with the command filter.

Glossary
--------
J0, M0, c0 : nominal task Jacobian (m, n) (rows of J* times the task-joint mask, the attitude
             rows mapped by E R^T), H* (n, n) and c* (n,) at the zero-momentum base velocity.
A          : J0 J0^T (m, m);  J0^+ = J0^T A^-1;  N = I - J0^+ J0, the null-space projector.
e_R        : vee(R_d^T R - R^T R_d) / 2, the attitude error;  E = (tr(R^T R_d) I - R^T R_d) / 2,
             so that de_R/dt = E R^T omega (omega in world axes).
sigma_min  : smallest singular value of J0 (the singularity measure).

References
----------
Zhang et al. (2015), eqs. (8) to (18); design notes (``docs/design.md``) sections 2.4, 2.5 and 2.8; Lee,
Leok & McClamroch (2010) for e_R and E.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from spacerobot.control.base import BA_K, BA_TYPE, TYPE_WHEELS
from spacerobot.control.chebyshev import basis_into, basis_rate_into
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
from spacerobot.spatial import _base
from spacerobot.spatial import _kernels as _k
from spacerobot.spatial.layout import (
    CP_ETA1,
    CP_ETA2,
    CP_FD_STEP,
    CP_FILTER,
    CP_K1,
    CP_K2,
    CP_K_NULL,
    CP_KD,
    CP_KIND,
    CP_KP,
    CP_NETWORKS,
    CP_NULL_KD,
    CP_NULL_KP,
    CP_ORDER,
    CP_RHO1,
    CP_TAU_F,
    CP_XI1,
    CP_XI2,
    G_ATT,
    G_BC,
    G_BT,
    G_BW,
    G_F1,
    G_F1H,
    G_F2H,
    G_Q,
    G_QBAR,
    G_QBARD,
    G_SHAT,
    G_SIG,
    G_T,
    G_TAU,
    G_TAUD,
    G_TAUM,
    G_V,
    G_W1F,
    G_W2F,
    G_WS,
    G_X,
    G_XD,
    G_XD1,
    G_XDOT,
    G_Z1,
    G_Z2,
    IP_C,
    IP_R,
    IP_V,
    IP_Z1,
    KIND_CNN,
    KIND_PD,
    TK_DIM,
    TK_FRAME,
    TK_MASK,
    TK_RD,
)

_OPTS: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False}


# --------------------------------------------------------------------------- small algebra


@njit(**_OPTS)
def _matvec(A, x):  # type: ignore[no-untyped-def]
    """A x for A (r, c)."""
    out = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[i] += A[i, j] * x[j]
    return out


@njit(**_OPTS)
def _matTvec(A, x):  # type: ignore[no-untyped-def]
    """A^T x for A (r, c)."""
    out = np.zeros(A.shape[1])
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[j] += A[i, j] * x[i]
    return out


@njit(**_OPTS)
def _gram(A, B):  # type: ignore[no-untyped-def]
    """A B^T for A, B (r, c)."""
    r = A.shape[0]
    out = np.zeros((r, r))
    for i in range(r):
        for j in range(r):
            for k in range(A.shape[1]):
                out[i, j] += A[i, k] * B[j, k]
    return out


@njit(**_OPTS)
def _spd_solve(A, b):  # type: ignore[no-untyped-def]
    """x with A x = b for a symmetric positive-definite A (m, m): Cholesky, no LAPACK."""
    m = A.shape[0]
    L = np.empty(m * m)
    for i in range(m):
        for j in range(m):
            L[m * i + j] = A[i, j]
    _k.cholesky_flat(L, 0, m)
    x = b.copy()
    _k.cholesky_solve_flat(L, 0, m, x, 0)
    return x


@njit(**_OPTS)
def sigma_min(J):  # type: ignore[no-untyped-def]
    """Smallest singular value of J (m, n), m <= n: sqrt of the least eigenvalue of J J^T."""
    lam = np.linalg.eigvalsh(_gram(J, J))
    return np.sqrt(max(lam[0], 0.0))


# --------------------------------------------------------------------------- kinematics


@njit(**_OPTS)
def attitude_map(R, Rd):  # type: ignore[no-untyped-def]
    """(e_R (3,), E R^T (3, 3)) of the tool attitude R and the desired attitude R_d."""
    e = np.empty(3)
    D = np.zeros((3, 3))  # R_d^T R
    for i in range(3):
        for j in range(3):
            for k in range(3):
                D[i, j] += Rd[3 * k + i] * R[k, j]
    e[0] = 0.5 * (D[2, 1] - D[1, 2])
    e[1] = 0.5 * (D[0, 2] - D[2, 0])
    e[2] = 0.5 * (D[1, 0] - D[0, 1])
    tr = D[0, 0] + D[1, 1] + D[2, 2]
    ERt = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            E_ik = 0.0
            for k in range(3):  # E = (tr I - D^T) / 2, then times R^T
                E_ik = 0.5 * ((tr if i == k else 0.0) - D[k, i])
                ERt[i, j] += E_ik * R[j, k]
    return e, ERt


@njit(**_OPTS)
def _generalized_jacobian(tree, geom, frames, f, q, ws, H, free):  # type: ignore[no-untyped-def]
    """(J* (6, n), tool placement (4, 4), X = H_b^-1 H_bm (6, n)); leaves CRBA in H.

    ``free`` empty: the free-floating base; else (6,) with 0 for each held base coordinate:
    then X = X_f and J* = J_act of :mod:`spacerobot.control.base`, eqs. (2)-(3)."""
    n = tree.shape[0] - 1
    nv = n + 6
    _k.crba_into(tree, geom, q, H, ws)
    Jf = np.empty((6, nv))
    T = np.empty((4, 4))
    _k.frame_jacobian_into(tree, frames, f, _k.LOCAL_WORLD_ALIGNED, ws, T, Jf)
    X = np.empty((6, n))
    if free.shape[0] == 0:
        _k.base_elimination(H, np.empty(42), X)
    else:
        _k.held_elimination(H, np.empty(42), X, free)
    JS = np.empty((6, n))
    for r in range(6):
        for j in range(n):
            s = Jf[r, 6 + j]
            for b in range(6):
                s -= Jf[r, b] * X[b, j]
            JS[r, j] = s
    return JS, T, X


@njit(**_OPTS)
def task_jacobian(pn, tk, q):  # type: ignore[no-untyped-def]
    """(x (m,), J0 (m, n), X, H) at q: the task value and the masked nominal task Jacobian
    (of the arm on the held base where ``tk`` ends with the free base coordinates)."""
    tree, geom, frames, cpl = pn
    n = _k.n_coordinates(tree, cpl)
    m = int(tk[TK_DIM])
    free = tk[TK_MASK + 2 * n :]
    ws = _k.workspace(tree)
    H = np.empty((tree.shape[0] + 5, tree.shape[0] + 5))
    if cpl.shape[0] == 0:
        JS, T, X = _generalized_jacobian(tree, geom, frames, int(tk[TK_FRAME]), q, ws, H, free)
    else:  # followers: J* G_m, X G_m and G^T H G of the tree's
        qt = _k.tree_state(cpl, q, np.zeros(n + 6))[0]
        JS, T, X = _generalized_jacobian(tree, geom, frames, int(tk[TK_FRAME]), qt, ws, H, free)
        JS, X, H = (
            _k.couple_columns(cpl, JS, n),
            _k.couple_columns(cpl, X, n),
            _k.couple_inertia(cpl, H, n),
        )
    x = np.empty(m)
    J = np.empty((m, n))
    for r in range(3):
        x[r] = T[r, 3]
        for j in range(n):
            J[r, j] = JS[r, j] * tk[TK_MASK + j]
    if m == 6:
        e, ERt = attitude_map(T[:3, :3], tk[TK_RD : TK_RD + 9])
        for r in range(3):
            x[3 + r] = e[r]
            for j in range(n):
                s = 0.0
                for k in range(3):
                    s += ERt[r, k] * JS[3 + k, j]
                J[3 + r, j] = s * tk[TK_MASK + j]
    return x, J, X, H, ws


@njit(**_OPTS)
def nominal_model(pn, tk, q, v):  # type: ignore[no-untyped-def]
    """(J0 (m, n), M0 = H* (n, n), c0 = c* (n,)) of the nominal model at (q, qd_m)."""
    tree, geom, _, cpl = pn
    n = _k.n_coordinates(tree, cpl)
    _, J, X, H, ws = task_jacobian(pn, tk, q)
    M0 = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            s = H[6 + i, 6 + j]
            for b in range(6):
                s -= H[b, 6 + i] * X[b, j]
            M0[i, j] = s
    vel = np.empty(n + 6)
    for r in range(6):
        s = 0.0
        for j in range(n):
            s -= X[r, j] * v[6 + j]
        vel[r] = s
    for j in range(n):
        vel[6 + j] = v[6 + j]
    if cpl.shape[0] == 0:
        c = np.empty(n + 6)
        _k.bias_into(tree, geom, q, vel, c, ws)
    else:
        qt, vt = _k.tree_state(cpl, q, vel)
        ct = np.empty(tree.shape[0] + 5)
        _k.bias_into(tree, geom, qt, vt, ct, ws)
        c = _k.couple_force(cpl, ct, n)
    c0 = np.empty(n)
    for j in range(n):
        s = c[6 + j]
        for b in range(6):
            s -= X[b, j] * c[b]
        c0[j] = s
    return J, M0, c0


@njit(**_OPTS)
def task_jacobian_rate(pn, tk, q, v, h):  # type: ignore[no-untyped-def]
    """dJ0/dt along the motion: central difference ``[J0(q + h qdot) - J0(q - h qdot)] / 2h``
    with ``qdot`` the configuration rate (quaternion renormalised inside the kernels)."""
    dq = np.empty(q.shape[0])
    _k.configuration_rate_into(q, v, dq, np.empty(_k.W_WIDTH))
    qp = q + h * dq
    qm = q - h * dq
    Jp = task_jacobian(pn, tk, qp)[1]
    Jm = task_jacobian(pn, tk, qm)[1]
    return (Jp - Jm) / (2.0 * h)


@njit(**_OPTS)
def measure(pt, tk, q, v):  # type: ignore[no-untyped-def]
    """Measured (x (m,), xdot (m,), tool position (3,), e_R (3,)) from the TRUE kinematics."""
    tree, geom, frames, cpl = pt
    if cpl.shape[0] > 0:
        q, v = _k.tree_state(cpl, q, v)
    m = int(tk[TK_DIM])
    nv = v.shape[0]
    ws = _k.workspace(tree)
    _k.forward_kinematics(tree, geom, q, ws)
    Jf = np.empty((6, nv))
    T = np.empty((4, 4))
    _k.frame_jacobian_into(tree, frames, int(tk[TK_FRAME]), _k.LOCAL_WORLD_ALIGNED, ws, T, Jf)
    V = _matvec(Jf, v)
    e, ERt = attitude_map(T[:3, :3], tk[TK_RD : TK_RD + 9])
    x = np.empty(m)
    xd = np.empty(m)
    p = np.empty(3)
    for r in range(3):
        x[r] = T[r, 3]
        p[r] = T[r, 3]
        xd[r] = V[r]
    if m == 6:
        w = _matvec(ERt, V[3:6])
        for r in range(3):
            x[3 + r] = e[r]
            xd[3 + r] = w[r]
    return x, xd, p, e


# --------------------------------------------------------------------------- control laws


@njit(**_OPTS)
def channels_into(ip, q, v, x, xdot, ref, X, Xd):  # type: ignore[no-untyped-def]
    """Network input X and its rate Xd: cos/sin q_j, tanh(z1/s), (x - c)/R, (x_d - c)/R,
    xdot_d/V (positions only in the last three groups)."""
    n = v.shape[0] - 6
    m = x.shape[0]
    i = 0
    for j in range(n):
        c = np.cos(q[7 + j])
        s = np.sin(q[7 + j])
        X[i], X[i + 1] = c, s
        Xd[i], Xd[i + 1] = -s * v[6 + j], c * v[6 + j]
        i += 2
    sc = ip[IP_Z1]
    for a in range(m):
        d = ref[0, a] if a < 3 else 0.0
        dd = ref[1, a] if a < 3 else 0.0
        th = np.tanh((x[a] - d) / sc)
        X[i] = th
        Xd[i] = (1.0 - th * th) * (xdot[a] - dd) / sc
        i += 1
    R = ip[IP_R]
    V = ip[IP_V]
    for a in range(3):
        X[i + a] = (x[a] - ip[IP_C + a]) / R
        Xd[i + a] = xdot[a] / R
        X[i + 3 + a] = (ref[0, a] - ip[IP_C + a]) / R
        Xd[i + 3 + a] = ref[1, a] / R
        X[i + 6 + a] = ref[1, a] / V
        Xd[i + 6 + a] = ref[2, a] / V


@njit(**_OPTS)
def _desired(ref, m):  # type: ignore[no-untyped-def]
    """(x_d, xdot_d, xddot_d) of the task, each (m,): the attitude rows are zero."""
    d0, d1, d2 = np.zeros(m), np.zeros(m), np.zeros(m)
    for a in range(3):
        d0[a], d1[a], d2[a] = ref[0, a], ref[1, a], ref[2, a]
    return d0, d1, d2


@njit(**_OPTS)
def _null_term(cp, tk, q, v, n):  # type: ignore[no-untyped-def]
    """Joint centering q_null = -k_null (q_m - q_home) and its rate -k_null qd_m."""
    qn = np.empty(n)
    qnd = np.empty(n)
    kn = cp[CP_K_NULL]
    for j in range(n):
        qn[j] = -kn * (q[7 + j] - tk[TK_MASK + n + j])
        qnd[j] = -kn * v[6 + j]
    return qn, qnd


@njit(**_OPTS)
def cnn_law(cp, ip, tk, pn, q, v, xs, xsd, ref, J, M0, c0, W1, W2, alpha, dW1, dW2, dalpha):  # type: ignore[no-untyped-def]
    """Backstepping law (16) with the adaptive laws (17), (18) and the null-space term.

    Writes the weight (and filter) rates; returns (tau, z2, qbar, qbar_dot, s_hat, f1_hat,
    f2_hat).
    """
    n = J.shape[1]
    m = J.shape[0]
    L = W1.shape[0]
    k1, k2, rho1 = cp[CP_K1], cp[CP_K2], cp[CP_RHO1]
    nets = cp[CP_NETWORKS] != 0.0
    filt = cp[CP_FILTER] != 0.0
    qdm = v[6:]
    xd0, xd1, xd2 = _desired(ref, m)
    z1 = xs - xd0
    p = 2 * n + m + 9
    X, Xd = np.empty(p), np.empty(p)
    theta, thetad = np.zeros(L), np.zeros(L)
    if nets:
        channels_into(ip, q, v, xs, xsd, ref, X, Xd)
        if filt:
            basis_into(X, int(cp[CP_ORDER]), theta)
        else:
            basis_rate_into(X, Xd, int(cp[CP_ORDER]), theta, thetad)
    f1h = _matTvec(W1, theta)
    f2h = _matTvec(W2, theta)
    vcmd = -k1 * z1 + xd1 - f1h
    qn, qnd = _null_term(cp, tk, q, v, n)
    A = _gram(J, J)
    y = _spd_solve(A, vcmd - _matvec(J, qn))
    qbar = _matTvec(J, y) + qn  # = J0^+ v + N q_null
    z2 = qdm - qbar
    s_hat = _matvec(J, qdm) - vcmd
    if nets:
        g1 = 1.0 / cp[CP_XI1]
        g2 = 1.0 / cp[CP_XI2]
        l1 = cp[CP_ETA1] * np.dot(z1, z1)
        l2 = cp[CP_ETA2] * np.dot(z2, z2)
        for i in range(L):
            for a in range(m):
                dW1[i, a] = g1 * (theta[i] * z1[a] - l1 * W1[i, a])
            for j in range(n):
                dW2[i, j] = g2 * (theta[i] * z2[j] - l2 * W2[i, j])
    if filt:
        qbd = (qbar - alpha) / cp[CP_TAU_F]
        for j in range(n):
            dalpha[j] = qbd[j]
    else:
        Jd = task_jacobian_rate(pn, tk, q, v, cp[CP_FD_STEP])
        vd = -k1 * (xsd - xd1) + xd2 - _matTvec(dW1, theta) - _matTvec(W1, thetad)
        Ad = _gram(Jd, J) + _gram(J, Jd)
        yd = _spd_solve(A, vd - _matvec(Jd, qn) - _matvec(J, qnd) - _matvec(Ad, y))
        qbd = _matTvec(Jd, y) + _matTvec(J, yd) + qnd
    u = -k2 * z2 - _matTvec(J, z1) - rho1 * _matTvec(J, s_hat) - f2h + qbd
    tau = c0 + _matvec(M0, u)
    return tau, z2, qbar, qbd, s_hat, f1h, f2h


@njit(**_OPTS)
def _null_projection(J, A, w):  # type: ignore[no-untyped-def]
    """N w = w - J^T A^-1 J w."""
    return w - _matTvec(J, _spd_solve(A, _matvec(J, w)))


@njit(**_OPTS)
def baseline_law(cp, tk, pn, q, v, xs, xsd, ref, J, M0, c0):  # type: ignore[no-untyped-def]
    """Task-space PD through J0^T with null-space joint damping, or nominal computed torque
    through J0^+ and M0 with a null-space joint servo; returns tau (n,)."""
    n = J.shape[1]
    m = J.shape[0]
    qdm = v[6:]
    xd0, xd1, xd2 = _desired(ref, m)
    z1 = xs - xd0
    e = xsd - xd1
    kp, kd = cp[CP_KP], cp[CP_KD]
    A = _gram(J, J)
    wn = np.empty(n)
    for j in range(n):
        wn[j] = -cp[CP_NULL_KD] * qdm[j] - cp[CP_NULL_KP] * (q[7 + j] - tk[TK_MASK + n + j])
    if cp[CP_KIND] == KIND_PD:
        return _matTvec(J, -kp * z1 - kd * e) + _null_projection(J, A, wn)
    Jd = task_jacobian_rate(pn, tk, q, v, cp[CP_FD_STEP])
    a = xd2 - kd * e - kp * z1 - _matvec(Jd, qdm)
    acc = _matTvec(J, _spd_solve(A, a)) + _null_projection(J, A, wn)
    return c0 + _matvec(M0, acc)


# --------------------------------------------------------------------------- right-hand side


@njit(**_OPTS)
def _all_finite(x):  # type: ignore[no-untyped-def]
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return False
    return True


@njit(**_OPTS)
def _split(x, dx, n, m, L, filt):  # type: ignore[no-untyped-def]
    """Views of the augmented state and its rate: q, v, W1, W2, alpha, dW1, dW2, dalpha."""
    o1 = 13 + 2 * n
    o2 = o1 + L * m
    o3 = o2 + L * n
    o4 = o3 + n if filt else o3
    return (
        x[: n + 7], x[n + 7 : o1], x[o1:o2].reshape((L, m)), x[o2:o3].reshape((L, n)),
        x[o3:o4], dx[o1:o2].reshape((L, m)), dx[o2:o3].reshape((L, n)), dx[o3:o4],
    )  # fmt: skip


@njit(**_OPTS)
def _saturate(tau, lim):  # type: ignore[no-untyped-def]
    """Clip |tau_j| to lim in place; returns whether any joint met the limit."""
    hit = False
    for j in range(tau.shape[0]):
        if abs(tau[j]) > lim:
            hit = True
            tau[j] = lim if tau[j] > 0 else -lim
    return hit


@njit(**_OPTS)
def _plant_rate(pt, q, v, tau, dq, dv):  # type: ignore[no-untyped-def]
    """The TRUE robot's dq/dt (configuration rate) and dv/dt (articulated-body algorithm, or
    the projected solve for a robot with followers)."""
    ws = _k.workspace(pt[0])
    none = np.zeros(0)  # no base wrench
    if pt[3].shape[0] == 0:
        _k.aba_into(pt[0], pt[1], q, v, tau, none, dv, ws)
    else:
        _k.coupled_aba_into(pt[0], pt[1], pt[3], q, v, tau, none, dv, ws)
    _k.configuration_rate_into(q, v, dq, ws[0])


@njit(**_OPTS)
def base_states(ba):  # type: ignore[no-untyped-def]
    """How many base states end the augmented state: 0 free-floating (``ba`` None), else the
    wheel speeds (wheels) and the two totals (:mod:`spacerobot.control.base`)."""
    if ba is None:
        return 0
    return (int(ba[BA_K]) if ba[BA_TYPE] == TYPE_WHEELS else 0) + 2


@njit(**_OPTS)
def base_plant_rate(pt, pn, ba, x, dx, tau, taua, n):  # type: ignore[no-untyped-def]
    """The plant's rates with the base actuated: the base controller's command for the arm's
    commanded torques tau (:func:`spacerobot.spatial._base.commands`), then the actuators and
    the dynamics under the applied torques taua; the base states' rates into the end of dx.
    Returns (base wrench (6,), actuator command)."""
    N = x.shape[0]
    nbs = base_states(ba)
    q, v, xb = x[: n + 7], x[n + 7 : 13 + 2 * n], x[N - nbs :]
    cmd = _base.commands(pn, ba, q, v, tau, xb)
    w = np.empty(6)
    _base.actuated_rate(
        pt, ba, q, v, taua, cmd, xb, dx[: n + 7], dx[n + 7 : 13 + 2 * n], dx[N - nbs :], w
    )
    return w, cmd


@njit(**_OPTS)
def log_base(log, lo, ba, x, w, cmd):  # type: ignore[no-untyped-def]
    """The base groups of a log row: the base wrench, the actuators' command, the wheel speeds
    and the totals (impulse, time saturated)."""
    N = x.shape[0]
    nbs = base_states(ba)
    _put(log, lo[G_BW], w)
    _put(log, lo[G_BC], cmd)
    for i in range(nbs - 2):
        log[lo[G_WS] + i] = x[N - nbs + i]
    log[lo[G_BT]] = x[N - 2]
    log[lo[G_BT] + 1] = x[N - 1]


@njit(**_OPTS)
def law_at(pt, pn, tk, cp, ip, so, ref, x, dx, L):  # type: ignore[no-untyped-def]
    """The controller at the augmented state x: the measurement (true kinematics), the nominal
    reduced model, sigma_min(J0) and, at or above the singularity threshold, the law; the
    controller states' rates into dx (zero below the threshold).

    Returns ``(ok, sigma_min, tau, z2, qbar, qbar_dot, s_hat, f1_hat, f2_hat, J0, x, xdot,
    tool position, e_R)``; the law's outputs are zeros where ``ok`` is False.
    """
    n = _k.n_coordinates(pt[0], pt[3])
    m = int(tk[TK_DIM])
    filt = cp[CP_KIND] == KIND_CNN and cp[CP_FILTER] != 0.0
    q, v, W1, W2, alpha, dW1, dW2, dalpha = _split(x, dx, n, m, L, filt)
    dx[13 + 2 * n :] = 0.0
    xs, xsd, p, e_att = measure(pt, tk, q, v)
    J, M0, c0 = nominal_model(pn, tk, q, v)
    sig = sigma_min(J)
    zn, zm = np.zeros(n), np.zeros(m)
    tau, z2, qbar, qbd, s_hat, f1h, f2h = zn, zn, zn, zn, zm, zm, zn
    ok = sig >= so[SO_SING]
    if ok and cp[CP_KIND] == KIND_CNN:
        tau, z2, qbar, qbd, s_hat, f1h, f2h = cnn_law(
            cp, ip, tk, pn, q, v, xs, xsd, ref, J, M0, c0, W1, W2, alpha, dW1, dW2, dalpha
        )
    elif ok:
        tau = baseline_law(cp, tk, pn, q, v, xs, xsd, ref, J, M0, c0)
    return ok, sig, tau, z2, qbar, qbd, s_hat, f1h, f2h, J, xs, xsd, p, e_att


@njit(**_OPTS)
def rhs(pt, pn, tk, cp, ip, so, ba, ref, taud, eff, bias, t, x, dx, L, lo, log, want_log):  # type: ignore[no-untyped-def]
    """Augmented-state derivative into dx; returns (sigma_min(J0), |x - x_d|, torque limit
    met).

    sigma_min is NaN for a non-finite state and 0.0 below the singularity threshold; dx is
    then not filled (the run stops there).
    """
    n = _k.n_coordinates(pt[0], pt[3])
    m = int(tk[TK_DIM])
    if not _all_finite(x):
        return np.nan, np.nan, False
    ok, sig, tau, z2, qbar, qbd, s_hat, f1h, f2h, J, xs, xsd, p, e_att = law_at(
        pt, pn, tk, cp, ip, so, ref, x, dx, L
    )
    q, v = x[: n + 7], x[n + 7 : 13 + 2 * n]
    hit = False
    taum = np.zeros(n)
    if ok:
        hit = _saturate(tau, so[SO_TAU_LIMIT])
        taum = eff * tau + bias  # actuator faults: tau_m = eta tau + b
        if ba is None:  # the free-floating base (numba prunes the other branch)
            _plant_rate(pt, q, v, taum + taud, dx[: n + 7], dx[n + 7 : 13 + 2 * n])
        else:
            w, cmd = base_plant_rate(pt, pn, ba, x, dx, tau, taum + taud, n)
            if want_log:
                log_base(log, lo, ba, x, w, cmd)
    if want_log:
        z1 = xs - _desired(ref, m)[0]
        f1 = xsd - _matvec(J, v[6:])
        o1 = 13 + 2 * n
        W1 = x[o1 : o1 + L * m].reshape((L, m))
        W2 = x[o1 + L * m : o1 + L * m + L * n].reshape((L, n))
        series = (q, v, p, xsd[:3], ref[0], ref[1], z1, z2, tau, taum, taud, qbar, qbd, s_hat,
                  f1, f1h, f2h, e_att)  # fmt: skip
        _log_row(log, lo, t, sig, W1, W2, series)
    return (sig if ok else 0.0), np.sqrt(np.sum((p - ref[0]) ** 2)), hit


_SERIES = (G_Q, G_V, G_X, G_XDOT, G_XD, G_XD1, G_Z1, G_Z2, G_TAU, G_TAUM, G_TAUD, G_QBAR,
           G_QBARD, G_SHAT, G_F1, G_F1H, G_F2H, G_ATT)  # fmt: skip


@njit(**_OPTS)
def _log_row(log, lo, t, sig, W1, W2, series):  # type: ignore[no-untyped-def]
    """One row of the decimated log: the scalars, then ``series`` (the vector groups in the
    order of ``_SERIES``) at the offsets ``lo``."""
    log[lo[G_T]] = t
    log[lo[G_SIG]] = sig
    log[lo[G_W1F]] = np.sqrt(np.sum(W1 * W1))
    log[lo[G_W2F]] = np.sqrt(np.sum(W2 * W2))
    for k in range(len(_SERIES)):
        _put(log, lo[_SERIES[k]], series[k])


@njit(**_OPTS)
def _put(log, o, values):  # type: ignore[no-untyped-def]
    for i in range(values.shape[0]):
        log[o + i] = values[i]


# --------------------------------------------------------------------------- integration


@njit(**_OPTS)
def _renormalise(x):  # type: ignore[no-untyped-def]
    s = 1.0 / np.sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6])
    for i in range(3, 7):
        x[i] *= s


@njit(**_OPTS)
def _stage(x, h, k, out):  # type: ignore[no-untyped-def]
    for i in range(x.shape[0]):
        out[i] = x[i] + h * k[i]


@njit(**_OPTS)
def run(pt, pn, tk, cp, ip, so, ba, REF, TAUD, EFF, BIAS, x0, n_steps, log_every, L, lo, LOG):  # type: ignore[no-untyped-def]
    """Integrate the closed loop with RK4; returns (status, rows logged, steps done, x)."""
    N = x0.shape[0]
    dt = so[SO_DT]
    x = x0.copy()
    xs = np.empty(N)
    ks = np.empty((4, N))
    dummy = np.empty(LOG.shape[1])
    # False, typed as a plain bool: a literal False would compile a second version of rhs
    no_log = n_steps < 0
    n_log = 0
    status = ST_OK
    k = 0
    for k in range(n_steps + 1):
        t = k * dt
        j = 2 * k
        want = k % log_every == 0
        row = LOG[n_log] if want else dummy
        sig, z1n, hit = rhs(
            pt,
            pn,
            tk,
            cp,
            ip,
            so,
            ba,
            REF[j],
            TAUD[j],
            EFF[j],
            BIAS[j],
            t,
            x,
            ks[0],
            L,
            lo,
            row,
            want,
        )
        if want:
            n_log += 1
        if not sig >= so[SO_SING]:
            status = ST_SING if sig == sig else ST_NAN
            break
        if hit and so[SO_LIMIT_ABORT] != 0.0:
            status = ST_LIMIT
            break
        if z1n > so[SO_DIV_Z1]:
            status = ST_DIV
            break
        if k == n_steps:
            break
        for s in range(3):
            a = dt if s == 2 else 0.5 * dt
            _stage(x, a, ks[s], xs)
            r = j + (2 if s == 2 else 1)
            sig, _, hit = rhs(
                pt,
                pn,
                tk,
                cp,
                ip,
                so,
                ba,
                REF[r],
                TAUD[r],
                EFF[r],
                BIAS[r],
                t + a,
                xs,
                ks[s + 1],
                L,
                lo,
                dummy,
                no_log,
            )
            if not sig >= so[SO_SING]:
                status = ST_SING if sig == sig else ST_NAN
                break
            if hit and so[SO_LIMIT_ABORT] != 0.0:
                status = ST_LIMIT
                break
        if status != ST_OK:
            break  # x is still the state at step k
        big = 0.0
        for i in range(N):
            x[i] += dt / 6.0 * (ks[0, i] + 2.0 * ks[1, i] + 2.0 * ks[2, i] + ks[3, i])
            a = abs(x[i])
            if a > big or a != a:
                big = a
        if big != big:
            status = ST_NAN
            k += 1
            break
        _renormalise(x)
        if big > so[SO_DIV_STATE]:
            status = ST_DIV
            k += 1
            break
    return status, n_log, k, x
