"""The compiled parts of base control shared by both engines (the law and the layout:
:mod:`spacerobot.control.base`)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from spacerobot.control.allocation import DEFAULT_RIDGE, allocate, cholesky_solve
from spacerobot.control.base import (
    BA_FMAX,
    BA_FREE,
    BA_ITEM,
    BA_ITEMS,
    BA_K,
    BA_KD,
    BA_KP,
    BA_NB,
    BA_TMAX,
    IT_AXIS,
    IT_COLUMN,
    IT_FORCE,
    IT_INERTIA,
    IT_SPEED,
    IT_TORQUE,
)

_OPTS: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False}


@njit(**_OPTS)
def coordinated_force(H, c, ba, a_h, tau):  # type: ignore[no-untyped-def]
    """Q (nb,): the generalized base force of eqs. (5)-(6) on the held rows (zero on the free
    ones), for the held accelerations ``a_h`` (nb,; read on the held rows) and arm torques
    ``tau`` (n,), on the model ``H`` (d, d), ``c`` (d,)."""
    nb = int(ba[BA_NB])
    d = H.shape[0]
    held = np.empty(nb, dtype=np.int64)
    rest = np.empty(d, dtype=np.int64)
    nh = 0
    nu = 0
    for i in range(nb):
        if ba[BA_FREE + i] == 0.0:
            held[nh] = i
            nh += 1
        else:
            rest[nu] = i
            nu += 1
    for j in range(nb, d):
        rest[nu] = j
        nu += 1
    Huu = np.empty((nu, nu))
    r = np.empty(nu)
    for a in range(nu):
        i = rest[a]
        s = (tau[i - nb] if i >= nb else 0.0) - c[i]
        for b in range(nh):
            s -= H[i, held[b]] * a_h[held[b]]
        r[a] = s
        for b in range(nu):
            Huu[a, b] = H[i, rest[b]]
    y = r  # Huu y = r, solved in place (NaN where Huu is not positive definite)
    if not cholesky_solve(Huu, y):
        y[:] = np.nan
    Q = np.zeros(nb)
    for a in range(nh):
        i = held[a]
        s = c[i]
        for b in range(nh):
            s += H[i, held[b]] * a_h[held[b]]
        for b in range(nu):
            s += H[i, rest[b]] * y[b]
        Q[i] = s
    return Q


@njit(**_OPTS)
def hold_acceleration(ba, e, rate):  # type: ignore[no-untyped-def]
    """a_h = -kp e - kd rate (eq. 4) on every row (only the held rows are read)."""
    return -ba[BA_KP] * e - ba[BA_KD] * rate


@njit(**_OPTS)
def clip_wrench(ba, w, nf):  # type: ignore[no-untyped-def]
    """Scale the force (the first nf rows of w) and the torque (the rest) down to the wrench's
    limits in place, directions kept; returns whether either limit was met."""
    hit = False
    for part in range(2):
        lo = 0 if part == 0 else nf
        hi = nf if part == 0 else w.shape[0]
        lim = ba[BA_FMAX] if part == 0 else ba[BA_TMAX]
        s = 0.0
        for i in range(lo, hi):
            s += w[i] * w[i]
        norm = np.sqrt(s)
        if norm > lim:
            hit = True
            for i in range(lo, hi):
                w[i] *= lim / norm
    return hit


@njit(**_OPTS)
def thruster_forces(ba, w):  # type: ignore[no-untyped-def]
    """Thruster forces (k,) in [0, f_max] for the held rows of the base-frame wrench w (nb,), by
    bounded least squares (:func:`spacerobot.control.allocation.allocate`)."""
    nb = int(ba[BA_NB])
    k = int(ba[BA_K])
    nh = 0
    for i in range(nb):
        if ba[BA_FREE + i] == 0.0:
            nh += 1
    B = np.empty((nh, k))
    wh = np.empty(nh)
    upper = np.empty(k)
    a = 0
    for i in range(nb):
        if ba[BA_FREE + i] == 0.0:
            wh[a] = w[i]
            for j in range(k):
                B[a, j] = ba[BA_ITEMS + BA_ITEM * j + IT_COLUMN + i]
            a += 1
    for j in range(k):
        upper[j] = ba[BA_ITEMS + BA_ITEM * j + IT_FORCE]
    if nh == 0:
        return np.zeros(k)
    return allocate(B, wh, upper, DEFAULT_RIDGE, np.zeros(k), 10 * k + 100)[0]


@njit(**_OPTS)
def limit_thrusters(ba, f):  # type: ignore[no-untyped-def]
    """Clamp thruster forces to [0, f_max] in place; returns whether one is at its limit."""
    hit = False
    for j in range(f.shape[0]):
        u = ba[BA_ITEMS + BA_ITEM * j + IT_FORCE]
        if f[j] >= u:
            f[j] = u
            hit = True
        elif f[j] < 0.0:
            f[j] = 0.0
    return hit


@njit(**_OPTS)
def thrust_wrench(ba, f, w):  # type: ignore[no-untyped-def]
    """w = B f (nb,), the base-frame wrench of the thruster forces f (k,)."""
    nb = int(ba[BA_NB])
    for i in range(nb):
        s = 0.0
        for j in range(f.shape[0]):
            s += ba[BA_ITEMS + BA_ITEM * j + IT_COLUMN + i] * f[j]
        w[i] = s


@njit(**_OPTS)
def wheel_axis(ba, j, i):  # type: ignore[no-untyped-def]
    """Component i of wheel j's unit axis."""
    return ba[BA_ITEMS + BA_ITEM * j + IT_AXIS + i]


@njit(**_OPTS)
def wheel_inertia(ba, j):  # type: ignore[no-untyped-def]
    """Wheel j's spin inertia, kg m^2."""
    return ba[BA_ITEMS + BA_ITEM * j + IT_INERTIA]


@njit(**_OPTS)
def wheel_distribution(ba, want):  # type: ignore[no-untyped-def]
    """Motor torques (k,) whose total ``sum_j a_j tau_j`` is ``want`` (3,): the least-norm
    ones, ``A^T (A A^T)^-1 want`` for wheels spanning the three axes, ``A^T want`` otherwise
    (one planar wheel about z)."""
    k = int(ba[BA_K])
    tau = np.zeros(k)
    G = np.zeros((3, 3))
    for j in range(k):
        for i in range(3):
            for r in range(3):
                G[i, r] += wheel_axis(ba, j, i) * wheel_axis(ba, j, r)
    y = want.copy()
    if k >= 3 and not cholesky_solve(G, y):  # G y = want, in place
        y[:] = np.nan
    for j in range(k):
        tau[j] = wheel_axis(ba, j, 0) * y[0] + wheel_axis(ba, j, 1) * y[1]
        tau[j] += wheel_axis(ba, j, 2) * y[2]
    return tau


@njit(**_OPTS)
def limit_wheels(ba, tau, speeds):  # type: ignore[no-untyped-def]
    """Clip motor torques to their limits in place, and cut to zero a torque that would spin a
    wheel at its speed limit faster; returns whether a limit was met."""
    hit = False
    for j in range(tau.shape[0]):
        o = BA_ITEMS + BA_ITEM * j
        lim = ba[o + IT_TORQUE]
        if abs(tau[j]) > lim:
            hit = True
            tau[j] = lim if tau[j] > 0 else -lim
        if abs(speeds[j]) >= ba[o + IT_SPEED] and tau[j] * speeds[j] > 0.0:
            hit = True
            tau[j] = 0.0
    return hit
