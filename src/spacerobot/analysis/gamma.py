"""The L2-gain index gamma* of eq. (32), computed post hoc from a logged run.

``gamma* = sqrt( int ||y||^2 dt / int ||Gamma||^2 dt )`` with ``y = [lambda1 z1; lambda2 z2]``
and ``Gamma = [tau_d; eps1; eps2]``. The approximation errors eps_i cannot be known online; they
are estimated in three ways (design notes (``docs/design.md``) section 3):

``ls`` (default)
    ``eps_i = f_i - W_i*^T Theta`` with ridge least-squares "optimal" weights W_i*.
``resid``
    eps_i replaced by the running residual ``r_i = f_i - What_i^T Theta`` (includes the weight
    error ``W~_i^T Theta``, so Gamma is larger and gamma* smaller: optimistic).
``taud``
    ``Gamma = tau_d`` only, the literal disturbance-to-output gain (undefined for tau_d = 0).

Glossary
--------
t        : sample times (s), shape ``(T,)``.
z1, z2   : position error (m), shape ``(T, m)``, eq. (8); joint-rate error (rad/s),
           shape ``(T, n)``, eq. (12).
tau_d    : joint disturbance torque (N m), shape ``(T, n)``.
Theta    : CNN basis Theta(X) per sample, shape ``(T, L)``, eq. (6); shared by both networks.
f1, f2   : "honest" uncertainty signals of design notes section 2.6, shapes ``(T, m)`` and ``(T, n)``.
f_i_hat  : the network outputs ``What_i^T Theta`` logged by the simulator.
mu       : ridge weight; the penalty is ``mu N ||W||_F^2`` with N the number of samples.

The sum of ||y||^2 and ||Gamma||^2 mixes units (m, rad/s, N m); so does the paper's index.

References
----------
Zhang et al. (2015), eqs. (5)-(7) (CNN and eps_i), (31) (L2 inequality), (32) (the index);
design notes (``docs/design.md``) section 3.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["GammaReport", "gamma_star", "ridge_weights"]

Array = NDArray[np.float64]

#: A Gamma integral at or below this (absolute), or below 1e-14 x the y integral, is "zero".
_TINY = 1e-30
_REL_TINY = 1e-14


def _matrix(name: str, x: ArrayLike, n_rows: int | None = None) -> Array:
    """x as a 2-D float array (1-D becomes a column), optionally with n_rows rows."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or (n_rows is not None and arr.shape[0] != n_rows):
        rows = "T" if n_rows is None else str(n_rows)
        raise ValueError(f"{name}: expected shape ({rows}, k), got {arr.shape}")
    return arr


def ridge_weights(Theta: ArrayLike, f: ArrayLike, mu: float = 1e-3) -> Array:
    """Ridge least-squares weights of a linear-in-the-parameters network.

    Solves ``argmin_W sum_t ||f_t - W^T Theta_t||^2 + mu N ||W||_F^2`` by the normal equations
    ``(Theta^T Theta + mu N I) W = Theta^T f``, N = T. With ``mu = 0`` the minimum-norm
    least-squares solution (``numpy.linalg.lstsq``) is returned instead.

    Parameters
    ----------
    Theta : array_like, shape (T, L)
        Basis vectors Theta(X(t)) per sample.
    f : array_like, shape (T, m)
        Target values per sample.
    mu : float, optional
        Ridge weight (>= 0), per sample. Default 1e-3 (design notes section 3).

    Returns
    -------
    ndarray, shape (L, m)
        W*, so that ``f_t ~ W*^T Theta_t``.

    References
    ----------
    Zhang et al. (2015), eq. (7) (``f_i = W_i*^T Theta_i + eps_i``); design notes (``docs/design.md``)
    section 3, item 1.
    """
    A = _matrix("Theta", Theta)
    b = _matrix("f", f, A.shape[0])
    if mu < 0:
        raise ValueError(f"mu must be >= 0, got {mu}")
    if mu == 0:
        W = np.linalg.lstsq(A, b, rcond=None)[0]
    else:
        W = np.linalg.solve(A.T @ A + mu * A.shape[0] * np.eye(A.shape[1]), A.T @ b)
    return np.asarray(W, dtype=np.float64)


def _readonly(a: Array) -> Array:
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class GammaReport:
    """gamma* of eq. (32) in its three variants, with the weights of the ls variant.

    Attributes
    ----------
    ls, resid, taud : float or None
        gamma* with eps_i from the ridge fit, from the running residual, or with
        ``Gamma = tau_d`` only. None ("n/a") where ``int ||Gamma||^2 dt`` is zero (at most
        ``1e-14`` times ``int ||y||^2 dt``, or 1e-30), or where the needed signal is missing.
    mu : float
        Ridge weight used for W_i*.
    t_start : float
        Start of the integration window (s); the window ends at the last sample.
    W1_ls, W2_ls : ndarray, shape (L, m) and (L, n)
        Ridge weights W_1*, W_2* (read-only), fitted over the whole run.
    W1_ls_fro2, W2_ls_fro2 : float
        ``||W_i*||_F^2``: candidates for Theorem 4's W_Mi (design notes section 4).
    int_y2 : float
        ``int ||y||^2 dt`` over the window.
    int_gamma2_ls, int_gamma2_resid, int_gamma2_taud : float (resid: float or None)
        ``int ||Gamma||^2 dt`` of each variant over the window (resid: None without f_hat).
    ls_z1 : float or None
        gamma* of the ls variant with the position error alone as the output,
        ``y = lambda1 z1`` (the joint-rate error z2 left out); None where ``ls`` is.
    int_z1_2 : float
        ``int ||lambda1 z1||^2 dt`` over the window.

    Notes
    -----
    Equality compares identity (``eq=False``), because the weights are arrays.

    References
    ----------
    Zhang et al. (2015), eq. (32); design notes (``docs/design.md``) section 3.
    """

    ls: float | None
    resid: float | None
    taud: float | None
    mu: float
    t_start: float
    W1_ls: Array
    W2_ls: Array
    W1_ls_fro2: float
    W2_ls_fro2: float
    int_y2: float
    int_gamma2_ls: float
    int_gamma2_resid: float | None
    int_gamma2_taud: float
    ls_z1: float | None = None
    int_z1_2: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """The scalar fields (not the weight arrays) as a plain dict."""
        return {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)
            if f.name not in ("W1_ls", "W2_ls")
        }


def _ratio(num: float, den: float | None) -> float | None:
    """sqrt(num / den), or None where den is missing or (relatively) zero."""
    if den is None or den <= _TINY or den <= _REL_TINY * num:
        return None
    return float(np.sqrt(num / den))


def _sq_integral(t: Array, *signals: Array) -> float:
    """Trapezoid integral of the summed squared norms of (T, k) signals."""
    return float(np.trapezoid(sum(np.sum(s**2, axis=1) for s in signals), t))


def _window(t: ArrayLike, t_start: float) -> tuple[Array, NDArray[np.bool_]]:
    """The times and the boolean mask of the samples with t >= t_start (at least 2)."""
    tt = np.asarray(t, dtype=np.float64)
    if tt.ndim != 1:
        raise ValueError(f"t: expected a 1-D array, got shape {tt.shape}")
    mask = tt >= t_start
    if np.count_nonzero(mask) < 2:
        raise ValueError(f"t_start = {t_start}: fewer than 2 samples in the window")
    return tt, mask


def _residuals(name: str, f: Array, f_hat: ArrayLike | None, n_samples: int) -> Array | None:
    return None if f_hat is None else f - _matrix(name, f_hat, n_samples)


def gamma_star(
    t: ArrayLike,
    z1: ArrayLike,
    z2: ArrayLike,
    tau_d: ArrayLike | None,
    Theta: ArrayLike,
    f1: ArrayLike,
    f2: ArrayLike,
    f1_hat: ArrayLike | None,
    f2_hat: ArrayLike | None,
    *,
    lambda1: float = 1.0,
    lambda2: float = 1.0,
    mu: float = 1e-3,
    t_start: float = 0.0,
) -> GammaReport:
    """The L2-gain index gamma* of eq. (32) of one run, in the ls, resid and taud variants.

    The ridge weights W_i* are fitted over **all** samples (the whole run, so the windowed
    index uses the same W* as the full one); the integrals run by the trapezoid rule over the
    samples with ``t >= t_start``, up to the last sample.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times (s).
    z1 : array_like, shape (T, m)
        Position error ``x - x_d`` (m), eq. (8).
    z2 : array_like, shape (T, n)
        Joint-rate error ``qd_m - qbar`` (rad/s), eq. (12).
    tau_d : array_like, shape (T, n), or None
        Joint disturbance torque (N m); None means zero.
    Theta : array_like, shape (T, L)
        CNN basis per sample (shared by both networks).
    f1 : array_like, shape (T, m)
        ``xdot - J0 qd_m`` (m/s), design notes section 2.6.
    f2 : array_like, shape (T, n)
        ``qdd_m - M0^-1 (tau_m + tau_d - c0)`` (rad/s^2), design notes section 2.6.
    f1_hat, f2_hat : array_like, shapes (T, m) and (T, n), or None
        Logged network outputs ``What_i^T Theta``; None makes ``resid`` None.
    lambda1, lambda2 : float, optional
        Output weights of ``y``. Default 1 (spec decision).
    mu : float, optional
        Ridge weight of :func:`ridge_weights`. Default 1e-3; report it with every number.
    t_start : float, optional
        Start of the integration window (s). Default 0; the spec also asks for 5 s, since the
        initial transient (V(0) in eq. (31)) dominates the index over [0, T].

    Returns
    -------
    GammaReport
        With ``ls_z1``, the ls variant for the output ``y = lambda1 z1`` alone.

    Raises
    ------
    ValueError
        For mismatched shapes, or fewer than two samples with ``t >= t_start``.

    References
    ----------
    Zhang et al. (2015), eqs. (7), (31), (32); design notes (``docs/design.md``) sections 2.6 and 3.
    """
    tt, w = _window(t, t_start)
    T = tt.size
    Th = _matrix("Theta", Theta, T)
    F1, F2 = _matrix("f1", f1, T), _matrix("f2", f2, T)
    W1, W2 = ridge_weights(Th, F1, mu), ridge_weights(Th, F2, mu)
    Z1, Z2 = _matrix("z1", z1, T), _matrix("z2", z2, T)
    TD = np.zeros((T, Z2.shape[1])) if tau_d is None else _matrix("tau_d", tau_d, T)
    r1, r2 = _residuals("f1_hat", F1, f1_hat, T), _residuals("f2_hat", F2, f2_hat, T)
    tw = tt[w]
    num_z1 = _sq_integral(tw, lambda1 * Z1[w])
    num = _sq_integral(tw, lambda1 * Z1[w], lambda2 * Z2[w])
    den_ls = _sq_integral(tw, TD[w], (F1 - Th @ W1)[w], (F2 - Th @ W2)[w])
    den_res = None if r1 is None or r2 is None else _sq_integral(tw, TD[w], r1[w], r2[w])
    den_td = _sq_integral(tw, TD[w])
    return GammaReport(
        ls=_ratio(num, den_ls),
        resid=_ratio(num, den_res),
        taud=_ratio(num, den_td),
        mu=float(mu),
        t_start=float(t_start),
        W1_ls=_readonly(W1),
        W2_ls=_readonly(W2),
        W1_ls_fro2=float(np.sum(W1**2)),
        W2_ls_fro2=float(np.sum(W2**2)),
        int_y2=num,
        int_gamma2_ls=den_ls,
        int_gamma2_resid=den_res,
        int_gamma2_taud=den_td,
        ls_z1=None if _ratio(num, den_ls) is None else _ratio(num_z1, den_ls),
        int_z1_2=num_z1,
    )
