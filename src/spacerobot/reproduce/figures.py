"""The figures of the reproduction: Figs 1 to 12 of the paper and the overlays of design notes section 5.4.

Every function takes logged time series (``SimulationResult.data`` dicts) and returns a
matplotlib Figure, sized for a paper column (3.5 in wide); :func:`save` writes it as PNG and PDF.
Every figure is a ``matplotlib.figure.Figure`` on an explicit Agg canvas: no pyplot, no global
backend switch, nothing left open.

Glossary
--------
z1     : position error ``x - x_d`` (m), eq. (8).
z1dot  : velocity error ``xdot - xdot_d`` (m/s).
W_e1/2 : the paper's names for the weight estimates W1_hat, W2_hat (Figs 4 and 12).

References
----------
Zhang et al. (2015), Figs 1-12; design notes (``docs/design.md``) section 5.4 (caption numbering).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import NDArray

__all__ = [
    "STYLE",
    "FigureJob",
    "claim_jobs",
    "claim_panel",
    "figure_jobs",
    "save",
]

Array = NDArray[np.float64]
Data = Mapping[str, Array]

#: rc settings for paper-column figures.
STYLE: dict[Any, Any] = {
    "font.size": 8,
    "axes.titlesize": 8,
    "axes.labelsize": 8,
    "legend.fontsize": 7,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "lines.linewidth": 1.0,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.framealpha": 0.8,
    "pdf.compression": 6,
}

WIDTH = 3.5
_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
#: Line styles of overlays, so that identical curves (C1 and C6) both stay visible.
_STYLES = ("-", "--", "-.")


#: Fixed margins in inches (left, right, top, bottom, gap between panels): a fixed layout is
#: several times cheaper to save than the constrained or tight one.
_MARGINS = (0.72, 0.12, 0.22, 0.42, 0.42)


def _layout(fig: Figure, rows: int) -> None:
    w, h = fig.get_size_inches()
    left, right, top, bottom, gap = _MARGINS
    panel = (h - top - bottom - gap * (rows - 1)) / rows
    fig.subplots_adjust(
        left=left / w,
        right=1 - right / w,
        top=1 - top / h,
        bottom=bottom / h,
        hspace=gap / panel if rows > 1 else 0.2,
    )


def _figure(rows: int = 1, height: float = 2.4, sharex: bool = True) -> tuple[Figure, list[Axes]]:
    fig = Figure(figsize=(WIDTH, height))
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, sharex=sharex, squeeze=False)[:, 0]
    _layout(fig, rows)
    return fig, list(axes)


def save(fig: Figure, folder: Path, stem: str, *, dpi: int = 150, pdf: bool = True) -> list[Path]:
    """Write a figure as ``stem.png`` (and ``stem.pdf``) into a folder.

    Parameters
    ----------
    fig : Figure
    folder : Path
    stem : str
        File name without extension, e.g. ``fig01_C1_trajectory``.
    dpi : int
        PNG resolution.
    pdf : bool
        Also write the vector PDF.

    Returns
    -------
    list of Path
        The files written.
    """
    paths = [folder / f"{stem}.png"]
    fig.savefig(paths[0], dpi=dpi)
    if pdf:
        paths.append(folder / f"{stem}.pdf")
        fig.savefig(paths[1])
    return paths


def _norm(x: Array) -> Array:
    return np.asarray(np.linalg.norm(x, axis=1), dtype=np.float64)


def trajectory(d: Data, case: str) -> Figure:
    """Figs 1 and 9: desired (solid) and actual (dashed) end-effector path in the XY plane."""
    fig, (ax,) = _figure(1, 3.2)
    ax.plot(d["xd"][:, 0], d["xd"][:, 1], "-", color="k", lw=1.0, label="desired $x_d$")
    ax.plot(d["x"][:, 0], d["x"][:, 1], "--", color="tab:red", lw=1.0, label="actual $x$")
    ax.plot(*d["x"][0], "o", color="tab:red", ms=3, label="start of $x$")
    ax.plot(*d["xd"][0], "s", color="k", ms=3, label="start of $x_d$")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_title(f"{case}: end-effector trajectory")
    ax.legend(loc="center", fontsize=6)
    return fig


def _components(
    d: Data, signal: Array, case: str, what: str, unit: str, zoom_unit: tuple[str, float]
) -> Figure:
    """Two panels: both components over the run, and zoomed (scaled unit) after 2 s."""
    t = d["t"]
    fig, (a0, a1) = _figure(2, 3.2)
    for j, lab in enumerate(("x", "y")):
        a0.plot(t, signal[:, j], color=_COLORS[j], label=f"{lab} component")
    a0.set_ylabel(f"{what} ({unit})")
    a0.set_title(f"{case}: {what}")
    a0.legend(loc="upper right", ncols=2)
    m = t >= min(2.0, 0.5 * t[-1])
    name, scale = zoom_unit
    for j in range(2):
        a1.plot(t[m], scale * signal[m, j], color=_COLORS[j], lw=0.7)
    a1.set_ylabel(f"zoom, t > {t[m][0]:.0f} s ({name})")
    a1.set_xlabel("t (s)")
    return fig


def position_error(d: Data, case: str) -> Figure:
    """Figs 2, 5-8 and 10: components of z1 = x - x_d over time."""
    return _components(d, d["z1"], case, "position error $z_1$", "m", ("mm", 1e3))


def velocity_error(d: Data, case: str) -> Figure:
    """Figs 3 and 11: components of the velocity error xdot - xdot_d over time."""
    return _components(
        d, d["xdot"] - d["xd_dot"], case, "velocity error $\\dot z_1$", "m/s", ("mm/s", 1e3)
    )


def weights(d: Data, case: str) -> Figure:
    """Figs 4 and 12: every entry of W_e1 = W1_hat and W_e2 = W2_hat over time, two panels."""
    t = d["t"]
    fig, axes = _figure(2, 3.4)
    for ax, key, name in zip(axes, ("W1", "W2"), ("$W_{e1}$", "$W_{e2}$"), strict=True):
        W = d[key].reshape(t.size, -1)
        ax.plot(t, W, lw=0.4)
        ax.set_ylabel(f"{name} entries (-)")
        ax.set_title(f"{case}: {name} ({W.shape[1]} entries)")
    axes[-1].set_xlabel("t (s)")
    return fig


def weight_norms(d: Data, case: str) -> Figure:
    """Companion of Figs 4 and 12: the Frobenius norms of W1_hat and W2_hat."""
    fig, (ax,) = _figure(1, 2.2)
    ax.plot(d["t"], d["W1_fro"], label="$\\|W_{e1}\\|_F$")
    ax.plot(d["t"], d["W2_fro"], label="$\\|W_{e2}\\|_F$")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("Frobenius norm (-)")
    ax.set_title(f"{case}: weight norms")
    ax.legend()
    return fig


def _error_overlay(
    ax: Axes, runs: Sequence[tuple[str, Data]], t_max: float, *, band: bool = True
) -> None:
    """|z1| of several runs on a log axis, with two empty decades below for the legend."""
    low = np.inf
    for i, (label, d) in enumerate(runs):
        m = d["t"] <= t_max + 1e-9
        e = np.maximum(_norm(d["z1"][m]), 1e-12)
        low = min(low, float(e.min()))
        ax.semilogy(d["t"][m], e, color=_COLORS[i % 6], ls=_STYLES[i % 3], label=label)
    if band:
        ax.axhline(5e-3, color="k", lw=0.6, ls=":", label="5 mm")
    ax.set_ylim(bottom=low / 100)
    ax.set_ylabel("$|z_1|$ (m)")
    ax.legend(loc="lower left", ncols=2)


def _window_rms_steps(ax: Axes, d: Data, window: float, color: str) -> None:
    """The rms of |z1| over consecutive windows, as thick horizontal segments."""
    t, e = d["t"], _norm(d["z1"])
    for k in range(int(t[-1] // window)):
        m = (t >= k * window) & (t <= (k + 1) * window)
        if k > 0 and np.count_nonzero(m) > 1:
            rms = float(np.sqrt(np.mean(e[m] ** 2)))
            ax.plot([k * window, (k + 1) * window], [rms, rms], color=color, lw=2.5, alpha=0.6)


def k1_overlay(runs: Mapping[str, Data], t_max: float = 10.0) -> Figure:
    """|z1|(t) for k1 = 1, 3, 10, 15 at k2 = 5 (cases C2, C5, C1, C3)."""
    fig, (ax,) = _figure(1, 2.6)
    order = (("C2", 1), ("C5", 3), ("C1", 10), ("C3", 15))
    _error_overlay(ax, [(f"$k_1$ = {k} ({c})", runs[c]) for c, k in order], t_max)
    ax.set_xlabel("t (s)")
    ax.set_title("Effect of $k_1$ ($k_2$ = 5)")
    return fig


def k2_overlay(runs: Mapping[str, Data], t_max: float = 5.0) -> Figure:
    """|z1|(t) for k2 = 5 and 50 at k1 = 10: matched start (top) and from rest (bottom)."""
    fig, axes = _figure(2, 3.4)
    pairs = ((("C1", "C4"), "matched start"), (("C1_rest", "C4_rest"), "start from rest"))
    for ax, ((a, b), title) in zip(axes, pairs, strict=True):
        _error_overlay(ax, [(f"$k_2$ = 5 ({a})", runs[a]), (f"$k_2$ = 50 ({b})", runs[b])], t_max)
        ax.set_title(f"Effect of $k_2$ ($k_1$ = 10), {title}")
    axes[-1].set_xlabel("t (s)")
    return fig


def base_attitude(runs: Mapping[str, Data]) -> Figure:
    """theta0(t), the base attitude (the base counter-rotates as the arm orbits the CoM)."""
    fig, (ax,) = _figure(1, 2.3)
    for i, (label, d) in enumerate(runs.items()):
        ax.plot(d["t"], np.degrees(d["q"][:, 2]), color=_COLORS[i], label=label)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("$\\theta_0$ (deg)")
    ax.set_title("Base attitude")
    ax.legend()
    return fig


def invariants(t: Array, P: Array, L: Array, com: Array, case: str) -> Figure:
    """Momentum and CoM drift from their initial values (integration-error level)."""
    fig, (ax,) = _figure(1, 2.4)
    tiny = 1e-18
    ax.semilogy(t, np.maximum(_norm(P - P[0]), tiny), label="$|P - P(0)|$ (kg m/s)")
    ax.semilogy(t, np.maximum(np.abs(L - L[0]), tiny), label="$|L - L(0)|$ (kg m$^2$/s)")
    ax.semilogy(t, np.maximum(_norm(com - com[0]), tiny), label="$|r_G - r_G(0)|$ (m)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("drift (units in legend)")
    ax.set_title(f"{case}: momentum and CoM invariants")
    ax.legend(loc="lower right", fontsize=6)
    return fig


def torques(runs: Mapping[str, Data]) -> Figure:
    """Joint control torques tau_1, tau_2, one panel per run."""
    fig, axes = _figure(len(runs), 1.6 * len(runs) + 0.4)
    for ax, (label, d) in zip(axes, runs.items(), strict=True):
        for j in range(d["tau"].shape[1]):
            ax.plot(d["t"], d["tau"][:, j], color=_COLORS[j], lw=0.7, label=f"$\\tau_{j + 1}$")
        ax.set_ylabel("torque (N m)")
        ax.set_title(f"{label}: control torques")
        ax.legend(loc="upper right", ncols=2)
    axes[-1].set_xlabel("t (s)")
    return fig


def error_comparison(
    runs: Mapping[str, Data], title: str, t_max: float | None = None, window: float | None = None
) -> Figure:
    """|z1|(t) of several runs on one log axis; optionally the rms per ``window`` seconds."""
    fig, (ax,) = _figure(1, 2.6)
    t_end = t_max if t_max is not None else max(float(d["t"][-1]) for d in runs.values())
    _error_overlay(ax, list(runs.items()), t_end)
    if window is not None:
        for i, d in enumerate(runs.values()):
            _window_rms_steps(ax, d, window, _COLORS[i % 6])
        ax.plot([], [], color="gray", lw=2.5, alpha=0.6, label=f"rms per {window:g} s")
        ax.legend(loc="lower left", ncols=2)
    ax.set_xlabel("t (s)")
    ax.set_title(title)
    return fig


@dataclasses.dataclass(frozen=True)
class FigureJob:
    """One figure to draw: its file stem, caption, builder and the cases it reads."""

    stem: str
    title: str
    build: Callable[[], Figure]
    needs: tuple[str, ...]


def _job(stem: str, title: str, build: Callable[[], Figure], *needs: str) -> FigureJob:
    return FigureJob(stem, title, build, needs)


def _draw_case(plot: Callable[[Data, str], Figure], data: Mapping[str, Data], case: str) -> Figure:
    return plot(data[case], case)


def _case_job(
    stem: str, title: str, plot: Callable[[Data, str], Figure], data: Mapping[str, Data], case: str
) -> FigureJob:
    """A figure of one case, read from ``data`` when it is built."""
    return FigureJob(stem, title, functools.partial(_draw_case, plot, data, case), (case,))


def _paper_jobs(data: Mapping[str, Data]) -> list[FigureJob]:
    """Figs 1-12 (caption numbering, design notes section 5.4)."""
    jobs = []
    for case, n in (("C1", 1), ("C6", 9)):
        jobs += [
            _case_job(
                f"fig{n:02d}_{case}_trajectory",
                f"Fig {n}: {case} end-effector trajectory",
                trajectory,
                data,
                case,
            ),
            _case_job(
                f"fig{n + 1:02d}_{case}_position_error",
                f"Fig {n + 1}: {case} position error",
                position_error,
                data,
                case,
            ),
            _case_job(
                f"fig{n + 2:02d}_{case}_velocity_error",
                f"Fig {n + 2}: {case} velocity error",
                velocity_error,
                data,
                case,
            ),
            _case_job(
                f"fig{n + 3:02d}_{case}_weights",
                f"Fig {n + 3}: {case} weight estimates",
                weights,
                data,
                case,
            ),
            _case_job(
                f"fig{n + 3:02d}_{case}_weight_norms",
                f"Fig {n + 3} (companion): {case} weight norms",
                weight_norms,
                data,
                case,
            ),
        ]
        if case == "C1":
            jobs += [
                _case_job(
                    f"fig{k:02d}_{c}_position_error",
                    f"Fig {k}: {c} position error",
                    position_error,
                    data,
                    c,
                )
                for k, c in ((5, "C2"), (6, "C3"), (7, "C4"), (8, "C5"))
            ]
    return jobs


def figure_jobs(
    data: Mapping[str, Data], invariants_c1: Callable[[], tuple[Array, Array, Array]]
) -> list[FigureJob]:
    """All figures of the reproduction, in report order.

    Nothing is read until a job is built, so ``figure_jobs({}, f)`` lists the figures.

    Parameters
    ----------
    data : mapping of case id to logged data
        Needs every case of :mod:`spacerobot.reproduce.cases`.
    invariants_c1 : callable returning (P, L, r_G) of C1
        Linear momentum (T, 2), angular momentum (T,) and CoM (T, 2) of the C1 run.

    Returns
    -------
    list of FigureJob
    """

    def pick(*ids: str) -> dict[str, Data]:
        return {k: data[k] for k in ids}

    def inv() -> Figure:
        P, L, com = invariants_c1()
        return invariants(data["C1"]["t"], P, L, com, "C1")

    extra = [
        _job(
            "fig13_k1_overlay",
            "|z1| for k1 = 1, 3, 10, 15 (first 10 s)",
            lambda: k1_overlay(data, min(10.0, float(data["C1"]["t"][-1]))),
            "C1",
            "C2",
            "C3",
            "C5",
        ),
        _job(
            "fig14_k2_overlay",
            "|z1| for k2 = 5, 50: matched start and from rest",
            lambda: k2_overlay(data),
            "C1",
            "C4",
            "C1_rest",
            "C4_rest",
        ),
        _job(
            "fig15_C1_theta0",
            "Base attitude theta0(t)",
            lambda: base_attitude(pick("C1", "C1_rest")),
            "C1",
            "C1_rest",
        ),
        _job("fig16_C1_invariants", "Momentum and CoM invariants (C1)", inv, "C1"),
        _job(
            "fig17_torques",
            "Control torques (C1, C1_rest)",
            lambda: torques(pick("C1", "C1_rest")),
            "C1",
            "C1_rest",
        ),
        _job(
            "fig18_disturbance",
            "|z1| with and without tau_d (C1, C6, C1_visible)",
            lambda: error_comparison(pick("C1", "C6", "C1_visible"), "Effect of the disturbance"),
            "C1",
            "C6",
            "C1_visible",
        ),
        _job(
            "fig19_asymptotic",
            "|z1| without tau_d: model uncertainty vs ideal model",
            lambda: error_comparison(
                pick("C6_long", "C6_ideal"), "No disturbance: uncertain vs ideal", window=10.0
            ),
            "C6_long",
            "C6_ideal",
        ),
        _job(
            "fig20_cnn",
            "|z1| with and without the networks (from rest)",
            lambda: error_comparison(pick("C1_rest", "C1_nocnn_rest"), "With and without the CNN"),
            "C1_rest",
            "C1_nocnn_rest",
        ),
    ]
    return _paper_jobs(data) + extra


# ---- the verdict stage: baselines and the gamma* grid --------------------------------------

_CASE_TITLES = {"C1": "C1", "C1_visible": "C1,\nvisible $\\tau_d$", "C1_rest": "C1\nfrom rest",
                "MC": "MC plants\n(median)", "MC_rest": "MC plants\nfrom rest"}  # fmt: skip


def baselines(b: Mapping[str, Any]) -> Figure:
    """rms |z1| on [5, 10] s (top, log axis) and rms tau (bottom) per controller and case.

    Parameters
    ----------
    b : mapping
        ``summary.json``'s ``baselines``; a case whose run failed is marked "x".
    """
    cases, ctrls = list(b["cases"]), list(b["controllers"])
    fig = Figure(figsize=(1.5 * WIDTH, 4.4))
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 1, sharex=True)
    fig.subplots_adjust(left=0.12, right=0.98, top=0.9, bottom=0.13, hspace=0.12)
    width = 0.8 / len(ctrls)
    x = np.arange(len(cases))
    panels = (
        ("rms_z1_5_10", 1e3, "rms $|z_1|$, 5-10 s (mm)"),
        ("rms_tau", 1.0, "rms $\\tau$ (N m)"),
    )
    for ax, (key, scale, label) in zip(axes, panels, strict=True):
        for i, name in enumerate(ctrls):
            vals = [b["controllers"][name]["cases"][c][key] for c in cases]
            xs = x + (i - (len(ctrls) - 1) / 2) * width
            ys = [np.nan if v is None else scale * v for v in vals]
            ax.bar(
                xs, ys, width, color=_COLORS[i % 6], label=b["controllers"][name].get("short", name)
            )
            for xi, v in zip(xs, vals, strict=True):
                if v is None:
                    ax.plot(xi, 0, "x", color=_COLORS[i % 6], transform=ax.get_xaxis_transform(),
                            clip_on=False)  # fmt: skip
        ax.set_ylabel(label)
    axes[0].set_yscale("log")
    axes[1].set_xticks(x, [_CASE_TITLES.get(c, c) for c in cases])
    axes[1].axhline(b["budget"]["rms_tau"], color="k", lw=0.7, ls=":", label="budget")
    handles, labels = axes[0].get_legend_handles_labels()
    budget = axes[1].get_lines()[-1]
    fig.legend([*handles, budget], [*labels, "rms tau budget (p95, training plants)"],
               loc="upper center", ncols=3, fontsize=6, frameon=False,
               bbox_to_anchor=(0.5, 1.0))  # fmt: skip
    axes[0].set_title("x: the run failed", fontsize=6, loc="right")
    return fig


def _grid_matrix(
    rows: Sequence[Mapping[str, Any]], key: str
) -> tuple[list[float], list[float], Array]:
    k1s = sorted({r["k1"] for r in rows})
    k2s = sorted({r["k2"] for r in rows})
    m = np.full((len(k2s), len(k1s)), np.nan)
    for r in rows:
        v = r[key]
        if v is not None:
            m[k2s.index(r["k2"]), k1s.index(r["k1"])] = float(v)
    return k1s, k2s, m


def gamma_grid(rows: Sequence[Mapping[str, Any]]) -> Figure:
    """gamma*_LS over the k1 x k2 grid for y = [z1; z2] and y = z1, with Theorem 4's region.

    Cells where the corrected (19)-(20) with the fitted W_M are infeasible for every gamma are
    hatched; a dot marks the cells feasible with W_M = 1.
    """
    from matplotlib.colors import LogNorm

    fig = Figure(figsize=(WIDTH, 5.2))
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 1)
    fig.subplots_adjust(left=0.17, right=0.86, top=0.93, bottom=0.09, hspace=0.45)
    k1s, k2s, feas_ls = _grid_matrix(rows, "gamma_min_LS")
    _, _, feas_1 = _grid_matrix(rows, "gamma_min_WM1")
    for ax, key, out in zip(axes, ("gamma_star_ls", "gamma_star_ls_z1"), ("[z_1; z_2]", "z_1"),
                            strict=True):  # fmt: skip
        _, _, m = _grid_matrix(rows, key)
        finite = m[np.isfinite(m)]
        norm = LogNorm(finite.min(), finite.max()) if finite.size and finite.min() > 0 else None
        im = ax.imshow(m, origin="lower", cmap="viridis", norm=norm, aspect="auto")
        for (i, j), v in np.ndenumerate(m):
            if np.isfinite(v):
                ax.text(j, i, f"{v:.3g}", ha="center", va="center", fontsize=6, color="w")
            if not np.isfinite(feas_ls[i, j]):
                ax.add_patch(_hatch(j, i))
            if np.isfinite(feas_1[i, j]):
                ax.plot(j + 0.32, i + 0.3, "o", color="tab:red", ms=3)
        ax.set_xticks(range(len(k1s)), [f"{v:g}" for v in k1s])
        ax.set_yticks(range(len(k2s)), [f"{v:g}" for v in k2s])
        ax.set_xlabel("$k_1$")
        ax.set_ylabel("$k_2$")
        ax.grid(False)
        ax.set_title(f"$\\gamma^*_{{LS}}$, $y = {out}$ (hatched: Thm 4 infeasible, fitted $W_M$; "
                     "dot: feasible, $W_M$ = 1)", fontsize=6)  # fmt: skip
        fig.colorbar(im, ax=ax, fraction=0.08, pad=0.02)
    return fig


def _hatch(j: int, i: int) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="///", edgecolor="w", lw=0)


#: The verdict stage's figures: stem and caption.
VERDICT_FIGURES = (
    (
        "fig21_baselines",
        "Controllers tuned to the CNN law's torque budget: rms |z1| and rms tau by case",
    ),
    ("fig22_gamma_grid", "gamma* over the k1 x k2 grid and Theorem 4's feasible region"),
)


#: The figures of the implementation part: (stem, title).
IMPLEMENTATION_FIGURES = (
    ("fig23_rms_vs_period", "Tracking error against the control period (no delay)"),
    ("fig24_rms_vs_delay", "Tracking error against the delay at 100 Hz"),
)


def implementation(imp: Mapping[str, Any], which: str) -> Figure:
    """The median rms |z1| on [5, 10] s over the plants (and its quartiles as a band) per
    controller, against the control period (``which = "period"``) or the delay at 100 Hz
    (``"delay"``); a setting where some runs failed is marked with their share.

    Parameters
    ----------
    imp : mapping
        ``summary.json``'s ``implementation``.
    which : {"period", "delay"}
    """
    key, xkey, xlabel = (
        ("rms_vs_period", "period_s", "control period (ms)")
        if which == "period"
        else ("rms_vs_delay", "delay_s", "delay at 100 Hz (ms)")
    )
    fig = Figure(figsize=(WIDTH, 2.8))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    fig.subplots_adjust(left=0.15, right=0.97, top=0.88, bottom=0.16)
    for i, (name, c) in enumerate(imp["controllers"].items()):
        rows = c[key]
        x = np.array([1e3 * r[xkey] for r in rows])
        med = np.array([1e3 * r["rms_z1_5_10_median"] for r in rows])
        lo = np.array([1e3 * r["rms_z1_5_10_q25"] for r in rows])
        hi = np.array([1e3 * r["rms_z1_5_10_q75"] for r in rows])
        color = _COLORS[i % 6]
        ax.plot(x, med, "o-", color=color, ms=3, lw=1.0, label=c.get("label", name))
        ax.fill_between(x, lo, hi, color=color, alpha=0.15, lw=0)
        for xi, yi, r in zip(x, med, rows, strict=True):
            if r["n_success"] < r["n"]:
                ax.annotate(f"{r['n'] - r['n_success']}/{r['n']} failed", (xi, yi),
                            fontsize=5, color=color, xytext=(2, 2), textcoords="offset points")  # fmt: skip
    if which == "period":
        ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("rms $|z_1|$, 5-10 s (mm)")
    ax.set_title(f"C1 on {imp['n_plants']} Monte Carlo plants: median and quartiles", fontsize=7)
    ax.legend(fontsize=5, frameon=False)
    return fig


def verdict_jobs(summary: Mapping[str, Any]) -> list[FigureJob]:
    """The figures of the verdict stage, from ``summary.json``'s ``baselines``,
    ``gamma_grid`` and (where present) ``implementation``."""
    build = (lambda: baselines(summary["baselines"]),
             lambda: gamma_grid(summary["gamma_grid"]["rows"]))  # fmt: skip
    jobs = [
        FigureJob(stem, title, b, ())
        for (stem, title), b in zip(VERDICT_FIGURES, build, strict=True)
    ]
    imp = summary.get("implementation")
    if imp:
        for (stem, title), which in zip(IMPLEMENTATION_FIGURES, ("period", "delay"), strict=True):
            jobs.append(FigureJob(stem, title, functools.partial(implementation, imp, which), ()))
    return jobs


# ---- the claim panels: each part's Monte Carlo distribution beside its rule ---------------

_OUTCOME_COLORS = {"pass": "tab:green", "fail": "tab:red", "inconclusive": "tab:gray"}


def _wrap(text: str, width: int = 30) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width)) or text


def _part_axis(ax: Axes, part: Mapping[str, Any], dist: Any) -> None:
    """One part: the per-plant values (strip), the threshold, the statistic's 95 % CI and the
    nominal plant."""
    v = np.asarray(dist.values, dtype=np.float64)
    v = v[np.isfinite(v)]
    jitter = (np.arange(v.size) * 0.618034) % 1.0 - 0.5  # deterministic, evenly spread
    ax.plot(0.5 * jitter, v, "o", ms=2.2, color="tab:blue", alpha=0.45, mew=0,
            label=f"plants (n = {v.size})")  # fmt: skip
    th = part["threshold"]
    for i, x in enumerate(th if isinstance(th, list) else [th]):
        ax.axhline(
            dist.scale * x, color="k", ls="--", lw=0.9, label="threshold" if i == 0 else None
        )
    color = _OUTCOME_COLORS[part["outcome"]]
    est, (lo, hi) = part["estimate"], part["ci95"]
    if est is not None and lo is not None and hi is not None:
        s = dist.scale
        ax.errorbar([0.55], [s * est], yerr=[[s * (est - lo)], [s * (hi - est)]], fmt="s",
                    color=color, ms=4, capsize=3, lw=1.6,
                    label=f"{part['statistic']}, 95 % CI")  # fmt: skip
    if math.isfinite(dist.nominal):
        ax.plot([-0.55], [dist.nominal], "D", color="k", ms=4, label="nominal plant")
    ax.set_xlim(-0.9, 0.9)
    ax.set_xticks([])
    ax.grid(True, axis="y")
    ax.set_ylabel(dist.unit or "(-)")
    shaky = "" if part.get("stable", True) else "\n(unstable over the seeds)"
    title = f"{_wrap(part['name'])}\n{part['threshold_text']}: {part['outcome']}{shaky}"
    ax.set_title(title, fontsize=7, color=color)


def claim_panel(claim: Mapping[str, Any], dists: Mapping[str, Any]) -> Figure:
    """A claim's parts side by side: each part's statistic over the Monte Carlo plants.

    Parameters
    ----------
    claim : mapping
        The claim's entry of ``summary.json`` (``parts`` with ``threshold``, ``estimate``,
        ``ci95``, ``outcome``, ``stable`` ...).
    dists : mapping of part id to Distribution
        The per-plant quantities (:func:`spacerobot.reproduce.verdicts.distributions`).

    Returns
    -------
    Figure
    """
    parts = claim["parts"]
    k = len(parts)
    fig = Figure(figsize=(min(7.4, 1.9 * k + 0.8), 2.9))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, k, squeeze=False)[0]
    fig.subplots_adjust(left=0.6 / fig.get_figwidth(), right=0.96, top=0.64, bottom=0.2,
                        wspace=0.75)  # fmt: skip
    for ax, p in zip(axes, parts, strict=True):
        _part_axis(ax, p, dists[p["id"]])
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncols=4, fontsize=6, frameon=False,
               bbox_to_anchor=(0.5, 0.0))  # fmt: skip
    fig.suptitle(f"{claim['id']}: {claim['verdict']}", fontsize=8, y=0.99)
    return fig


def claim_jobs(
    summary: Mapping[str, Any], distributions: Mapping[str, Mapping[str, Any]]
) -> list[FigureJob]:
    """One panel figure per claim, in the claims' order (``claim_<id>``)."""
    return [
        FigureJob(
            f"claim_{c['id']}",
            f"{c['id']}: each part over the Monte Carlo plants",
            functools.partial(claim_panel, c, distributions[c["id"]]),
            (),
        )
        for c in summary["claims"]
        if c["id"] in distributions
    ]
