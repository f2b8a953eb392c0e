"""Compiled sampled-data closed loop of the spatial engine: the controller at its own rate.

The spatial twin of :mod:`spacerobot.planar._sampled`, with the same semantics
(:mod:`spacerobot.simulation.sampling`) and the same cut: :func:`run` integrates a whole run
of a built-in or compiled user controller; :func:`observe` and :func:`advance` are the loop a
controller written in Python runs, measured at each update and integrated between updates
under a held torque. The pieces are the continuous loop's own
(:func:`spacerobot.spatial._loop.law_at`, ``measure``, ``nominal_model``, ``_plant_rate``,
``_log_row``); the base quaternion is renormalised after every step, as there.

The measurement of the base attitude turns the true quaternion by the rotation vector of its
noise, in the base frame: ``quat_m = quat (x) exp(r / 2)``; its position, the joints and the
velocities get their noise added. Quantisation applies to the position of the base (not its
attitude), the joints and the velocities.

Layouts
-------
``smp`` (int64): ``[P, D, log offset of tau_applied, of q_measured, of qd_measured]``.
``NZ`` (samples, 12 + 2 n): each update's noise, scaled by its sigma, in the order base
position (3), base rotation vector (3), joints (n), base twist (6), joint rates (n); ``RES``
(12 + 2 n,): the resolutions in that order (0: none; the rotation's are 0).
A record ``rec`` = ``(R, sc)`` keeps what the log rows of a period show of the last update:
the rows of ``R`` (``RC_*``: tau, z2, qbar, qbar_dot, f2_hat of width n; s_hat, f1_hat of
width m) and ``J0`` in ``Jr``, with ``sc = [sigma_min]``.

References
----------
Design notes (``docs/design.md``), section 2.9 (sampled-data control).
"""

from __future__ import annotations

import numpy as np
from numba import cfunc, njit

from spacerobot.control.user import signature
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
from spacerobot.spatial import _kernels as _k
from spacerobot.spatial._loop import (
    _OPTS,
    _all_finite,
    _desired,
    _log_row,
    _matvec,
    _plant_rate,
    _renormalise,
    _saturate,
    base_plant_rate,
    base_states,
    law_at,
    log_base,
    measure,
    nominal_model,
    sigma_min,
)
from spacerobot.spatial.layout import TK_DIM

USER_SIGNATURE = signature()
MODE_BUILTIN, MODE_USER, MODE_USER_CONTINUOUS = 0, 1, 2
SMP_P, SMP_D, SMP_TAUA, SMP_QM, SMP_QDM = range(5)
SMP_SIZE = 5
# rows of the record R (n wide: tau, z2, qbar, qbar_dot, f2_hat; m wide: s_hat, f1_hat)
RC_TAU, RC_Z2, RC_QBAR, RC_QBD, RC_F2H, RC_SHAT, RC_F1H = range(7)
RC_ROWS = 7


def _nothing(t, q, qd, x, xd, ref, J, M, c, params, state, tau):  # type: ignore[no-untyped-def]
    """The user function of a built-in controller's run: never called."""


#: A compiled user function of the right type for the runs that have none.
NO_USER_FUNCTION = cfunc(USER_SIGNATURE, cache=True)(_nothing)


@njit(**_OPTS)
def _quantized(v, r):  # type: ignore[no-untyped-def]
    return r * np.floor(v / r + 0.5) if r > 0.0 else v


@njit(**_OPTS)
def measured_into(x, nz, res, xm, n):  # type: ignore[no-untyped-def]
    """xm = x measured (see the module docstring); the controller states are copied."""
    for i in range(3):
        xm[i] = _quantized(x[i] + nz[i], res[i])
    rx, ry, rz = nz[3], nz[4], nz[5]
    th = np.sqrt(rx * rx + ry * ry + rz * rz)
    if th > 0.0:  # quat (x) [sin(th/2) r/th, cos(th/2)], quaternions (x, y, z, w)
        s = np.sin(0.5 * th) / th
        bx, by, bz, bw = rx * s, ry * s, rz * s, np.cos(0.5 * th)
        ax, ay, az, aw = x[3], x[4], x[5], x[6]
        xm[3] = aw * bx + ax * bw + ay * bz - az * by
        xm[4] = aw * by - ax * bz + ay * bw + az * bx
        xm[5] = aw * bz + ax * by - ay * bx + az * bw
        xm[6] = aw * bw - ax * bx - ay * by - az * bz
    else:
        for i in range(3, 7):
            xm[i] = x[i]
    for i in range(n):
        xm[7 + i] = _quantized(x[7 + i] + nz[6 + i], res[6 + i])
    o = 7 + n
    for i in range(6 + n):
        xm[o + i] = _quantized(x[o + i] + nz[6 + n + i], res[6 + n + i])
    for i in range(13 + 2 * n, x.shape[0]):
        xm[i] = x[i]


@njit(**_OPTS)
def user_law(ufn, pt, pn, tk, x, t, ref, params, state):  # type: ignore[no-untyped-def]
    """A compiled user controller at x: the measurement and the nominal reduced model, then
    ``ufn`` writes the command. Returns ``(tau, sigma_min, J0, finite)``."""
    n = _k.n_coordinates(pt[0], pt[3])
    q, v = x[: n + 7], x[n + 7 : 13 + 2 * n]
    xs, xsd, _, _ = measure(pt, tk, q, v)
    J, M0, c0 = nominal_model(pn, tk, q, v)
    tau = np.zeros(n)
    ufn(t, q, v, xs, xsd, np.ascontiguousarray(ref[:3]), J, M0, c0, params, state, tau)
    return tau, sigma_min(J), J, _all_finite(tau)


@njit(**_OPTS)
def _update(pt, pn, tk, cp, ip, so, ref, t, xm, dx, L, ufn, params, state, mode, rec, Jr):  # type: ignore[no-untyped-def]
    """One controller update at the measured state xm: the command (built-in law or user
    function), saturated, recorded for the log (``rec``, ``Jr``); the built-in law's state
    rates into dx. Returns ``(tau, status)``, status -1 to go on."""
    m = int(tk[TK_DIM])
    if mode == MODE_BUILTIN:
        ok, sig, tau, z2, qbar, qbd, s_hat, f1h, f2h, J, _, _, _, _ = law_at(
            pt, pn, tk, cp, ip, so, ref, xm, dx, L
        )
        finite = True
    else:
        tau, sig, J, finite = user_law(ufn, pt, pn, tk, xm, t, ref, params, state)
        ok = sig >= so[SO_SING]
        z2 = qbar = qbd = f2h = np.zeros(tau.shape[0])
        s_hat = f1h = np.zeros(m)
    return tau, _recorded(so, ok, sig, finite, (tau, z2, qbar, qbd, f2h, s_hat, f1h), J, rec, Jr)


@njit(**_OPTS)
def _recorded(so, ok, sig, finite, rows, J, rec, Jr):  # type: ignore[no-untyped-def]
    """Saturate an update's command (``rows[0]``), record its values (the rows ``RC_*``,
    J0, sigma_min) for the log, and return its status: ST_CONTROLLER, ST_SING (ST_NAN),
    ST_LIMIT or -1."""
    R, sc = rec
    hit = _saturate(rows[0], so[SO_TAU_LIMIT])
    for j, row in enumerate(rows):
        for i in range(row.shape[0]):
            R[j, i] = row[i]
    for i in range(J.shape[0]):
        for j in range(J.shape[1]):
            Jr[i, j] = J[i, j]
    sc[0] = sig
    if not finite:
        return ST_CONTROLLER
    if not ok:
        return ST_SING if sig == sig else ST_NAN
    if hit and so[SO_LIMIT_ABORT] != 0.0:
        return ST_LIMIT
    return -1


@njit(**_OPTS)
def _controller_step(pt, pn, tk, cp, ip, so, ref, xm, KC, xs, L, T, n):  # type: ignore[no-untyped-def]
    """c_{k+1} = c_k + T/6 (k1 + 2 k2 + 2 k3 + k4), the measurement and the reference held
    (k1 in KC[0] from the update), into xm's controller part."""
    N = xm.shape[0]
    o = 13 + 2 * n
    for i in range(N):
        xs[i] = xm[i]
    for stage in range(1, 4):
        a = T if stage == 3 else 0.5 * T
        for i in range(o, N):
            xs[i] = xm[i] + a * KC[stage - 1, i]
        law_at(pt, pn, tk, cp, ip, so, ref, xs, KC[stage], L)
    for i in range(o, N):
        xm[i] += T / 6.0 * (KC[0, i] + 2.0 * KC[1, i] + 2.0 * KC[2, i] + KC[3, i])


@njit(**_OPTS)
def plant_at(pt, pn, so, ba, eff, bias, taud, x, dx, u, n):  # type: ignore[no-untyped-def]
    """The plant's rates at x under the held torque u (faults, disturbance), and the base
    actuators' where the base is actuated (their controller runs continuously, on the held
    command u); the controller states hold. Returns the actuators' output tau_m, or zeros for
    a non-finite state (then False)."""
    if not _all_finite(x[: 13 + 2 * n]):
        return np.zeros(n), False
    taum = eff * u + bias
    dx[13 + 2 * n :] = 0.0
    if ba is not None:
        base_plant_rate(pt, pn, ba, x, dx, u, taum + taud, n)
    else:
        _plant_rate(pt, x[: n + 7], x[n + 7 : 13 + 2 * n], taum + taud, dx[: n + 7],
                    dx[n + 7 : 13 + 2 * n])  # fmt: skip
    return taum, True


@njit(**_OPTS)
def _first_stage(pt, pn, tk, so, ba, REF, TAUD, EFF, BIAS, x, k, u, xm, rec, Jr, lo, smp, LOG, n_log, log_every, KS, L, n):  # type: ignore[no-untyped-def]  # fmt: skip
    """The plant's first stage of step k into KS[0] and, every ``log_every`` steps, the log
    row. Returns ``(rows logged, status)``: ST_NAN, ST_DIV or -1."""
    j = 2 * k
    taum, finite = plant_at(pt, pn, so, ba, EFF[j], BIAS[j], TAUD[j], x, KS[0], u, n)
    if not finite:
        return n_log, ST_NAN
    m = int(tk[TK_DIM])
    q, v = x[: n + 7], x[n + 7 : 13 + 2 * n]
    xs, xsd, p, e_att = measure(pt, tk, q, v)
    ref = REF[j]
    if k % log_every == 0:
        R, sc = rec
        o1 = 13 + 2 * n
        W1 = x[o1 : o1 + L * m].reshape((L, m))
        W2 = x[o1 + L * m : o1 + L * m + L * n].reshape((L, n))
        z1 = xs - _desired(ref, m)[0]
        f1 = xsd - _matvec(Jr, v[6:])
        series = (q, v, p, xsd[:3], ref[0], ref[1], z1, R[RC_Z2, :n], R[RC_TAU, :n], taum,
                  TAUD[j], R[RC_QBAR, :n], R[RC_QBD, :n], R[RC_SHAT, :m], f1, R[RC_F1H, :m],
                  R[RC_F2H, :n], e_att)  # fmt: skip
        row = LOG[n_log]
        _log_row(row, lo, k * so[SO_DT], sc[0], W1, W2, series)
        for i in range(n):
            row[smp[SMP_TAUA] + i] = u[i]
        for i in range(7 + n):
            row[smp[SMP_QM] + i] = xm[i]
        for i in range(6 + n):
            row[smp[SMP_QDM] + i] = xm[7 + n + i]
        if ba is not None:
            w, cmd = base_plant_rate(pt, pn, ba, x, np.zeros(x.shape[0]), u, taum + TAUD[j], n)
            log_base(row, lo, ba, x, w, cmd)
        n_log += 1
    if np.sqrt(np.sum((p - ref[0]) ** 2)) > so[SO_DIV_Z1]:
        return n_log, ST_DIV
    return n_log, -1


@njit(**_OPTS)
def _other_stages(pt, pn, tk, so, ba, REF, TAUD, EFF, BIAS, x, k, u, KS, xs, n, user):  # type: ignore[no-untyped-def]
    """RK4 stages 2 to 4 of step k under u, the step and its checks: ST_NAN, ST_DIV or -1.

    ``user``: None, or ``(ufn, pn, params, state, continuous)``; with ``continuous`` the user
    function sets the torque of each stage from the stage state, as a continuous law does.
    """
    N = x.shape[0]
    dt = so[SO_DT]
    for s in range(3):
        a = dt if s == 2 else 0.5 * dt
        j = 2 * k + (2 if s == 2 else 1)
        for i in range(N):
            xs[i] = x[i] + a * KS[s, i]
        torque = u
        if user is not None:
            ufn, _, params, state, continuous = user
            if continuous:
                torque = user_law(ufn, pt, pn, tk, xs, k * dt + a, REF[j], params, state)[0]
                _saturate(torque, so[SO_TAU_LIMIT])
        if not plant_at(pt, pn, so, ba, EFF[j], BIAS[j], TAUD[j], xs, KS[s + 1], torque, n)[1]:
            return ST_NAN
    big = 0.0
    for i in range(N):
        x[i] += dt / 6.0 * (KS[0, i] + 2.0 * KS[1, i] + 2.0 * KS[2, i] + KS[3, i])
        a = abs(x[i])
        if a > big or a != a:
            big = a
    if big != big:
        return ST_NAN
    _renormalise(x)
    if big > so[SO_DIV_STATE]:
        return ST_DIV
    return -1


@njit(**_OPTS)
def run(pt, pn, tk, cp, ip, so, ba, REF, TAUD, EFF, BIAS, x0, n_steps, log_every, L, lo, LOG, smp, NZ, RES, ufn, params, state0, mode):  # type: ignore[no-untyped-def]  # fmt: skip
    """Integrate a sampled run; returns (status, rows logged, steps done, x), as
    :func:`spacerobot.spatial._loop.run` does (the schedule of
    :func:`spacerobot.planar._sampled.run`)."""
    n = _k.n_coordinates(pt[0], pt[3])
    m = int(tk[TK_DIM])
    N = x0.shape[0]
    P, D = smp[SMP_P], smp[SMP_D]
    T = P * so[SO_DT]
    nb = D // P + 2
    x = x0.copy()
    state = state0.copy()
    KS, KC = np.zeros((4, N)), np.zeros((4, N))
    xm, xs = np.zeros(N), np.zeros(N)
    rec = (np.zeros((RC_ROWS, max(n, m))), np.zeros(1))
    Jr = np.zeros((m, n))
    CMD = np.zeros((nb, n))
    u = np.zeros(n)
    user = (ufn, pn, params, state, mode == MODE_USER_CONTINUOUS)
    n_log = 0
    status = ST_OK
    k = 0
    for k in range(n_steps + 1):
        stop = -1
        if k % P == 0:
            measured_into(x, NZ[k // P], RES, xm, n)
            tau, stop = _update(
                pt, pn, tk, cp, ip, so, REF[2 * k], k * so[SO_DT], xm, KC[0], L, ufn, params,
                state, mode, rec, Jr,
            )  # fmt: skip
            CMD[(k // P) % nb] = tau
        if k >= D and (k - D) % P == 0:
            u[:] = CMD[((k - D) // P) % nb]
        n_log, s1 = _first_stage(
            pt, pn, tk, so, ba, REF, TAUD, EFF, BIAS, x, k, u, xm, rec, Jr, lo, smp, LOG, n_log,
            log_every, KS, L, n,
        )  # fmt: skip
        if stop < 0:
            stop = s1
        if stop < 0 and k == n_steps:
            stop = ST_OK
        if stop >= 0:
            status = stop
            break
        if k % P == 0 and N - base_states(ba) > 13 + 2 * n and mode == MODE_BUILTIN:
            _controller_step(pt, pn, tk, cp, ip, so, REF[2 * k], xm, KC, xs, L, T, n)
            x[13 + 2 * n :] = xm[13 + 2 * n :]
        stop = _other_stages(pt, pn, tk, so, ba, REF, TAUD, EFF, BIAS, x, k, u, KS, xs, n, user)
        if stop >= 0:
            status = stop
            k += 1
            break
    return status, n_log, k, x


# --------------------------------------------------------------------------- the Python loop


@njit(**_OPTS)
def observe(pt, pn, tk, x, nz, res, xm, rec, Jr):  # type: ignore[no-untyped-def]
    """A sample for a controller written in Python: the measured state into xm, the task's
    measured value and rate, and the nominal J0 there (recorded in ``rec``, ``Jr`` for the log
    rows of the period; no law values). Returns ``(x (m,), xdot (m,), sigma_min)``."""
    n = _k.n_coordinates(pt[0], pt[3])
    measured_into(x, nz, res, xm, n)
    q, v = xm[: n + 7], xm[n + 7 : 13 + 2 * n]
    xs, xsd, _, _ = measure(pt, tk, q, v)
    J = nominal_model(pn, tk, q, v)[0]
    R, sc = rec
    R[:, :] = 0.0
    Jr[:, :] = J
    sc[0] = sigma_min(J)
    return xs, xsd, sc[0]


@njit(**_OPTS)
def builtin_update(pt, pn, tk, cp, ip, so, ba, ref, xm, KC, xs, rec, Jr, L, T):  # type: ignore[no-untyped-def]
    """A built-in controller's update at the measured state xm, for a loop driven from
    Python, as :func:`run`'s; its states over the period into xm's controller part. Returns
    ``(command (n,), status)``, status -1 to go on."""
    n = _k.n_coordinates(pt[0], pt[3])
    ok, sig, tau, z2, qbar, qbd, s_hat, f1h, f2h, J, _, _, _, _ = law_at(
        pt, pn, tk, cp, ip, so, ref, xm, KC[0], L
    )
    finite = xm.shape[0] >= 0  # True, typed as a plain bool (one version of _recorded)
    stop = _recorded(so, ok, sig, finite, (tau, z2, qbar, qbd, f2h, s_hat, f1h), J, rec, Jr)
    if xm.shape[0] - base_states(ba) > 13 + 2 * n:
        _controller_step(pt, pn, tk, cp, ip, so, ref, xm, KC, xs, L, T, n)
    return tau, stop


@njit(**_OPTS)
def advance(pt, pn, tk, so, ba, REF, TAUD, EFF, BIAS, x, k0, k1, n_steps, u, cmd, xm, rec, Jr, lo, smp, LOG, n_log, log_every, KS, xs, L, commit):  # type: ignore[no-untyped-def]  # fmt: skip
    """Integrate steps k0 .. k1 - 1 of the plant under the held torque u (``cmd``: the last
    command, for the log); the step ``n_steps`` is the last. With ``commit``, the controller
    states of xm replace x's after the first stage of step k0 (see
    :func:`spacerobot.planar._sampled.advance`). Returns ``(status, rows logged, steps
    done)``, status -1 while the run goes on."""
    n = _k.n_coordinates(pt[0], pt[3])
    R = rec[0]
    for i in range(n):
        R[RC_TAU, i] = cmd[i]
    k = k0
    for k in range(k0, k1):
        n_log, stop = _first_stage(
            pt, pn, tk, so, ba, REF, TAUD, EFF, BIAS, x, k, u, xm, rec, Jr, lo, smp, LOG, n_log,
            log_every, KS, L, n,
        )  # fmt: skip
        if stop >= 0:
            return stop, n_log, k
        if k == n_steps:
            return ST_OK, n_log, k
        if commit and k == k0:
            x[13 + 2 * n :] = xm[13 + 2 * n :]
        stop = _other_stages(pt, pn, tk, so, ba, REF, TAUD, EFF, BIAS, x, k, u, KS, xs, n, None)
        if stop >= 0:
            return stop, n_log, k + 1
    return -1, n_log, k1
