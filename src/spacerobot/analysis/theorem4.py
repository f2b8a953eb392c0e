"""Theorem 4: model bounds and the gain conditions (19)-(20), checked numerically.

Theorem 4 asks for bounds on the nominal model over the workspace of a run:
``Delta_J = sup ||J_G0||_2``, ``sigma_J = inf sigma_min(J_G0)`` (the corrected eq. (20) needs
this lower bound; the paper prints the upper bound Delta_J, design notes section 7 item 9) and
``Delta_Minv = sup ||M0^-1||_2`` (the paper's Delta_B0, item 10). J* depends on theta0 only
through a rotation, so its norms and singular values are computed at theta0 = 0; H* depends on
the joint angles only.

Glossary
--------
J_G0, M0        : nominal generalized Jacobian J* (2, n) and reduced inertia H* (n, n).
k1, k2          : control gains of eqs. (11) and (16).
eta1, eta2      : leakage gains of eqs. (17), (18).
rho1            : the paper's varrho_1 of eq. (16) (Table 1: rho1 = 2.2).
lambda1, lambda2: output weights of ``y = [lambda1 z1; lambda2 z2]``.
gamma           : the L2-gain attenuation level.
W_M1, W_M2      : bounds on ``tr(W_i*^T W_i*)``.

References
----------
Zhang et al. (2015), Theorem 4, eqs. (19), (20), (26)-(29); design notes (``docs/design.md``) sections
1.11, 4 and 7 (items 9 and 10).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot.dynamics import generalized_jacobian, reduced_inertia

if TYPE_CHECKING:
    from spacerobot import PlanarRobot

__all__ = [
    "Bounds",
    "Theorem4Report",
    "bounds_along",
    "check_gains",
    "format_gain_table",
    "model_bounds",
]

Array = NDArray[np.float64]

#: A margin at or above ``-_TOL * max(1, |k|)`` counts as satisfied (rounding at gamma_min).
_TOL = 1e-12


@dataclasses.dataclass(frozen=True)
class Bounds:
    """Bounds on the nominal model over a region of joint space (design notes section 1.11).

    Attributes
    ----------
    delta_J : float
        ``Delta_JG0 = sup ||J_G0||_2`` (m/rad).
    sigma_J : float
        ``inf sigma_min(J_G0)`` (m/rad); 0 where the region meets a dynamic singularity.
    delta_Minv : float
        ``Delta_M0^-1 = sup ||M0^-1||_2`` (1/(kg m^2)); the paper's Delta_B0.
    min_abs_det : float or None
        ``min |det J_G0|`` (m^2); None when J_G0 is not square.
    region : str
        What the bounds cover (the grid or the run).
    n_samples : int
        Number of states evaluated (grid points or run samples, before any refinement).

    References
    ----------
    Zhang et al. (2015), Assumption 2 and eq. (20); design notes (``docs/design.md``) section 1.11.
    """

    delta_J: float
    sigma_J: float
    delta_Minv: float
    min_abs_det: float | None
    region: str
    n_samples: int

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain dict."""
        return dataclasses.asdict(self)


def _quantities(robot: PlanarRobot, q: Array) -> tuple[Array, Array, Array, Array | None]:
    """``||J*||_2``, ``sigma_min(J*)``, ``||H*^-1||_2`` and ``|det J*|`` at states (N, 3+n)."""
    J = generalized_jacobian(robot, q)
    H = reduced_inertia(robot, q)
    s = np.asarray(np.linalg.svd(J, compute_uv=False), dtype=np.float64)
    minv = 1.0 / np.asarray(np.linalg.eigvalsh(H), dtype=np.float64)[:, 0]
    det = np.abs(np.linalg.det(J)) if J.shape[1] == J.shape[2] else None
    return s[:, 0], s[:, -1], minv, None if det is None else np.asarray(det, dtype=np.float64)


def _bounds_from(
    robot: PlanarRobot, q: Array, region: str
) -> tuple[Bounds, tuple[int, int, int, int]]:
    """Bounds over the states q, and the indices of the extremal states."""
    smax, smin, minv, det = _quantities(robot, q)
    bounds = Bounds(
        delta_J=float(np.max(smax)),
        sigma_J=float(np.min(smin)),
        delta_Minv=float(np.max(minv)),
        min_abs_det=None if det is None else float(np.min(det)),
        region=region,
        n_samples=int(q.shape[0]),
    )
    i_det = 0 if det is None else int(np.argmin(det))
    return bounds, (int(np.argmax(smax)), int(np.argmin(smin)), int(np.argmax(minv)), i_det)


def bounds_along(robot: PlanarRobot, q: ArrayLike) -> Bounds:
    """Model bounds along a run: extrema of the nominal J* and H* over its samples.

    Parameters
    ----------
    robot : PlanarRobot
        The model the controller uses (the nominal robot).
    q : array_like, shape (T, 3+n)
        Logged generalized coordinates ``[x0, y0, theta0, q1..qn]``.

    Returns
    -------
    Bounds

    References
    ----------
    Design notes (``docs/design.md``) section 1.11 ("along the default circle run").
    """
    Q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    return _bounds_from(robot, Q, f"along a run of {Q.shape[0]} samples")[0]


def _grid_states(q1: Array, q2: Array) -> Array:
    """States [0, 0, 0, q1, q2] on the tensor grid q1 x q2, shape (n1 n2, 5)."""
    Q1, Q2 = np.meshgrid(q1, q2, indexing="ij")
    q = np.zeros((Q1.size, 5))
    q[:, 3], q[:, 4] = Q1.ravel(), Q2.ravel()
    return q


def _refine(
    robot: PlanarRobot, x0: Array, which: int, sign: float, box: list[tuple[float, float]]
) -> float:
    """Local optimum of quantity ``which`` of :func:`_quantities` from x0 = (q1, q2)."""

    def objective(x: Array) -> float:
        vals = _quantities(robot, np.array([[0.0, 0.0, 0.0, x[0], x[1]]]))[which]
        return sign * float(vals[0]) if vals is not None else 0.0

    from scipy.optimize import minimize

    res = minimize(objective, x0, method="L-BFGS-B", bounds=box)
    return sign * float(res.fun)


def _refined(
    robot: PlanarRobot, grid: Array, b: Bounds, idx: Sequence[int], box: list[tuple[float, float]]
) -> Bounds:
    """The grid bounds improved by a local optimisation from each extremal grid point."""

    def ref(which: int, sign: float) -> float:
        return _refine(robot, grid[idx[which], 3:], which, sign, box)

    return dataclasses.replace(
        b,
        delta_J=max(b.delta_J, ref(0, -1.0)),
        sigma_J=max(0.0, min(b.sigma_J, ref(1, 1.0))),
        delta_Minv=max(b.delta_Minv, ref(2, -1.0)),
        min_abs_det=None if b.min_abs_det is None else max(0.0, min(b.min_abs_det, ref(3, 1.0))),
        region=b.region + ", refined by L-BFGS-B",
    )


def _region(q1r: tuple[float, float], q2r: tuple[float, float], n1: int, n2: int) -> str:
    deg = [math.degrees(v) for v in (*q1r, *q2r)]
    return (
        f"theta0 = 0, q1 in [{deg[0]:.1f}, {deg[1]:.1f}] deg, "
        f"q2 in [{deg[2]:.1f}, {deg[3]:.1f}] deg, {n1} x {n2} grid"
    )


def model_bounds(
    robot: PlanarRobot,
    *,
    q2_range: tuple[float, float] | None = None,
    q1_range: tuple[float, float] = (-math.pi, math.pi),
    samples: int | tuple[int, int] = 121,
    refine: bool = True,
) -> Bounds:
    """Model bounds of Theorem 4 over a region of the (q1, q2) torus, for a two-link robot.

    The extrema are taken on a ``samples`` grid (end points included) at theta0 = 0 and then,
    with ``refine``, polished by a bounded L-BFGS-B search from the best grid point of each
    quantity (a refinement is kept only where it improves the grid value).

    Parameters
    ----------
    robot : PlanarRobot
        The nominal robot; must have two joints.
    q2_range : (float, float), optional
        Range of q2 (rad), e.g. ``(radians(70), radians(146))``; the whole circle when None.
    q1_range : (float, float), optional
        Range of q1 (rad). Default the whole circle.
    samples : int or (int, int), optional
        Grid points along q1 and q2. Default 121 each.
    refine : bool, optional
        Polish the grid extrema by local optimisation. Default True.

    Returns
    -------
    Bounds

    Raises
    ------
    ValueError
        If the robot does not have two joints.

    References
    ----------
    Zhang et al. (2015), Assumption 2 and eq. (20); design notes (``docs/design.md``) section 1.11.
    """
    if robot.n_joints != 2:
        raise ValueError(f"model_bounds needs a two-joint robot, got n = {robot.n_joints}")
    q2r = (-math.pi, math.pi) if q2_range is None else q2_range
    n1, n2 = (samples, samples) if isinstance(samples, int) else samples
    grid = _grid_states(np.linspace(*q1_range, n1), np.linspace(*q2r, n2))
    b, idx = _bounds_from(robot, grid, _region(q1_range, q2r, n1, n2))
    return _refined(robot, grid, b, idx, [q1_range, q2r]) if refine else b


@dataclasses.dataclass(frozen=True)
class Theorem4Report:
    """The gain conditions (19), printed (20) and corrected (20) of Theorem 4.

    Attributes
    ----------
    k1, k2, eta1, eta2, rho1, lambda1, lambda2, W_M1, W_M2 : float
        The inputs.
    bounds : Bounds
        The model bounds used.
    gamma : float or None
        The attenuation level at which the right-hand sides are evaluated.
    gamma_source : str
        ``"given"``, ``"gamma_min_corrected"``, ``"gamma_min_printed"`` (the fallback when
        the corrected form is infeasible) or ``"none"`` (both infeasible; no gamma).
    rhs_19, rhs_20_printed, rhs_20_corrected : float or None
        Right-hand sides at ``gamma`` (None without a gamma).
    margin_19, margin_20_printed, margin_20_corrected : float or None
        ``k - rhs`` (>= 0 where the condition holds).
    ok_19, ok_20_printed, ok_20_corrected : bool or None
        Whether each condition holds at ``gamma`` (to a 1e-12 relative rounding tolerance).
    feasible_printed, feasible_corrected : bool or None
        (19) and the respective (20) both hold at ``gamma``.
    gamma_min_printed, gamma_min_corrected : float or None
        The smallest gamma for which (19) and the respective (20) hold; None when infeasible
        for every gamma (a radicand <= 0).

    References
    ----------
    Zhang et al. (2015), Theorem 4, eqs. (19), (20); design notes (``docs/design.md``) section 4.
    """

    k1: float
    k2: float
    eta1: float
    eta2: float
    rho1: float
    lambda1: float
    lambda2: float
    W_M1: float
    W_M2: float
    bounds: Bounds
    gamma: float | None
    gamma_source: str
    rhs_19: float | None
    rhs_20_printed: float | None
    rhs_20_corrected: float | None
    margin_19: float | None
    margin_20_printed: float | None
    margin_20_corrected: float | None
    ok_19: bool | None
    ok_20_printed: bool | None
    ok_20_corrected: bool | None
    feasible_printed: bool | None
    feasible_corrected: bool | None
    gamma_min_printed: float | None
    gamma_min_corrected: float | None

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain dict (``bounds`` as a nested dict)."""
        return dataclasses.asdict(self)

    def format_table(self) -> str:
        """A plain-text table of the three conditions and the two gamma_min."""
        b = self.bounds
        lines = [
            f"Theorem 4 gain check: k1 = {self.k1:g}, k2 = {self.k2:g}, eta1 = {self.eta1:g}, "
            f"eta2 = {self.eta2:g}, rho1 = {self.rho1:g}, lambda1 = {self.lambda1:g}, "
            f"lambda2 = {self.lambda2:g}, W_M1 = {self.W_M1:g}, W_M2 = {self.W_M2:g}",
            f"bounds: Delta_J = {b.delta_J:.4f}, sigma_J = {b.sigma_J:.4f}, "
            f"Delta_Minv = {b.delta_Minv:.4f} ({b.region})",
            f"gamma = {_fmt(self.gamma)} ({self.gamma_source})",
            f"{'condition':<16}{'k':>10}{'rhs':>12}{'margin':>12}  holds",
        ]
        rows = [
            ("(19)", self.k1, self.rhs_19, self.margin_19, self.ok_19),
            (
                "(20) printed",
                self.k2,
                self.rhs_20_printed,
                self.margin_20_printed,
                self.ok_20_printed,
            ),
            (
                "(20) corrected",
                self.k2,
                self.rhs_20_corrected,
                self.margin_20_corrected,
                self.ok_20_corrected,
            ),
        ]
        lines += [
            f"{n:<16}{k:>10g}{_fmt(r):>12}{_fmt(m):>12}  {_fmt(ok)}" for n, k, r, m, ok in rows
        ]
        lines.append(
            f"gamma_min: printed {_fmt(self.gamma_min_printed)}, "
            f"corrected {_fmt(self.gamma_min_corrected)}"
        )
        return "\n".join(lines)


def _fmt(x: float | bool | None) -> str:
    if x is None:
        return "n/a"
    if isinstance(x, bool):
        return "yes" if x else "no"
    return f"{0.0 if abs(x) < 5e-13 else x:.4f}"


def format_gain_table(reports: Sequence[Theorem4Report]) -> str:
    """A plain-text table of gamma_min for several gain pairs (design notes section 4's table).

    Parameters
    ----------
    reports : sequence of Theorem4Report

    Returns
    -------
    str
        One row per report: k1, k2, corrected and printed gamma_min ("infeasible" where none).

    References
    ----------
    Design notes (``docs/design.md``) section 4 (prototype example table).
    """

    def cell(g: float | None) -> str:
        return "infeasible" if g is None else f"{g:.3f}"

    head = f"{'k1':>6}{'k2':>6}{'corrected gamma_min':>22}{'printed gamma_min':>20}"
    rows = [
        f"{r.k1:>6g}{r.k2:>6g}{cell(r.gamma_min_corrected):>22}{cell(r.gamma_min_printed):>20}"
        for r in reports
    ]
    return "\n".join([head, *rows])


@dataclasses.dataclass(frozen=True)
class _Terms:
    """The gamma-independent parts of (19) and (20): ``k >= const + coef / gamma^2``."""

    const19: float
    const20_printed: float
    const20_corrected: float
    coef19: float
    coef20: float


def _terms(
    eta1: float,
    eta2: float,
    rho1: float,
    lambda1: float,
    lambda2: float,
    W_M1: float,
    W_M2: float,
    b: Bounds,
) -> _Terms:
    base20 = lambda2**2 + eta2 * W_M2 / 2
    return _Terms(
        const19=lambda1**2 + eta1 * W_M1 / 2,
        const20_printed=base20 - rho1 * b.delta_J**2,
        const20_corrected=base20 - rho1 * b.sigma_J**2,
        coef19=0.25,
        coef20=(1.0 + b.delta_Minv**2) / 4,
    )


def _gamma_min(k1: float, k2: float, c19: float, c20: float, t: _Terms) -> float | None:
    """Smallest gamma with ``k1 >= c19 + coef19/gamma^2`` and ``k2 >= c20 + coef20/gamma^2``."""
    a, b = k1 - c19, k2 - c20
    if a <= 0 or b <= 0:
        return None
    return max(math.sqrt(t.coef19 / a), math.sqrt(t.coef20 / b))


def _holds(k: float, margin: float) -> bool:
    return margin >= -_TOL * max(1.0, abs(k))


def _choose_gamma(
    gamma: float | None, g_corr: float | None, g_print: float | None
) -> tuple[float | None, str]:
    if gamma is not None:
        if gamma <= 0:
            raise ValueError(f"gamma must be positive, got {gamma}")
        return float(gamma), "given"
    if g_corr is not None:
        return g_corr, "gamma_min_corrected"
    return (g_print, "gamma_min_printed") if g_print is not None else (None, "none")


def _at_gamma(k1: float, k2: float, g: float | None, t: _Terms) -> dict[str, Any]:
    """Right-hand sides, margins and verdicts at gamma g (all None without g)."""
    keys = ("19", "20_printed", "20_corrected")
    if g is None:
        out: dict[str, Any] = {f"{p}_{k}": None for p in ("rhs", "margin", "ok") for k in keys}
        return out | {"feasible_printed": None, "feasible_corrected": None}
    rhs = dict(
        zip(
            keys,
            (
                t.const19 + t.coef19 / g**2,
                t.const20_printed + t.coef20 / g**2,
                t.const20_corrected + t.coef20 / g**2,
            ),
            strict=True,
        )
    )
    ks = dict(zip(keys, (k1, k2, k2), strict=True))
    out = {f"rhs_{k}": rhs[k] for k in keys} | {f"margin_{k}": ks[k] - rhs[k] for k in keys}
    out |= {f"ok_{k}": _holds(ks[k], ks[k] - rhs[k]) for k in keys}
    out["feasible_printed"] = out["ok_19"] and out["ok_20_printed"]
    out["feasible_corrected"] = out["ok_19"] and out["ok_20_corrected"]
    return out


def check_gains(
    k1: float,
    k2: float,
    *,
    eta1: float = 0.5,
    eta2: float = 0.7,
    rho1: float = 2.2,
    lambda1: float = 1.0,
    lambda2: float = 1.0,
    gamma: float | None = None,
    W_M1: float = 1.0,
    W_M2: float = 1.0,
    bounds: Bounds,
) -> Theorem4Report:
    """Check the gain conditions (19) and (20), printed and corrected, of Theorem 4.

    ``(19)            k1 >= lambda1^2 + 1/(4 gamma^2) + eta1 W_M1/2``

    ``(20) printed    k2 >= lambda2^2 + (1 + Delta_Minv^2)/(4 gamma^2) - rho1 Delta_J^2
    + eta2 W_M2/2``

    ``(20) corrected  k2 >= lambda2^2 + (1 + Delta_Minv^2)/(4 gamma^2) - rho1 sigma_J^2
    + eta2 W_M2/2``

    ``gamma_min = max(1/(2 sqrt(k1 - lambda1^2 - eta1 W_M1/2)),
    sqrt((1 + Delta_Minv^2)/(4 (k2 + rho1 X^2 - lambda2^2 - eta2 W_M2/2))))`` with
    X = sigma_J (corrected) or Delta_J (printed); infeasible if a radicand is <= 0.

    Parameters
    ----------
    k1, k2 : float
        Control gains of eqs. (11), (16).
    eta1, eta2 : float, optional
        Leakage gains of eqs. (17), (18) (Table 1: 0.5, 0.7).
    rho1 : float, optional
        varrho_1 of eq. (16) (Table 1: 2.2).
    lambda1, lambda2 : float, optional
        Output weights (spec decision: 1).
    gamma : float, optional
        Attenuation level at which the right-hand sides and margins are evaluated. When None,
        gamma_min of the corrected form is used (gamma_min of the printed form if the corrected
        one is infeasible; no gamma, and None margins, if both are).
    W_M1, W_M2 : float, optional
        Bounds on ``tr(W_i*^T W_i*)``: an assumption, or ``||W_i*_LS||_F^2`` of
        :class:`~spacerobot.analysis.gamma.GammaReport` times a safety factor. Default 1.
    bounds : Bounds
        Delta_J, sigma_J and Delta_Minv, from :func:`model_bounds` or :func:`bounds_along`.

    Returns
    -------
    Theorem4Report

    References
    ----------
    Zhang et al. (2015), Theorem 4, eqs. (19), (20), (29); design notes (``docs/design.md``) sections 4
    and 7 (items 9 and 10).
    """
    t = _terms(eta1, eta2, rho1, lambda1, lambda2, W_M1, W_M2, bounds)
    g_print = _gamma_min(k1, k2, t.const19, t.const20_printed, t)
    g_corr = _gamma_min(k1, k2, t.const19, t.const20_corrected, t)
    g, source = _choose_gamma(gamma, g_corr, g_print)
    return Theorem4Report(
        k1=float(k1),
        k2=float(k2),
        eta1=float(eta1),
        eta2=float(eta2),
        rho1=float(rho1),
        lambda1=float(lambda1),
        lambda2=float(lambda2),
        W_M1=float(W_M1),
        W_M2=float(W_M2),
        bounds=bounds,
        gamma=g,
        gamma_source=source,
        gamma_min_printed=g_print,
        gamma_min_corrected=g_corr,
        **_at_gamma(float(k1), float(k2), g, t),
    )
