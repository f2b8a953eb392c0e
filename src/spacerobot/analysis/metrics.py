"""Tracking metrics of a closed-loop run, computed from logged arrays.

Everything here is a pure function of time series; nothing imports the simulator.

Glossary
--------
t      : sample times (s), shape ``(T,)``, non-decreasing.
z1     : end-effector position error ``x - x_d`` (m), shape ``(T, m)``, eq. (8).
|z1|   : its Euclidean norm per sample, shape ``(T,)``.
tau    : joint torques tau_m (N m), shape ``(T, n)``.
W_fro  : Frobenius norm of an adaptive weight estimate ``||What_i||_F`` per sample.
P, L   : total linear momentum (kg m/s) and angular momentum (kg m^2/s).
r_G    : system centre of mass (m).

Crossing times are interpolated linearly between the two samples that bracket the crossing,
so they are accurate to well below the sampling interval for smooth signals.

References
----------
Zhang et al. (2015), section 4 (Figs. 2 and 5 to 8: convergence and steady error);
design notes (``docs/design.md``) sections 5.4 and 6 (the prototype's table of t_settle, IAE and rms).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["count_overshoots", "first_crossing", "settling_time", "tracking_metrics"]

Array = NDArray[np.float64]

#: The keys of :func:`tracking_metrics`, in order.
METRIC_KEYS = (
    "rms_z1_5_10",
    "max_abs_z1_after_5",
    "settling_time_5mm",
    "convergence_time_10pct",
    "iae_z1",
    "overshoot",
    "rms_tau",
    "max_abs_tau",
    "max_W1_fro",
    "max_W2_fro",
    "momentum_drift",
    "com_drift",
)


def _times(t: ArrayLike) -> Array:
    """t as a non-empty, non-decreasing 1-D float array."""
    arr = np.asarray(t, dtype=np.float64)
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"t: expected a non-empty 1-D array, got shape {arr.shape}")
    if np.any(np.diff(arr) < 0):
        raise ValueError("t: sample times must be non-decreasing")
    return arr


def _series(name: str, x: ArrayLike, n_samples: int) -> Array:
    """x as a (T, k) float array; a 1-D x of length T becomes (T, 1)."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] != n_samples:
        raise ValueError(f"{name}: expected shape ({n_samples}, k), got {arr.shape}")
    return arr


def _interp_crossing(t: Array, e: Array, k: int, level: float) -> float:
    """Time at which e falls to ``level`` between samples k-1 (above) and k (at or below)."""
    drop = e[k - 1] - e[k]
    frac = (e[k - 1] - level) / drop if drop > 0 else 1.0
    return float(t[k - 1] + frac * (t[k] - t[k - 1]))


def first_crossing(t: ArrayLike, e: ArrayLike, level: float) -> float | None:
    """First time at which a signal is at or below a level.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times (s), non-decreasing.
    e : array_like, shape (T,)
        Signal, e.g. ``|z1|`` (m).
    level : float
        Threshold, in the units of ``e``.

    Returns
    -------
    float or None
        ``t[0]`` if ``e[0] <= level``; otherwise the crossing time interpolated linearly between
        the last sample above and the first sample at or below ``level``; None if ``e`` never
        reaches ``level``.

    References
    ----------
    Design notes (``docs/design.md``) section 6, item 4 (time to 10 % of ``|z1(0)|``).
    """
    tt = _times(t)
    ee = _series("e", e, tt.size)[:, 0]
    below = np.flatnonzero(ee <= level)
    if below.size == 0:
        return None
    k = int(below[0])
    return float(tt[0]) if k == 0 else _interp_crossing(tt, ee, k, level)


def settling_time(t: ArrayLike, e: ArrayLike, band: float) -> float | None:
    """First time after which a signal stays within a band for the rest of the run.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times (s), non-decreasing.
    e : array_like, shape (T,)
        Non-negative signal, e.g. ``|z1|`` (m).
    band : float
        Half-width of the band, in the units of ``e`` (e.g. 0.005 m).

    Returns
    -------
    float or None
        ``t[0]`` if ``e <= band`` throughout; None if the last sample is outside the band;
        otherwise the time, interpolated linearly, at which ``e`` last enters the band.

    References
    ----------
    Design notes (``docs/design.md``) section 6, item 3 (``t_settle(5 mm)``).
    """
    tt = _times(t)
    ee = _series("e", e, tt.size)[:, 0]
    outside = np.flatnonzero(ee > band)
    if outside.size == 0:
        return float(tt[0])
    k = int(outside[-1]) + 1
    return None if k == tt.size else _interp_crossing(tt, ee, k, band)


def count_overshoots(t: ArrayLike, e: ArrayLike, level: float, t_start: float) -> int:
    """Number of overshoots: local maxima of a signal above a level from a start time on.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times (s), non-decreasing.
    e : array_like, shape (T,)
        Non-negative signal, e.g. ``|z1|`` (m).
    level : float
        Only maxima strictly above it count (units of ``e``), e.g. ``0.1 |z1(0)|``.
    t_start : float
        Only samples with ``t >= t_start`` are searched, e.g. the end of the transient
        (``convergence_time_10pct``).

    Returns
    -------
    int
        The number of local maxima (``scipy.signal.find_peaks``: a flat top counts once, the
        window's end points never) with height above ``level``.

    References
    ----------
    Zhang et al. (2015), section 4 ("fewer overshoots", Figs 2 and 10).
    """
    from scipy.signal import find_peaks

    tt = _times(t)
    ee = _series("e", e, tt.size)[:, 0][tt >= t_start]
    if ee.size < 3:
        return 0
    peaks, _ = find_peaks(ee)
    return int(np.count_nonzero(ee[peaks] > level))


def _window_mean_square(t: Array, e: Array, window: tuple[float, float]) -> float | None:
    """Trapezoid time-mean of e**2 over the part of ``window`` covered by the run."""
    a, b = window
    inside = (t >= a) & (t <= b)
    if not np.any(inside):
        return None
    lo, hi = max(a, float(t[0])), min(b, float(t[-1]))
    tw = np.concatenate([[lo], t[(t > lo) & (t < hi)], [hi]])
    sq = np.interp(tw, t, e**2)
    return float(sq[0]) if hi <= lo else float(np.trapezoid(sq, tw) / (hi - lo))


def _time_rms(t: Array, x: Array) -> float:
    """rms over time (trapezoid mean) and over the columns of x."""
    ms = np.mean(x**2, axis=1)
    if t[-1] <= t[0]:
        return float(np.sqrt(np.mean(ms)))
    return float(np.sqrt(np.trapezoid(ms, t) / (t[-1] - t[0])))


def _max_fro(name: str, W: ArrayLike | None, n_samples: int) -> float | None:
    """Largest Frobenius norm: W is (T,) norms or (T, ...) weight matrices."""
    if W is None:
        return None
    arr = np.asarray(W, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[0] != n_samples:
        raise ValueError(f"{name}: expected shape ({n_samples},) or ({n_samples}, ...)")
    if arr.ndim == 1:
        return float(np.max(np.abs(arr)))
    return float(np.max(np.sqrt(np.sum(arr.reshape(n_samples, -1) ** 2, axis=1))))


def _drift(name: str, x: ArrayLike | None, n_samples: int) -> float | None:
    """max over t of ``|x(t) - x(0)|`` (Euclidean over components)."""
    if x is None:
        return None
    arr = _series(name, x, n_samples)
    return float(np.max(np.linalg.norm(arr - arr[0], axis=1)))


def _momentum_drift(P: ArrayLike | None, L: ArrayLike | None, n_samples: int) -> float | None:
    drifts = [
        d
        for d in (_drift("linear_momentum", P, n_samples), _drift("angular_momentum", L, n_samples))
        if d is not None
    ]
    return max(drifts) if drifts else None


def _error_metrics(
    t: Array, e: Array, window: tuple[float, float], band: float
) -> dict[str, float | None]:
    """The metrics of the error norm ``e = |z1|``."""
    ms = _window_mean_square(t, e, window)
    after = e[t >= window[0]]
    t_conv = first_crossing(t, e, 0.1 * e[0])
    overshoot = None if t_conv is None else float(max(0.1 * e[0], np.max(e[t >= t_conv])))
    return {
        "rms_z1_5_10": None if ms is None else float(np.sqrt(ms)),
        "max_abs_z1_after_5": float(np.max(after)) if after.size else None,
        "settling_time_5mm": settling_time(t, e, band),
        "convergence_time_10pct": t_conv,
        "iae_z1": float(np.trapezoid(e, t)),
        "overshoot": overshoot,
    }


def tracking_metrics(
    t: ArrayLike,
    z1: ArrayLike,
    tau: ArrayLike,
    *,
    W1_fro: ArrayLike | None = None,
    W2_fro: ArrayLike | None = None,
    linear_momentum: ArrayLike | None = None,
    angular_momentum: ArrayLike | None = None,
    com: ArrayLike | None = None,
    window: tuple[float, float] = (5.0, 10.0),
    band: float = 0.005,
) -> dict[str, float | None]:
    """Scalar performance metrics of one tracking run.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times (s), non-decreasing.
    z1 : array_like, shape (T, m)
        End-effector position error ``x - x_d`` (m); ``|z1|`` is its norm per sample.
    tau : array_like, shape (T, n)
        Joint torques (N m).
    W1_fro, W2_fro : array_like, shape (T,) or (T, L, m), optional
        ``||What_i||_F`` per sample, or the weight estimates themselves.
    linear_momentum : array_like, shape (T, 2), optional
        Total linear momentum P (kg m/s).
    angular_momentum : array_like, shape (T,), optional
        Total angular momentum L (kg m^2/s).
    com : array_like, shape (T, 2), optional
        System centre of mass r_G (m).
    window : (float, float), optional
        Window of ``rms_z1_5_10`` (s); its start also starts ``max_abs_z1_after_5``.
    band : float, optional
        Band of ``settling_time_5mm`` (m).

    Returns
    -------
    dict of str to float or None
        With exactly these keys (the names refer to the default ``window`` and ``band``):

        ``rms_z1_5_10``
            ``sqrt`` of the trapezoid time-mean of ``|z1|**2`` over the part of ``window``
            that the run covers (interpolated at its ends); None if no sample is in it.
        ``max_abs_z1_after_5``
            max ``|z1|`` over ``t >= window[0]``; None if no such sample.
        ``settling_time_5mm``
            :func:`settling_time` of ``|z1|`` with ``band``; None if never settled.
        ``convergence_time_10pct``
            :func:`first_crossing` of ``|z1|`` at ``0.1 |z1(0)|``; None if never.
        ``iae_z1``
            trapezoid integral of ``|z1| dt`` over the run (m s).
        ``overshoot``
            the worst error after the error has first come in: max of ``|z1|`` over
            ``t >= convergence_time_10pct`` (at least ``0.1 |z1(0)|``); None if never converged.
        ``rms_tau``
            ``sqrt`` of the trapezoid time-mean of the joint-averaged ``tau**2`` (N m).
        ``max_abs_tau``
            max ``|tau_j(t)|`` over all joints and samples (N m).
        ``max_W1_fro``, ``max_W2_fro``
            max ``||What_i||_F``; None if not given.
        ``momentum_drift``
            max over t of ``|P(t) - P(0)|`` and ``|L(t) - L(0)|`` (mixed units, an invariant
            check); None if neither is given.
        ``com_drift``
            max ``|r_G(t) - r_G(0)|`` (m); None if not given.

    References
    ----------
    Zhang et al. (2015), eq. (8) (z1) and section 4; design notes (``docs/design.md``) sections 1.10
    (invariants), 5.3 (``|z1(0)| = 0.119 m``) and 6 (the prototype's reference metrics).
    """
    tt = _times(t)
    T = tt.size
    e = np.linalg.norm(_series("z1", z1, T), axis=1)
    torques = _series("tau", tau, T)
    out = _error_metrics(tt, e, window, band)
    out["rms_tau"] = _time_rms(tt, torques)
    out["max_abs_tau"] = float(np.max(np.abs(torques)))
    out["max_W1_fro"] = _max_fro("W1_fro", W1_fro, T)
    out["max_W2_fro"] = _max_fro("W2_fro", W2_fro, T)
    out["momentum_drift"] = _momentum_drift(linear_momentum, angular_momentum, T)
    out["com_drift"] = _drift("com", com, T)
    return {key: out[key] for key in METRIC_KEYS}
