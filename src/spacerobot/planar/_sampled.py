"""Compiled sampled-data closed loop of the planar engine: the controller at its own rate.

The plant (true model) is integrated with fixed-step RK4 under a torque held between
updates; the controller runs every ``P`` steps on the measurement (the true state plus seeded
noise, quantised), and its command reaches the joints ``D`` steps later. The semantics are those
of :mod:`spacerobot.simulation.sampling`; the pieces are the continuous loop's own
(:func:`spacerobot.planar._loop.law_at`, ``_actuate``, ``forward_dynamics_from_kin``,
``_log_row``), so a sampled run computes what the continuous one computes, at other times.

Kernels
-------
:func:`run` integrates a whole run of a built-in controller. The loop a controller written in
Python runs (:class:`spacerobot.simulation.stepper.Stepper`) is the same one cut at the
controller: :func:`observe` measures at a sample (and the nominal model there), and
:func:`advance` integrates the plant between two updates under a given held torque, logging as
:func:`run` does.

Layouts
-------
``smp`` (int64): ``[P, D, log offset of tau_applied, of q_measured, of qd_measured]``.
``NZ`` (samples, 2 d): the noise of each sample, already scaled by its sigma (rows in the
order of the state ``[q, qd]``); ``RES`` (2 d,): the quantisation resolutions (0: none).
``rec`` = ``(Rr, Vr, sc)``: the reduced model and vector rows of the last update's first law
evaluation, and its scalars ``sc = [|det J_G0|, f1_hat (2), s_hat (2)]``, from which the log
rows of the period are written.

Glossary
--------
x     : the augmented true state ``[q, qd, controller states]``; xm: the measured one (the
        controller states are the controller's own, exact).
u     : the torque applied to the joints now;  cmd: the last command computed.

References
----------
Design notes (``docs/design.md``), section 2.9 (sampled-data control).
"""

from __future__ import annotations

import numpy as np
from numba import cfunc

from spacerobot.control.user import signature
from spacerobot.planar._kernels import borrowed, forward_dynamics_from_kin, n_of, release
from spacerobot.planar._loop import (
    _INNER,
    _OPTS,
    R_J0,
    R_M0,
    R_SLOTS,
    V_C0,
    V_FLAG,
    V_QDD,
    V_ROWS,
    V_TAU,
    V_TAUA,
    V_TAUM,
    V_XDOT,
    V_XE,
    _actuate,
    _advance,
    _inverse_gram,
    _jit,
    _log_row,
    _measure,
    _nominal_model,
    base_states,
    based_rates,
    cl_workspace,
    law_at,
    log_base,
)
from spacerobot.planar.layout import CP_KIND, CP_SIZE
from spacerobot.simulation._shared import (
    SO_DIV_STATE,
    SO_DIV_Z1,
    SO_DT,
    SO_LIMIT_ABORT,
    SO_SING,
    SO_TAU_LIMIT,
    ST_CONTROLLER,
    ST_DIV,
    ST_LIMIT,
    ST_NAN,
    ST_OK,
    ST_SING,
)

#: The signature of a compiled user controller's function (see
#: :func:`spacerobot.control.user.compiled_controller`): ``(t, q, qd, x, xd, ref, J, M, c,
#: params, state, tau)``, writing tau.
USER_SIGNATURE = signature()
# how a run's torque is made: the built-in law, a compiled user function at the updates, or
# one at every RK4 stage (continuous)
MODE_BUILTIN, MODE_USER, MODE_USER_CONTINUOUS = 0, 1, 2

# slots of ``smp``
SMP_P, SMP_D, SMP_TAUA, SMP_QM, SMP_QDM = range(5)
SMP_SIZE = 5
# the scalars of a record
SC_MANIP, SC_F10, SC_F11, SC_S0, SC_S1 = range(5)
SC_SIZE = 5
#: The plant rows of V a log row takes from the plant's evaluation (the rest from the record).
PLANT_ROWS = (V_XE, V_XDOT, V_TAUM, V_QDD)


def _nothing(t, q, qd, x, xd, ref, J, M, c, params, state, tau):  # type: ignore[no-untyped-def]
    """The user function of a built-in controller's run: never called."""


#: A compiled user function of the right type for the runs that have none.
NO_USER_FUNCTION = cfunc(USER_SIGNATURE, cache=True)(_nothing)


@_jit(**_INNER)
def user_law(ufn, pt, pn, cp, x, t, ref, params, state, ws):  # type: ignore[no-untyped-def]
    """A compiled user controller at the augmented state x: the measurement and the nominal
    reduced model as for the built-in laws (of the arm on the held base where ``cp`` ends with
    the free base coordinates), then ``ufn`` writes the command into V[V_TAU]. Returns
    ``(|det J_G0|, whether the command is finite)``."""
    Kt, Kn, Mn, R, V = ws[0], ws[2], ws[3], ws[4], ws[5]
    n = n_of(pt)
    d = 3 + n
    q = x[:d]
    qd = x[d : 2 * d]
    _measure(pt, q, qd, Kt, V)
    _nominal_model(pt, pn, q, qd[3:], Kt, Kn, Mn, R, V, cp[CP_SIZE:])
    manip = _inverse_gram(R[R_J0])[3]
    tau = V[V_TAU][:n]
    for k in range(n):
        tau[k] = 0.0
    ufn(t, q, qd, V[V_XE][:2], V[V_XDOT][:2], ref[:3], R[R_J0][:2], R[R_M0], V[V_C0][:n],
        params, state, tau)  # fmt: skip
    finite = True
    for k in range(n):
        if not np.isfinite(tau[k]):
            finite = False
    return manip, finite


@_jit(**_INNER)
def measured_into(x, nz, res, xm):  # type: ignore[no-untyped-def]
    """xm = x with its plant part [q, qd] measured: ``quantize(x + nz)`` per coordinate
    (resolution 0: not quantised); the controller states are copied."""
    m = nz.shape[0]
    for i in range(m):
        v = x[i] + nz[i]
        r = res[i]
        xm[i] = r * np.floor(v / r + 0.5) if r > 0.0 else v
    for i in range(m, x.shape[0]):
        xm[i] = x[i]


@_jit(**_INNER)
def _record(ws, rec, manip, f10, f11, s0, s1):  # type: ignore[no-untyped-def]
    """Copy the reduced model and the vector rows of ``ws`` into ``rec``, with the scalars."""
    R, V = ws[4], ws[5]
    Rr, Vr, sc = rec
    for i in range(R.shape[0]):
        for j in range(R.shape[1]):
            for k in range(R.shape[2]):
                Rr[i, j, k] = R[i, j, k]
    for i in range(V.shape[0]):
        for j in range(V.shape[1]):
            Vr[i, j] = V[i, j]
    sc[SC_MANIP] = manip
    sc[SC_F10] = f10
    sc[SC_F11] = f11
    sc[SC_S0] = s0
    sc[SC_S1] = s1


@_jit(**_INNER)
def _saturate(so, V):  # type: ignore[no-untyped-def]
    """Clip the command V[V_TAU] to the torque limit, raising V[V_FLAG] where it met it."""
    lim = so[SO_TAU_LIMIT]
    tau = V[V_TAU]
    for k in range(tau.shape[0]):
        if abs(tau[k]) > lim:
            V[V_FLAG, 0] = 1.0
            tau[k] = lim if tau[k] > 0 else -lim


@_jit(inline="always", **_INNER)
def plant_at(pt, so, ba, eff, bias, taud, x, dx, ws, u):  # type: ignore[no-untyped-def]
    """The plant's rates at x under the held torque u: the true kinematics and tool motion
    (into V, for the log and the divergence check), the actuators (faults, disturbance), the
    forward dynamics; dx = [qd, qdd, 0 (the controller states hold)]."""
    Kt, Mt, V = ws[0], ws[1], ws[5]
    n = n_of(pt)
    d = 3 + n
    q = x[:d]
    qd = x[d : 2 * d]
    _measure(pt, q, qd, Kt, V)
    tau = V[V_TAU]
    for k in range(n):
        tau[k] = u[k]
    _actuate(so, eff, bias, taud, V)  # u is within the limit already: the same u
    qdd = V[V_QDD]
    forward_dynamics_from_kin(pt, qd, V[V_TAUA], qdd, Kt, Mt)
    for i in range(2 * d, x.shape[0]):
        dx[i] = 0.0
    if ba is not None:  # the base controller runs continuously, on the held command
        based_rates(ba, x, dx, u, qdd, Mt)
    for i in range(d):
        dx[i] = qd[i]
        dx[d + i] = qdd[i]


@_jit(**_INNER)
def log_sampled(n, L, t, x, xm, ref, taud, V, rec, cmd, u, lo, smp, row, cnn, Vl):  # type: ignore[no-untyped-def]
    """One log row: the plant's true values (the vector rows V, just evaluated at x), the
    last update's controller values (``rec``), the command, the applied torque and the
    measurement (``Vl``: scratch rows)."""
    Rr, Vr, sc = rec
    d = 3 + n
    for i in range(Vr.shape[0]):
        for j in range(Vr.shape[1]):
            Vl[i, j] = Vr[i, j]
    for r in PLANT_ROWS:
        for j in range(V.shape[1]):
            Vl[r, j] = V[r, j]
    for k in range(n):
        Vl[V_TAU, k] = cmd[k]
    _log_row(
        n, L, t, x, ref, taud, Rr, Vl, lo, row, sc[SC_F10], sc[SC_F11], sc[SC_S0], sc[SC_S1],
        sc[SC_MANIP], cnn,
    )  # fmt: skip
    for k in range(n):
        row[smp[SMP_TAUA] + k] = u[k]
    for i in range(d):
        row[smp[SMP_QM] + i] = xm[i]
        row[smp[SMP_QDM] + i] = xm[d + i]


@_jit(**_INNER)
def _controller_step(pt, pn, cp, ip, ref, xm, ws, KC, xs, L, T):  # type: ignore[no-untyped-def]
    """c_{k+1} = c_k + T/6 (k1 + 2 k2 + 2 k3 + k4) with the measurement and the reference
    held (k1 in KC[0], from the update's first law evaluation), into xm's controller part."""
    d = 3 + n_of(pt)
    N = xm.shape[0]
    for i in range(N):
        xs[i] = xm[i]
    for stage in range(1, 4):
        a = T if stage == 3 else 0.5 * T
        for i in range(2 * d, N):
            xs[i] = xm[i] + a * KC[stage - 1, i]
        law_at(pt, pn, cp, ip, ref, xs, KC[stage], ws, L)
    for i in range(2 * d, N):
        xm[i] += T / 6.0 * (KC[0, i] + 2.0 * KC[1, i] + 2.0 * KC[2, i] + KC[3, i])


@_jit(**_INNER)
def _sample_status(manip, so, V):  # type: ignore[no-untyped-def]
    """After an update: ST_SING (or ST_NAN) below the singularity threshold, ST_LIMIT when
    the command met an aborting torque limit, else -1."""
    if not (manip >= so[SO_SING]):
        return ST_SING if manip == manip else ST_NAN
    if V[V_FLAG, 0] != 0.0 and so[SO_LIMIT_ABORT] != 0.0:
        return ST_LIMIT
    return -1


@_jit(**_INNER)
def _first_stage(pt, so, ba, REF, TAUD, EFF, BIAS, x, k, u, cmd, xm, rec, lo, smp, LOG, n_log, log_every, ws, KS, Vl, L, cnn):  # type: ignore[no-untyped-def]  # fmt: skip
    """The plant's first RK4 stage of step k (into KS[0]) and, every ``log_every`` steps,
    the log row; returns the rows logged."""
    n = n_of(pt)
    j = 2 * k
    plant_at(pt, so, ba, EFF[j], BIAS[j], TAUD[j], x, KS[0], ws, u)
    if k % log_every == 0:
        log_sampled(
            n, L, k * so[SO_DT], x, xm, REF[j], TAUD[j], ws[5], rec, cmd, u, lo, smp,
            LOG[n_log], cnn, Vl,
        )  # fmt: skip
        if ba is not None:  # the base groups, evaluated again at x for the row
            w, bc = based_rates(ba, x, np.zeros(x.shape[0]), u, ws[5][V_QDD][: 3 + n].copy(),
                                ws[1])  # fmt: skip
            log_base(LOG[n_log], lo, x, w, bc, base_states(ba))
        return n_log + 1
    return n_log


@_jit(**_INNER)
def _other_stages(pt, so, ba, REF, TAUD, EFF, BIAS, x, k, u, ws, KS, xs, user):  # type: ignore[no-untyped-def]
    """RK4 stages 2 to 4 of step k under u, the step, and its checks: ST_NAN, ST_DIV or -1.

    ``user``: None, or ``(ufn, pn, cp, params, state, wl, us, continuous)``; with
    ``continuous``, the user function sets the torque of each stage (into us) from the stage
    state, as a continuous law does.
    """
    N = x.shape[0]
    dt = so[SO_DT]
    for stage in range(1, 4):
        a = dt if stage == 3 else 0.5 * dt
        j = 2 * k + (2 if stage == 3 else 1)
        for i in range(N):
            xs[i] = x[i] + a * KS[stage - 1, i]
        torque = u
        if user is not None:
            ufn, pn, cp, params, state, wl, us, continuous = user
            if continuous:
                user_law(ufn, pt, pn, cp, xs, k * dt + a, REF[j], params, state, wl)
                _saturate(so, wl[5])
                for i in range(us.shape[0]):
                    us[i] = wl[5][V_TAU, i]
                torque = us
        plant_at(pt, so, ba, EFF[j], BIAS[j], TAUD[j], xs, KS[stage], ws, torque)
    big = _advance(x, dt, KS)
    if big != big:
        return ST_NAN
    xe = ws[5][V_XE]  # from the last stage
    z = 0.0
    for c in range(2):
        z += (xe[c] - REF[2 * k + 2, 0, c]) ** 2
    if big > so[SO_DIV_STATE] or np.sqrt(z) > so[SO_DIV_Z1]:
        return ST_DIV
    return -1


@_jit(**_INNER)
def _buffers(n, L, p_inputs, N, n_buffer, row_width):  # type: ignore[no-untyped-def]
    """The arrays of a sampled run: the law's and the plant's workspaces, the stage
    derivatives of the plant (KS) and of the controller (KC), the measured and a stage state,
    the record, the log scratch rows, the command buffer, the applied and the last command,
    and a spare log row."""
    wl = cl_workspace(n, L, p_inputs)
    wp = cl_workspace(n, L, p_inputs)
    w = wl[5].shape[1]
    rec = (np.zeros((R_SLOTS, n, n)), np.zeros((V_ROWS, w)), np.zeros(SC_SIZE))
    return (
        wl, wp, np.zeros((5, N)), np.zeros((4, N)), np.zeros(N), np.zeros(N), rec,
        np.zeros((V_ROWS, w)), np.zeros((n_buffer, n)), np.zeros(n), np.zeros(n),
        np.zeros(row_width),
    )  # fmt: skip


@_jit(**_INNER)
def _update(pt, pn, cp, ip, so, ref, t, xm, wl, KC, rec, L, ufn, params, state, mode):  # type: ignore[no-untyped-def]
    """One controller update at the measured augmented state xm: the command (the built-in
    law at the controller states c_k, or the user function), saturated, into wl's V[V_TAU]
    and recorded for the log. Returns the update's status (-1: go on)."""
    V = wl[5]
    if mode == MODE_BUILTIN:
        manip, f10, f11, s0, s1 = law_at(pt, pn, cp, ip, ref, xm, KC[0], wl, L)
        finite = True
    else:
        manip, finite = user_law(ufn, pt, pn, cp, xm, t, ref, params, state, wl)
        f10 = f11 = s0 = s1 = 0.0
    _saturate(so, V)
    _record(wl, rec, manip, f10, f11, s0, s1)
    if not finite:
        return ST_CONTROLLER
    return _sample_status(manip, so, V)


@_jit(**_OPTS)
def run(pt, pn, cp, ip, so, ba, REF, TAUD, EFF, BIAS, x0, n_steps, log_every, L, p_inputs, lo, LOG, smp, NZ, RES, ufn, params, state0, mode):  # type: ignore[no-untyped-def]  # fmt: skip
    """Integrate a sampled run; returns (status, rows logged, steps done, x), as
    :func:`spacerobot.planar._loop.run` does.

    At every step k: if k is a multiple of P, an update (the measurement of x with noise row
    k/P, the command of the built-in law or of the user function ``ufn`` (``mode``), saturated
    and buffered, the status); the torque applied from step k is the command of the update D
    steps ago (zero before the first arrives); the plant's first stage and the log row; then
    the built-in controller states' update over the period, and the plant's other stages and
    the step. In ``MODE_USER_CONTINUOUS`` (P = 1, D = 0, no noise) the user function also sets
    the torque of the other stages. ``params`` and ``state0``: the user function's parameters
    and initial states (updated in a copy at each update).
    """
    n = n_of(pt)
    d = 3 + n
    N = x0.shape[0]
    P, D = smp[SMP_P], smp[SMP_D]
    T = P * so[SO_DT]
    nb = D // P + 2  # commands computed but not yet applied, and the one applied
    x = x0.copy()
    state = state0.copy()
    owners = (_buffers(n, L, p_inputs, N, nb, LOG.shape[1]), np.zeros(n))
    (wl, wp, KS, KC, xm, xs, rec, Vl, CMD, u, cmd, _), us = borrowed(owners)
    xb, sb = borrowed((x, state))
    pt, pn, cp, ip, so, REF, TAUD, EFF, BIAS, lo, LOG, smp, NZ, RES, params = borrowed(
        (pt, pn, cp, ip, so, REF, TAUD, EFF, BIAS, lo, LOG, smp, NZ, RES, params)
    )
    user = (ufn, pn, cp, params, sb, wl, us, mode == MODE_USER_CONTINUOUS)
    cnn = mode == MODE_BUILTIN and cp[CP_KIND] == 0.0
    n_log = 0
    status = ST_OK
    k = 0
    for k in range(n_steps + 1):
        stop = -1
        if k % P == 0:
            jj = k // P
            measured_into(xb, NZ[jj], RES, xm)
            stop = _update(
                pt, pn, cp, ip, so, REF[2 * k], k * so[SO_DT], xm, wl, KC, rec, L, ufn, params,
                sb, mode,
            )  # fmt: skip
            for i in range(n):
                cmd[i] = wl[5][V_TAU, i]
                CMD[jj % nb, i] = cmd[i]
        if k >= D and (k - D) % P == 0:
            for i in range(n):
                u[i] = CMD[((k - D) // P) % nb, i]
        n_log = _first_stage(
            pt, so, ba, REF, TAUD, EFF, BIAS, xb, k, u, cmd, xm, rec, lo, smp, LOG, n_log,
            log_every, wp, KS, Vl, L, cnn,
        )  # fmt: skip
        if stop < 0 and k == n_steps:
            stop = ST_OK
        if stop >= 0:
            status = stop
            break
        if k % P == 0 and N - base_states(ba) > 2 * d and mode == MODE_BUILTIN:
            _controller_step(pt, pn, cp, ip, REF[2 * k], xm, wl, KC, xs, L, T)
            for i in range(2 * d, N):
                xb[i] = xm[i]
        stop = _other_stages(pt, so, ba, REF, TAUD, EFF, BIAS, xb, k, u, wp, KS, xs, user)
        if stop >= 0:
            status = stop
            k += 1
            break
    release(owners)
    return status, n_log, k, x


# --------------------------------------------------------------------------- the Python loop


@_jit(**_OPTS)
def buffers(n, L, p_inputs, N, n_buffer, row_width):  # type: ignore[no-untyped-def]
    """:func:`_buffers`, for a loop driven from Python."""
    return _buffers(n, L, p_inputs, N, n_buffer, row_width)


@_jit(**_OPTS)
def observe(pt, pn, cp, x, nz, res, xm, ws, rec):  # type: ignore[no-untyped-def]
    """A sample for a controller written in Python: the measured augmented state into xm,
    the tool's position and velocity from it, and the nominal model there (recorded in
    ``rec`` for the log rows of the period; no law values). Returns ``(x_tool (2,),
    xdot_tool (2,), |det J_G0|)``."""
    Kt, Kn, Mn, R, V = ws[0], ws[2], ws[3], ws[4], ws[5]
    n = n_of(pt)
    d = 3 + n
    measured_into(x, nz, res, xm)
    q = xm[:d]
    qd = xm[d : 2 * d]
    _measure(pt, q, qd, Kt, V)
    _nominal_model(pt, pn, q, qd[3:], Kt, Kn, Mn, R, V, cp[CP_SIZE:])
    manip = _inverse_gram(R[R_J0])[3]
    _record(ws, rec, manip, 0.0, 0.0, 0.0, 0.0)
    return V[V_XE][:2].copy(), V[V_XDOT][:2].copy(), manip


@_jit(**_OPTS)
def builtin_update(pt, pn, cp, ip, so, ba, ref, xm, wl, KC, xs, rec, L, T):  # type: ignore[no-untyped-def]
    """A built-in controller's update at the measured state xm, for a loop driven from
    Python: as :func:`run`'s (the command, saturated, recorded for the log), then its states
    over the period into xm's controller part. Returns ``(command (n,), status)``, status -1
    to go on."""
    n = n_of(pt)
    d = 3 + n
    V = wl[5]
    manip, f10, f11, s0, s1 = law_at(pt, pn, cp, ip, ref, xm, KC[0], wl, L)
    _saturate(so, V)
    _record(wl, rec, manip, f10, f11, s0, s1)
    stop = _sample_status(manip, so, V)
    cmd = V[V_TAU][:n].copy()
    if xm.shape[0] - base_states(ba) > 2 * d:
        _controller_step(pt, pn, cp, ip, ref, xm, wl, KC, xs, L, T)
    return cmd, stop


@_jit(**_OPTS)
def advance(pt, so, ba, REF, TAUD, EFF, BIAS, x, k0, k1, n_steps, u, cmd, xm, rec, lo, smp, LOG, n_log, log_every, wp, KS, xs, Vl, L, commit, cnn):  # type: ignore[no-untyped-def]  # fmt: skip
    """Integrate steps k0 .. k1 - 1 of the plant under the held torque u, logging as
    :func:`run` does (the controller values of ``rec``, from :func:`observe`); the step
    ``n_steps`` is the last (its first stage and log row only). With ``commit``, the
    controller states of xm (a built-in controller's, updated over the period) replace x's
    after the first stage of step k0, as :func:`run` orders it; ``cnn``: the log shows the
    CNN law's values of the record. Returns ``(status, rows
    logged, steps done)``, status -1 while the run goes on."""
    k = k0
    d = 3 + n_of(pt)
    for k in range(k0, k1):
        n_log = _first_stage(
            pt, so, ba, REF, TAUD, EFF, BIAS, x, k, u, cmd, xm, rec, lo, smp, LOG, n_log,
            log_every, wp, KS, Vl, L, cnn,
        )  # fmt: skip
        if k == n_steps:
            return ST_OK, n_log, k
        if commit and k == k0:
            for i in range(2 * d, x.shape[0]):
                x[i] = xm[i]
        stop = _other_stages(pt, so, ba, REF, TAUD, EFF, BIAS, x, k, u, wp, KS, xs, None)
        if stop >= 0:
            return stop, n_log, k + 1
    return -1, n_log, k1
