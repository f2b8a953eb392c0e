"""Numbers the reproduction adds to the simulator's metrics, and its gamma* and Theorem 4 tables.

Glossary
--------
|z1|         : end-effector position error norm (m).
z1dot        : velocity error ``xdot - xdot_d`` (m/s), Figs 3 and 11.
ripple       : rms of the part of z1dot at or above ``RIPPLE_F_MIN`` after ``RIPPLE_T_START``
               (m/s), from a linearly detrended FFT (Parseval).
growth       : ``max ||W_hat_i||_F`` over the second half of a run divided by that over the
               first half (about 1 or less: the weights have levelled off).
W_M1, W_M2   : Theorem 4's bounds on ``tr(W_i*^T W_i*)``; 1 or the ridge fit ``||W_i*_LS||_F^2``.

References
----------
Design notes (``docs/design.md``), sections 3 (gamma*), 4 (Theorem 4), 5.4 and 6.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from spacerobot.analysis import (
    Bounds,
    bounds_along,
    check_gains,
    first_crossing,
    gamma_star,
    model_bounds,
)
from spacerobot.analysis.metrics import tracking_metrics
from spacerobot.simulation.result import SimulationResult

if TYPE_CHECKING:
    from spacerobot import PlanarRobot

__all__ = [
    "METRIC_KEYS",
    "Q2_BAND_DEG",
    "case_metrics",
    "gamma_rows",
    "growth",
    "ripple",
    "run_bounds",
    "theorem4_rows",
    "window_rms",
]

Array = NDArray[np.float64]

#: The metrics every case reports in ``summary.json`` (the issue's list first).
METRIC_KEYS = (
    "rms_z1_5_10",
    "max_abs_z1_after_5",
    "settling_time_5mm",
    "convergence_time_10pct",
    "iae_z1",
    "overshoot",
    "max_abs_tau",
    "max_W1_fro",
    "max_W2_fro",
    "gamma_star_ls",
    "gamma_star_resid",
    "gamma_star_taud",
    "gamma_star_ls_z1",
    "momentum_drift",
    "com_drift",
    "rms_tau",
    "gamma_mu",
    "W1_ls_fro2",
    "W2_ls_fro2",
    "gamma_star_ls_from5",
    "gamma_star_resid_from5",
    "gamma_star_taud_from5",
    "gamma_star_ls_z1_from5",
    "time_to_1e",
    "settling_time_5mm_first10",
    "iae_z1_first10",
    "rms_z1_last10",
    "ripple_z1dot_rms",
    "ripple_peak_hz",
    "W1_growth",
    "W2_growth",
    "final_time",
)

#: Ripple band: frequencies at or above this (Hz), after this time (s).
RIPPLE_F_MIN = 1.0
RIPPLE_T_START = 5.0
#: The q2 band of the default circle (design notes section 1.11), degrees.
Q2_BAND_DEG = (70.0, 146.0)
#: Start of the windowed gamma* (design notes section 3), s.
GAMMA_T_START = 5.0


def _clean(x: Any) -> float | None:
    """A finite float, or None."""
    if x is None:
        return None
    v = float(x)
    return v if math.isfinite(v) else None


def window_rms(t: Array, e: Array, t0: float, t1: float) -> float | None:
    """Trapezoid rms of a signal over ``[t0, t1]`` (None with fewer than two samples)."""
    m = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    if np.count_nonzero(m) < 2:
        return None
    tw = t[m]
    return float(np.sqrt(np.trapezoid(e[m] ** 2, tw) / (tw[-1] - tw[0])))


def ripple(
    t: Array, v: Array, *, f_min: float = RIPPLE_F_MIN, t_start: float = RIPPLE_T_START
) -> tuple[float | None, float | None]:
    """High-frequency content of a (T, k) signal: rms at or above ``f_min`` and its peak.

    Parameters
    ----------
    t : ndarray, shape (T,)
        Uniform sample times (s).
    v : ndarray, shape (T, k)
        Signal, e.g. the velocity error (m/s).
    f_min : float
        Lower edge of the band (Hz).
    t_start : float
        Only samples with ``t >= t_start`` are used (after the transient).

    Returns
    -------
    rms : float or None
        sqrt of the band's share of the mean square (Parseval on the detrended samples).
    peak : float or None
        Frequency of the largest band component (Hz).
    """
    m = t >= t_start
    if np.count_nonzero(m) < 16:
        return None, None
    tw, x = t[m], v[m]
    A = np.stack([np.ones_like(tw), tw - tw[0]], axis=1)
    x = x - A @ np.linalg.lstsq(A, x, rcond=None)[0]
    n = x.shape[0]
    X = np.fft.rfft(x, axis=0)
    f = np.fft.rfftfreq(n, float(tw[1] - tw[0]))
    weight = np.full(f.size, 2.0)
    weight[0] = 1.0
    if n % 2 == 0:
        weight[-1] = 1.0
    power = weight * np.sum(np.abs(X) ** 2, axis=1) / n**2
    band = f >= f_min
    if not np.any(band):
        return None, None
    peak = float(f[band][np.argmax(power[band])])
    return float(np.sqrt(np.sum(power[band]))), peak


def growth(t: Array, w: Array) -> float | None:
    """max of ``w`` over the second half of a run / its max over the first half.

    Parameters
    ----------
    t : ndarray, shape (T,)
        Sample times (s).
    w : ndarray, shape (T,)
        A weight norm ``||W_hat_i||_F`` per sample.

    Returns
    -------
    float or None
        None when the first half's max is zero (no networks).
    """
    half = t >= 0.5 * t[-1]
    first = float(np.max(w[~half])) if np.any(~half) else 0.0
    return None if first <= 0 else float(np.max(w[half])) / first


def _gamma_from5(d: Mapping[str, Array]) -> dict[str, float | None]:
    keys = (
        "gamma_star_ls_from5",
        "gamma_star_resid_from5",
        "gamma_star_taud_from5",
        "gamma_star_ls_z1_from5",
    )
    if "theta" not in d or d["t"][-1] <= GAMMA_T_START:
        return dict.fromkeys(keys)
    rep = gamma_star(
        d["t"],
        d["z1"],
        d["z2"],
        d["tau_d"],
        d["theta"],
        d["f1"],
        d["f2"],
        d["f1_hat"],
        d["f2_hat"],
        t_start=GAMMA_T_START,
    )
    return dict(zip(keys, (rep.ls, rep.resid, rep.taud, rep.ls_z1), strict=True))


def _first10(t: Array, z1: Array, tau: Array) -> dict[str, float | None]:
    m = t <= 10.0 + 1e-9
    tm = tracking_metrics(t[m], z1[m], tau[m])
    return {"settling_time_5mm_first10": tm["settling_time_5mm"], "iae_z1_first10": tm["iae_z1"]}


def extra_metrics(result: SimulationResult) -> dict[str, float | None]:
    """The reproduction's own metrics of one run (see the module glossary).

    Returns
    -------
    dict
        ``time_to_1e`` (s, |z1| first at |z1(0)|/e), ``settling_time_5mm_first10`` and
        ``iae_z1_first10`` (the run cut at 10 s, as the design notes' k1 table), ``rms_z1_last10``
        (m, the last 10 s of a run of at least 20 s), ``ripple_z1dot_rms`` (m/s), ``ripple_peak_hz`` (Hz),
        ``W1_growth``, ``W2_growth`` and the gamma* over ``t >= 5 s`` (``*_from5``).
    """
    d = result.data
    t = d["t"]
    e = np.linalg.norm(d["z1"], axis=1)
    rip, peak = ripple(t, d["xdot"] - d["xd_dot"])
    out: dict[str, float | None] = {
        "time_to_1e": first_crossing(t, e, e[0] / math.e),
        "rms_z1_last10": window_rms(t, e, t[-1] - 10.0, t[-1]) if t[-1] >= 20.0 - 1e-9 else None,
        "ripple_z1dot_rms": rip,
        "ripple_peak_hz": peak,
        "W1_growth": growth(t, d["W1_fro"]),
        "W2_growth": growth(t, d["W2_fro"]),
    }
    out |= _first10(t, d["z1"], d["tau"])
    out |= _gamma_from5(d)
    return out


def case_metrics(result: SimulationResult) -> dict[str, float | None]:
    """The simulator's metrics plus :func:`extra_metrics`, as finite floats or None.

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    dict
        Exactly the keys of ``METRIC_KEYS``.
    """
    merged: dict[str, Any] = dict(result.metrics) | extra_metrics(result)
    return {k: _clean(merged.get(k)) for k in METRIC_KEYS}


def gamma_rows(metrics: Mapping[str, Mapping[str, float | None]]) -> list[dict[str, Any]]:
    """The gamma* table: one row per case and window, the three variants as columns.

    Parameters
    ----------
    metrics : mapping of case id to :func:`case_metrics`

    Returns
    -------
    list of dict
        ``case``, ``t_start`` (s), ``ls``, ``resid``, ``taud``, ``ls_z1`` (the ls variant with
        y = z1 alone; None = n/a) and ``mu``.
    """
    rows = []
    for cid, m in metrics.items():
        for t0, suffix in ((0.0, ""), (GAMMA_T_START, "_from5")):
            rows.append(
                {
                    "case": cid,
                    "t_start": t0,
                    "ls": m.get(f"gamma_star_ls{suffix}"),
                    "resid": m.get(f"gamma_star_resid{suffix}"),
                    "taud": m.get(f"gamma_star_taud{suffix}"),
                    "ls_z1": m.get(f"gamma_star_ls_z1{suffix}"),
                    "mu": m.get("gamma_mu"),
                }
            )
    return rows


def _row(
    case: str,
    gains: Mapping[str, float],
    b: Bounds,
    bounds_name: str,
    wm: tuple[float, float],
    wm_source: str,
    gamma_obs: float | None,
) -> dict[str, Any]:
    kw = {k: gains[k] for k in ("eta1", "eta2", "rho1")}
    rep = check_gains(gains["k1"], gains["k2"], W_M1=wm[0], W_M2=wm[1], bounds=b, **kw)
    at = (
        None
        if gamma_obs is None
        else check_gains(
            gains["k1"], gains["k2"], W_M1=wm[0], W_M2=wm[1], bounds=b, gamma=gamma_obs, **kw
        )
    )
    return {
        "case": case,
        "k1": gains["k1"],
        "k2": gains["k2"],
        "W_M_source": wm_source,
        "W_M1": wm[0],
        "W_M2": wm[1],
        "bounds": bounds_name,
        "delta_J": b.delta_J,
        "sigma_J": b.sigma_J,
        "delta_Minv": b.delta_Minv,
        "gamma_min_printed": rep.gamma_min_printed,
        "gamma_min_corrected": rep.gamma_min_corrected,
        "gamma_observed_ls": gamma_obs,
        "margin_19": None if at is None else at.margin_19,
        "margin_20_printed": None if at is None else at.margin_20_printed,
        "margin_20_corrected": None if at is None else at.margin_20_corrected,
        "certifies_observed_printed": None if at is None else at.feasible_printed,
        "certifies_observed_corrected": None if at is None else at.feasible_corrected,
    }


def theorem4_rows(
    gains: Mapping[str, Mapping[str, float]],
    metrics: Mapping[str, Mapping[str, float | None]],
    bounds: Sequence[tuple[str, Bounds]],
) -> list[dict[str, Any]]:
    """Theorem 4's gamma_min, printed and corrected (20), for each gain case.

    For every case, every set of bounds and W_M in {1, the run's ridge fit ||W_i*_LS||_F^2}, the
    row gives gamma_min of both forms of (20), and the margins of (19) and (20) at the run's
    observed gamma*_LS (does the theorem certify the attenuation the run achieved?).

    Parameters
    ----------
    gains : mapping of case id to gains (k1, k2, eta1, eta2, rho1, ...)
    metrics : mapping of case id to :func:`case_metrics`
    bounds : sequence of (name, Bounds)
        E.g. along the C1 run and over the q2 band of design notes section 1.11.

    Returns
    -------
    list of dict

    References
    ----------
    Zhang et al. (2015), eqs. (19), (20); design notes (``docs/design.md``) section 4.
    """
    rows = []
    for cid, g in gains.items():
        m = metrics[cid]
        ls = (m.get("W1_ls_fro2"), m.get("W2_ls_fro2"))
        choices = [("1", (1.0, 1.0))]
        if ls[0] is not None and ls[1] is not None:
            choices.append(("LS", (float(ls[0]), float(ls[1]))))
        for bname, b in bounds:
            for src, wm in choices:
                rows.append(_row(cid, g, b, bname, wm, src, m.get("gamma_star_ls")))
    return rows


def run_bounds(robot: PlanarRobot, q_along: Array) -> list[tuple[str, Bounds]]:
    """The two sets of model bounds of the Theorem 4 table (design notes section 1.11).

    Parameters
    ----------
    robot : PlanarRobot
        The nominal robot.
    q_along : ndarray, shape (T, 3 + n)
        Logged coordinates of the run to take the bounds along (C1).

    Returns
    -------
    list of (str, Bounds)
        Along the run, and over all q1 with q2 in ``Q2_BAND_DEG``.
    """
    lo, hi = (math.radians(v) for v in Q2_BAND_DEG)
    return [
        ("along the C1 run", bounds_along(robot, q_along)),
        (
            f"q2 in [{Q2_BAND_DEG[0]:g}, {Q2_BAND_DEG[1]:g}] deg",
            model_bounds(robot, q2_range=(lo, hi)),
        ),
    ]
