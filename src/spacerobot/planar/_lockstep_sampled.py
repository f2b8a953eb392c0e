"""Compiled lockstep sampled-data loop: B planar sampled runs of one structure together.

The lockstep twin of :mod:`spacerobot.planar._sampled`: each lane performs the single-run
sampled kernel's operations in the same order (the stages of :mod:`spacerobot.planar._lockstep`,
which equal the single-run ones bit for bit), so a lane's results equal
:func:`spacerobot.planar._sampled.run`'s of its scenario, bit for bit. The lanes share the
structure (n, the controller family, L, the table length, the steps, the log layout) and may
differ in everything else, the period, the delay and the noise included: at a step where some
lanes update, the law is evaluated for all and kept for those.

Layouts (lane axis last, B lanes)
---------------------------------
As :mod:`spacerobot.planar._lockstep`, plus ``PD`` (2, B) int64: each lane's period and delay
in steps; ``NZ`` (samples, 2 d, B): the noise of each update (lanes with fewer updates padded);
``RES`` (2 d, B): the resolutions; ``smp`` (SMP_SIZE,) int64: the log offsets of the sampled
groups (the same for every lane).

References
----------
Design notes (``docs/design.md``), section 2.9 (sampled-data control).
"""

from __future__ import annotations

import numpy as np

from spacerobot.planar import _sampled
from spacerobot.planar._kernels import MH, MLC, MX, borrowed, release
from spacerobot.planar._lockstep import (
    _INNER,
    _LANE,
    _OPTS,
    _SEQ,
    K_ROWS,
    M_SLOTS,
    S_A,
    S_A00,
    S_A01,
    S_A11,
    S_AX,
    S_AY,
    S_BIG,
    S_COL,
    S_EQ,
    S_F10,
    S_F11,
    S_FX,
    S_FY,
    S_I00,
    S_I01,
    S_I11,
    S_MANIP,
    S_ROWS,
    S_S0,
    S_S1,
    S_T,
    S_W,
    V_LANE_ROWS,
    _advance,
    _baseline_law,
    _cnn_law_exact,
    _cnn_law_filter,
    _jit,
    _krows,
    _nominal_kinematics,
    _nominal_model,
    _plant_dynamics,
    _plant_kinematics,
    _retire,
    _stage_state,
    _table_rows,
)
from spacerobot.planar._loop import (
    R_J0,
    R_M0,
    R_SLOTS,
    V_C0,
    V_FLAG,
    V_QDB,
    V_QDD,
    V_ROWS,
    V_TAU,
    V_TAUA,
    V_TAUM,
    V_XDOT,
    V_XE,
)
from spacerobot.planar.layout import CP_FILTER, CP_KIND
from spacerobot.simulation._shared import (
    SO_DT,
    SO_LIMIT_ABORT,
    SO_SING,
    SO_TAU_LIMIT,
    ST_LIMIT,
    ST_NAN,
    ST_OK,
    ST_SING,
)

__all__ = ["run"]

# the record's scalars, as the single-run kernel's ``sc``
_SC = (S_MANIP, S_F10, S_F11, S_S0, S_S1)


@_jit(**_SEQ)
def law_rhs(law, PT, PN, CP, IP, ref, x, dx, ws, L):  # type: ignore[no-untyped-def]
    """The law at the states x (N, B) of every lane, as ``_loop.law_at``: the measurement,
    the nominal model, the law; the command into V[V_TAU], the controller rates into dx."""
    Kt, Mn, Kn, R, V, S = ws[0], ws[3], ws[2], ws[4], ws[5], ws[6]
    kt = _krows(Kt)
    kn = _krows(Kn)
    acc = (S[S_AX], S[S_AY], S[S_FX], S[S_FY])
    _plant_kinematics(PT, x, kt[:8], V[V_XE], V[V_XDOT])
    _nominal_kinematics(PT, PN, x, kt[:3], kn[:7], S[S_EQ])
    _nominal_model(
        PN, x, kn, (Mn[MH], Mn[MLC], Mn[MX]), R[R_J0], R[R_M0], V[V_C0], V[V_QDB],
        S[S_COL : S_COL + 3], acc, (S[S_A00], S[S_A01], S[S_A11]),
        (S[S_I00], S[S_I01], S[S_I11], S[S_MANIP]),
    )  # fmt: skip
    law(CP, IP, L, PN, x, ref, dx, ws)


@_jit(**_LANE)
def _hold(U, tau, n):  # type: ignore[no-untyped-def]
    """tau = U (n, B): the held torque into the plant's command row."""
    for k in range(n):
        for b in range(U.shape[1]):
            tau[k, b] = U[k, b]


@_jit(**_LANE)
def _hold_states(dx, d2):  # type: ignore[no-untyped-def]
    """dx[2d:] = 0: the controller states hold between updates."""
    for i in range(d2, dx.shape[0]):
        for b in range(dx.shape[1]):
            dx[i, b] = 0.0


@_jit(**_SEQ)
def plant_rhs(PT, SO, eff, bias, taud, x, dx, ws, U):  # type: ignore[no-untyped-def]
    """The plant's rates at x under the held torques U (n, B), as ``_sampled.plant_at``."""
    Kt, Mt, V, S = ws[0], ws[1], ws[5], ws[6]
    kt = _krows(Kt)
    acc = (S[S_AX], S[S_AY], S[S_FX], S[S_FY])
    n = U.shape[0]
    _plant_kinematics(PT, x, kt[:8], V[V_XE], V[V_XDOT])
    _hold(U, V[V_TAU], n)
    _plant_dynamics(
        PT, SO, eff, bias, taud, x, dx, kt, (V[V_TAU], V[V_TAUM], V[V_TAUA], V[V_FLAG]),
        (Mt[MH], Mt[MLC]), V[V_QDD], acc,
    )  # fmt: skip
    _hold_states(dx, 2 * (3 + n))


@_jit(**_INNER)
def _measured(X, NZ, RES, XM, k, PD, upd):  # type: ignore[no-untyped-def]
    """XM = the measured states of the lanes that update at step k (``upd[b]``), as
    ``_sampled.measured_into``; the others keep their last measurement."""
    N, B = X.shape
    m = RES.shape[0]
    for b in range(B):
        if upd[b] != 0:
            row = k // PD[0, b]
            for i in range(m):
                v = X[i, b] + NZ[row, i, b]
                r = RES[i, b]
                XM[i, b] = r * np.floor(v / r + 0.5) if r > 0.0 else v
            for i in range(m, N):
                XM[i, b] = X[i, b]


@_jit(**_INNER)
def _saturate(SO, tau, flag, upd, n):  # type: ignore[no-untyped-def]
    """The updating lanes' commands (the first n rows of ``tau``) clipped to their torque
    limits (flag raised), as ``_sampled._saturate``."""
    for b in range(tau.shape[1]):
        if upd[b] == 0:
            continue
        lim = SO[SO_TAU_LIMIT, b]
        for k in range(n):
            t = tau[k, b]
            if abs(t) > lim:
                flag[0, b] = 1.0
                tau[k, b] = lim if t > 0 else -lim


@_jit(**_INNER)
def _record(ws, rec, upd):  # type: ignore[no-untyped-def]
    """The updating lanes' reduced model, vector rows and scalars into the record."""
    R, V, S = ws[4], ws[5], ws[6]
    Rr, Vr, Sr = rec
    for b in range(R.shape[3]):
        if upd[b] == 0:
            continue
        for i in range(R.shape[0]):
            for j in range(R.shape[1]):
                for c in range(R.shape[2]):
                    Rr[i, j, c, b] = R[i, j, c, b]
        for i in range(V_ROWS):
            for j in range(V.shape[1]):
                Vr[i, j, b] = V[i, j, b]
        for i in range(len(_SC)):
            Sr[i, b] = S[_SC[i], b]


@_jit(**_INNER)
def _commands(tau, CMD, cmd, k, PD, upd):  # type: ignore[no-untyped-def]
    """The updating lanes' commands (the first n rows of ``tau``, n those of ``cmd``) into
    their buffers (slot (k / P) mod (D / P + 2)) and into ``cmd``, the last command of each
    lane."""
    for b in range(tau.shape[1]):
        if upd[b] == 0:
            continue
        P, D = PD[0, b], PD[1, b]
        slot = (k // P) % (D // P + 2)
        for i in range(cmd.shape[0]):
            CMD[slot, i, b] = tau[i, b]
            cmd[i, b] = tau[i, b]


@_jit(**_INNER)
def _applied(CMD, U, k, PD):  # type: ignore[no-untyped-def]
    """Each lane's applied torque from step k: its command of D steps ago, where one was
    computed then."""
    for b in range(U.shape[1]):
        P, D = PD[0, b], PD[1, b]
        if k >= D and (k - D) % P == 0:
            slot = ((k - D) // P) % (D // P + 2)
            for i in range(U.shape[0]):
                U[i, b] = CMD[slot, i, b]


@_jit(**_INNER)
def _update_stops(S, SO, flag, upd, stop):  # type: ignore[no-untyped-def]
    """Per updating lane ST_SING (ST_NAN), ST_LIMIT or -1, as ``_sampled._sample_status``;
    -1 for the others."""
    for b in range(stop.shape[0]):
        s = -1
        if upd[b] != 0:
            m = S[S_MANIP, b]
            if not (m >= SO[SO_SING, b]):
                s = ST_SING if m == m else ST_NAN
            elif flag[0, b] != 0.0 and SO[SO_LIMIT_ABORT, b] != 0.0:
                s = ST_LIMIT
        stop[b] = s


@_jit(**_INNER)
def _end(stop, k, n_steps):  # type: ignore[no-untyped-def]
    """ST_OK for the lanes that go on at the last step."""
    if k == n_steps:
        for b in range(stop.shape[0]):
            if stop[b] < 0:
                stop[b] = ST_OK


@_jit(**_SEQ)
def _controller_step(law, PT, PN, CP, IP, ref, XM, XS, KC, ws, L, SO, PD, upd, X):  # type: ignore[no-untyped-def]
    """The updating lanes' controller states c_{k+1} by one RK4 step over their periods, the
    measurement and the reference held (k1 in KC[0]), as ``_sampled._controller_step``;
    into X's controller part."""
    N, B = X.shape
    d2 = 2 * (3 + (PT.shape[0] - 4) // 4)
    for i in range(N):
        for b in range(B):
            XS[i, b] = XM[i, b]
    for stage in range(1, 4):
        for b in range(B):
            T = PD[0, b] * SO[SO_DT, b]
            a = T if stage == 3 else 0.5 * T
            for i in range(d2, N):
                XS[i, b] = XM[i, b] + a * KC[stage - 1, i, b]
        law_rhs(law, PT, PN, CP, IP, ref, XS, KC[stage], ws, L)
    for b in range(B):
        if upd[b] == 0:
            continue
        T = PD[0, b] * SO[SO_DT, b]
        for i in range(d2, N):
            X[i, b] = XM[i, b] + T / 6.0 * (
                KC[0, i, b] + 2.0 * KC[1, i, b] + 2.0 * KC[2, i, b] + KC[3, i, b]
            )


@_jit(**_INNER)
def _log_rows(n, L, t, x, xm, ref, taud, V, rec, cmd, U, lo, smp, row, cnn, scratch):  # type: ignore[no-untyped-def]
    """One log row (width, B), lane by lane, by the single-run kernel's
    ``_sampled.log_sampled`` from contiguous copies of each lane's values."""
    xb, xmb, refb, taudb, Vb, Rb, Vrb, scb, cmdb, ub, rowb, Vlb = scratch
    Rr, Vr, Sr = rec
    d = 3 + n
    for b in range(x.shape[1]):
        for i in range(x.shape[0]):
            xb[i] = x[i, b]
            xmb[i] = xm[i, b]
        for r in range(4):
            for a in range(2):
                refb[r, a] = ref[r, a, b]
        for k in range(n):
            taudb[k] = taud[k, b]
            cmdb[k] = cmd[k, b]
            ub[k] = U[k, b]
        for r in _sampled.PLANT_ROWS:
            for i in range(d):
                Vb[r, i] = V[r, i, b]
        for m in (R_J0, R_M0):
            for i in range(n):
                for j in range(n):
                    Rb[m, i, j] = Rr[m, i, j, b]
        for r in range(V_ROWS):
            for i in range(Vrb.shape[1]):
                Vrb[r, i] = Vr[r, i, b]
        for i in range(scb.shape[0]):
            scb[i] = Sr[i, b]
        _sampled.log_sampled(
            n, L, t[b], xb, xmb, refb, taudb, Vb, (Rb, Vrb, scb), cmdb, ub, lo, smp, rowb, cnn,
            Vlb,
        )  # fmt: skip
        for i in range(rowb.shape[0]):
            row[i, b] = rowb[i]


@_jit(**_INNER)
def _updating(k, PD, upd):  # type: ignore[no-untyped-def]
    """upd[b] = 1 where lane b updates at step k."""
    count = 0
    for b in range(upd.shape[0]):
        upd[b] = 1 if k % PD[0, b] == 0 else 0
        count += upd[b]
    return count > 0


@_jit(**_SEQ)
def _integrate(law, PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, lo, LOG, OUT, XF, PD, NZ, RES, smp, bufs):  # type: ignore[no-untyped-def]  # fmt: skip
    """The sampled RK4 loop of :func:`run` on borrowed arrays."""
    wl, wp, KS, KC, X, XM, XS, rec, CMD, cmd, U, live, stop, upd, rows, scratch = bufs
    ref, taud, eff, bias = rows
    n = (PT.shape[0] - 4) // 4
    N = X.shape[0]
    cnn = CP[CP_KIND, 0] == 0.0
    states = N > 2 * (3 + n)
    Sp = wp[6]
    n_log = 0
    for k in range(n_steps + 1):
        some = _updating(k, PD, upd)
        if some:
            _measured(X, NZ, RES, XM, k, PD, upd)
            _table_rows(REF[2 * k], TAUD[2 * k], EFF[2 * k], BIAS[2 * k], TI, ref, taud, eff, bias)
            law_rhs(law, PT, PN, CP, IP, ref, XM, KC[0], wl, L)
            _saturate(SO, wl[5][V_TAU], wl[5][V_FLAG], upd, n)
            _record(wl, rec, upd)
            _commands(wl[5][V_TAU], CMD, cmd, k, PD, upd)
        _update_stops(wl[6], SO, wl[5][V_FLAG], upd, stop)
        _applied(CMD, U, k, PD)
        _stage_state(SO, k, 0, X, KS[0], XS, Sp[S_A], Sp[S_T])
        _table_rows(REF[2 * k], TAUD[2 * k], EFF[2 * k], BIAS[2 * k], TI, ref, taud, eff, bias)
        plant_rhs(PT, SO, eff, bias, taud, X, KS[0], wp, U)
        if k % log_every == 0:
            _log_rows(
                n, L, Sp[S_T], X, XM, ref, taud, wp[5], rec, cmd, U, lo, smp, LOG[n_log], cnn,
                scratch,
            )  # fmt: skip
            n_log += 1
        _end(stop, k, n_steps)
        if _retire(stop, np.int64(n_log), k, X, X0, OUT, XF, live, wl[5][V_FLAG]) == 0:
            return
        if some and states:
            _table_rows(REF[2 * k], TAUD[2 * k], EFF[2 * k], BIAS[2 * k], TI, ref, taud, eff, bias)
            _controller_step(law, PT, PN, CP, IP, ref, XM, XS, KC, wl, L, SO, PD, upd, X)
        for stage in range(1, 4):
            j = 2 * k + (2 if stage == 3 else 1)
            _stage_state(SO, k, stage, X, KS[stage - 1], XS, Sp[S_A], Sp[S_T])
            _table_rows(REF[j], TAUD[j], EFF[j], BIAS[j], TI, ref, taud, eff, bias)
            plant_rhs(PT, SO, eff, bias, taud, XS, KS[stage], wp, U)
        _table_rows(REF[2 * k + 2], TAUD[2 * k + 2], EFF[2 * k + 2], BIAS[2 * k + 2], TI, ref,
                    taud, eff, bias)  # fmt: skip
        _advance(X, KS, SO, wp[5][V_XE], ref, Sp[S_BIG], Sp[S_W], stop)
        if _retire(stop, np.int64(n_log), k + 1, X, X0, OUT, XF, live, wl[5][V_FLAG]) == 0:
            return


@_jit(**_INNER)
def _workspace(n, d, w, B):  # type: ignore[no-untyped-def]
    """A lockstep workspace ``(Kt, Mt, Kn, Mn, R, V, S)`` of B lanes."""
    return (
        np.zeros((K_ROWS, d, B)), np.zeros((M_SLOTS, d, d, B)), np.zeros((K_ROWS, d, B)),
        np.zeros((M_SLOTS, d, d, B)), np.zeros((R_SLOTS, n, n, B)),
        np.zeros((V_LANE_ROWS, w, B)), np.zeros((S_ROWS, B)),
    )  # fmt: skip


@_jit(**_SEQ)
def _run(law, PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, p_inputs, lo, LOG, OUT, XF, PD, NZ, RES, smp):  # type: ignore[no-untyped-def]  # fmt: skip
    """:func:`run` under the control law ``law``."""
    n = (PT.shape[0] - 4) // 4
    d = 3 + n
    N, B = X0.shape
    w = max(3 + n, L, p_inputs, 3)
    nb = 2
    for b in range(B):
        nb = max(nb, PD[1, b] // PD[0, b] + 2)

    owners = (
        _workspace(n, d, w, B), _workspace(n, d, w, B), np.zeros((4, N, B)), np.zeros((4, N, B)), X0.copy(),
        np.zeros((N, B)), np.zeros((N, B)),
        (np.zeros((R_SLOTS, n, n, B)), np.zeros((V_ROWS, w, B)), np.zeros((len(_SC), B))),
        np.zeros((nb, n, B)), np.zeros((n, B)), np.zeros((n, B)), np.ones(B, dtype=np.int64),
        np.empty(B, dtype=np.int64), np.zeros(B, dtype=np.int64),
        (np.zeros((4, 2, B)), np.zeros((n, B)), np.zeros((n, B)), np.zeros((n, B))),
        (np.empty(N), np.empty(N), np.empty((4, 2)), np.empty(n), np.zeros((V_ROWS, w)),
         np.zeros((R_SLOTS, n, n)), np.zeros((V_ROWS, w)), np.zeros(len(_SC)), np.empty(n),
         np.empty(n), np.empty(LOG.shape[1]), np.zeros((V_ROWS, w))),
    )  # fmt: skip
    bufs = borrowed(owners)
    PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, lo, LOG, OUT, XF, PD, NZ, RES, smp = (
        borrowed((PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, lo, LOG, OUT, XF, PD, NZ,
                  RES, smp))
    )  # fmt: skip
    _integrate(
        law, PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, lo, LOG,
        OUT, XF, PD, NZ, RES, smp, bufs,
    )  # fmt: skip
    release(owners)


@_jit(**_OPTS)
def _run_exact(PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, p_inputs, lo, LOG, OUT, XF, PD, NZ, RES, smp):  # type: ignore[no-untyped-def]  # fmt: skip
    """:func:`run` for the CNN L2 law, option A."""
    _run(
        _cnn_law_exact, PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every,
        L, p_inputs, lo, LOG, OUT, XF, PD, NZ, RES, smp,
    )  # fmt: skip


@_jit(**_OPTS)
def _run_filter(PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, p_inputs, lo, LOG, OUT, XF, PD, NZ, RES, smp):  # type: ignore[no-untyped-def]  # fmt: skip
    """:func:`run` for the CNN L2 law, option B (the command filter)."""
    _run(
        _cnn_law_filter, PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every,
        L, p_inputs, lo, LOG, OUT, XF, PD, NZ, RES, smp,
    )  # fmt: skip


@_jit(**_OPTS)
def _run_baseline(PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, p_inputs, lo, LOG, OUT, XF, PD, NZ, RES, smp):  # type: ignore[no-untyped-def]  # fmt: skip
    """:func:`run` for the baselines."""
    _run(
        _baseline_law, PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every,
        L, p_inputs, lo, LOG, OUT, XF, PD, NZ, RES, smp,
    )  # fmt: skip


def run(  # type: ignore[no-untyped-def]
    PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, X0, n_steps, log_every, L, p_inputs, lo, LOG, OUT,
    XF, TI, PD, NZ, RES, smp,
):  # fmt: skip
    """Integrate B sampled closed loops in lockstep (layouts in the module docstring); lane b
    gets what ``_sampled.run`` returns for run b (``OUT[:, b]``, ``XF[:, b]``, its log rows).
    The built-in controllers only: each family is a kernel of its own."""
    if CP[CP_KIND, 0] != 0.0:
        kernel = _run_baseline
    else:
        kernel = _run_filter if CP[CP_FILTER, 0] != 0.0 else _run_exact
    kernel(
        PT, PN, CP, IP, SO, REF, TAUD, EFF, BIAS, TI, X0, n_steps, log_every, L, p_inputs, lo,
        LOG, OUT, XF, PD, NZ, RES, smp,
    )  # fmt: skip
