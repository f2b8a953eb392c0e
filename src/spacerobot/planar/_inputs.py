"""Compiled network inputs of the planar engine: the channels X of an :class:`InputMap` and
their exact time derivative Xd (design notes section 2.3).

The layout of the packed map ``ip`` is :mod:`spacerobot.planar.layout`'s ``IP_*``; the closed
loop calls :func:`channels_from_kin` with the kinematic table of the plant, which already holds
the cosines and sines of the absolute link angles.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from spacerobot.planar._kernels import COS, OM, SIN
from spacerobot.planar.layout import IP_A, IP_CX, IP_CY, IP_KIND, IP_QD, IP_R, IP_V, IP_Z1, IP_Z1D

# numba's type stubs know neither no_cpython_wrapper nor no_cfunc_wrapper: decorate through Any
_jit: Callable[..., Any] = njit
_OPTS = {"cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False}
# helpers only called from compiled code: no Python or C entry points (they cost compile time)
_INNER = {**_OPTS, "no_cpython_wrapper": True, "no_cfunc_wrapper": True}


@_jit(**_INNER)
def _put_trig(X, Xd, i, c, s, rate):  # type: ignore[no-untyped-def]
    """Channels i, i+1: cos and sin of an angle (given as c, s) and their rates."""
    X[i] = c
    X[i + 1] = s
    Xd[i] = -s * rate
    Xd[i + 1] = c * rate
    return i + 2


@_jit(**_INNER)
def _put_angle(X, Xd, i, ang, rate):  # type: ignore[no-untyped-def]
    return _put_trig(X, Xd, i, np.cos(ang), np.sin(ang), rate)


@_jit(**_OPTS)
def channels_into(ip, n, q, qd, phi, om, xe, xdot, ref, X, Xd):  # type: ignore[no-untyped-def]
    """Fill X and (velocity-free map only) its rate Xd.

    ``phi``/``om`` are the absolute link angles and rates (n+1,), ``ref`` the (4, 2) desired
    signals ``[x_d, xdot_d, xddot_d, xdddot_d]``.
    """
    i = _put_angle(X, Xd, 0, q[2], qd[2])
    for k in range(n):
        i = _put_angle(X, Xd, i, q[3 + k], qd[3 + k])
    if ip[IP_KIND] == 0.0:
        for k in range(1, n + 1):
            i = _put_angle(X, Xd, i, phi[k], om[k])
    _task_channels(ip, n, i, qd, xe, xdot, ref, X, Xd)


@_jit(**_INNER)
def channels_from_kin(ip, n, q, qd, K, xe, xdot, ref, X, Xd):  # type: ignore[no-untyped-def]
    """:func:`channels_into` with phi, its cosines and sines and om read from the kinematic
    table K of :mod:`spacerobot.planar._kernels` (rows PHI, COS, SIN, OM): the closed loop
    has them already, which saves 2 n + 1 of the 3 n + 1 cosine-sine pairs. Same values."""
    ca, sa, om = K[COS], K[SIN], K[OM]
    i = _put_trig(X, Xd, 0, ca[0], sa[0], qd[2])
    for k in range(n):
        i = _put_angle(X, Xd, i, q[3 + k], qd[3 + k])
    if ip[IP_KIND] == 0.0:
        for k in range(1, n + 1):
            i = _put_trig(X, Xd, i, ca[k], sa[k], om[k])
    _task_channels(ip, n, i, qd, xe, xdot, ref, X, Xd)


@_jit(**_INNER)
def _task_channels(ip, n, i, qd, xe, xdot, ref, X, Xd):  # type: ignore[no-untyped-def]
    """The channels after the angles, from index i on: joint rates ("velocity" map), z1,
    position or velocity error, x_d, xdot_d (and xddot_d for the "velocity" map)."""
    kind = ip[IP_KIND]
    if kind != 0.0:
        for k in range(n):
            X[i] = np.tanh(qd[3 + k] / ip[IP_QD])
            Xd[i] = 0.0
            i += 1
    s = ip[IP_Z1]
    for a in range(2):
        th = np.tanh((xe[a] - ref[0, a]) / s)
        X[i] = th
        Xd[i] = (1.0 - th * th) * (xdot[a] - ref[1, a]) / s
        i += 1
    R = ip[IP_R]
    c0 = ip[IP_CX]
    c1 = ip[IP_CY]
    if kind == 0.0:
        X[i] = (xe[0] - c0) / R
        X[i + 1] = (xe[1] - c1) / R
        Xd[i] = xdot[0] / R
        Xd[i + 1] = xdot[1] / R
    else:
        X[i] = np.tanh((xdot[0] - ref[1, 0]) / ip[IP_Z1D])
        X[i + 1] = np.tanh((xdot[1] - ref[1, 1]) / ip[IP_Z1D])
        Xd[i] = 0.0
        Xd[i + 1] = 0.0
    V = ip[IP_V]
    A = ip[IP_A]
    for a in range(2):
        X[i + 2 + a] = (ref[0, a] - (c0 if a == 0 else c1)) / R
        Xd[i + 2 + a] = ref[1, a] / R
        X[i + 4 + a] = ref[1, a] / V
        Xd[i + 4 + a] = ref[2, a] / V
        if kind != 0.0:
            X[i + 6 + a] = ref[2, a] / A
            Xd[i + 6 + a] = 0.0
