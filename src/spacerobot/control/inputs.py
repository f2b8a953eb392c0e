"""Input maps of the Chebyshev networks: measured and desired signals scaled into [-1, 1].

The paper never defines the network input X (spec section 7, item 16). The default is the
spec's velocity-free map (section 2.3), whose time derivative is exact from measured positions
and rates, so the analytic derivative of the virtual command needs no accelerations.

Glossary
--------
c, R        : centre and size of the reference (m);  R omega: its speed scale (m/s).
z1          : x - x_d, the end-effector position error (m), scaled by tanh(z1 / z1_scale).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from spacerobot.dynamics._kernels import COS, OM, SIN

__all__ = ["INPUT_MAPS", "InputMap"]

# numba's type stubs know neither no_cpython_wrapper nor no_cfunc_wrapper, nor what an
# intrinsic returns: decorate through Any
_jit: Callable[..., Any] = njit
_OPTS = {"cache": True, "nogil": True, "error_model": "numpy", "boundscheck": False}
# helpers only called from compiled code: no Python or C entry points (they cost compile time)
_INNER = {**_OPTS, "no_cpython_wrapper": True, "no_cfunc_wrapper": True}

INPUT_MAPS = ("velocity_free", "velocity")

# layout of the packed input-map vector ``ip``
IP_KIND, IP_Z1, IP_CX, IP_CY, IP_R, IP_V, IP_A, IP_QD, IP_Z1D = range(9)
IP_SIZE = 9


@dataclasses.dataclass(frozen=True)
class InputMap:
    """How the network input X is built (spec section 2.3, decision).

    Parameters
    ----------
    kind : {"velocity_free", "velocity"}
        "velocity_free" (default): cos/sin of theta0, q_i and the absolute link angles,
        tanh(z1/z1_scale), (x - c)/R, (x_d - c)/R and xdot_d/(R omega): 18 channels for n = 2.
        "velocity": cos/sin of theta0 and q_i, tanh(qdot_m/qd_scale), tanh(z1/z1_scale),
        tanh(z1dot/z1d_scale), (x_d - c)/R, xdot_d/(R omega), xddot_d/(R omega^2); it needs the
        command-filter derivative (its rate would need accelerations).
    z1_scale : float
        Scale of the position error channel, m (spec: 0.1).
    qd_scale : float
        Joint-rate scale of the "velocity" map, rad/s (spec: 1).
    z1d_scale : float
        Velocity-error scale of the "velocity" map, m/s (spec: 0.5).
    centre, radius, speed : optional
        c (m), R (m) and R omega (m/s); None takes them from the reference's scale.
    """

    kind: str = "velocity_free"
    z1_scale: float = 0.1
    qd_scale: float = 1.0
    z1d_scale: float = 0.5
    centre: tuple[float, float] | None = None
    radius: float | None = None
    speed: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in INPUT_MAPS:
            raise ValueError(f"input_map.kind: unknown {self.kind!r}; choose one of {INPUT_MAPS}")
        for field in ("z1_scale", "qd_scale", "z1d_scale", "radius", "speed"):
            v = getattr(self, field)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise ValueError(f"input_map.{field}: must be a positive number, got {v}")

    def n_inputs(self, n_joints: int) -> int:
        """p, the number of channels for an n-joint arm."""
        if self.kind == "velocity_free":
            return 2 * (2 * n_joints + 1) + 8
        return 2 * (n_joints + 1) + n_joints + 10

    def pack(self, scale: tuple[Any, float, float]) -> NDArray[np.float64]:
        """The packed vector for the compiled kernels, given a reference's (c, R, R omega)."""
        c = np.asarray(self.centre if self.centre is not None else scale[0], dtype=np.float64)
        radius = float(self.radius if self.radius is not None else scale[1])
        speed = float(self.speed if self.speed is not None else scale[2])
        ip = np.zeros(IP_SIZE)
        ip[IP_KIND] = INPUT_MAPS.index(self.kind)
        ip[IP_Z1], ip[IP_CX], ip[IP_CY], ip[IP_R] = self.z1_scale, c[0], c[1], radius
        ip[IP_V], ip[IP_A] = speed, speed * speed / radius
        ip[IP_QD], ip[IP_Z1D] = self.qd_scale, self.z1d_scale
        return ip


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
    table K of :mod:`spacerobot.dynamics._kernels` (rows PHI, COS, SIN, OM): the closed loop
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
