"""The figures of the reproduction: Figs 1 to 12 of the paper and the overlays of spec section 5.4.

Every function takes logged time series (``SimulationResult.data`` dicts) and returns a
matplotlib Figure, sized for a paper column (3.5 in wide); :func:`save` writes it as PNG and PDF.
Only the Agg backend is used, via ``matplotlib.figure.Figure`` (no pyplot state).

Glossary
--------
z1     : position error ``x - x_d`` (m), eq. (8).
z1dot  : velocity error ``xdot - xdot_d`` (m/s).
W_e1/2 : the paper's names for the weight estimates W1_hat, W2_hat (Figs 4 and 12).

References
----------
Zhang et al. (2015), Figs 1-12; design specification section 5.4 (caption numbering).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

__all__ = [
    "STYLE",
    "FigureJob",
    "figure_jobs",
    "save",
]

Array = NDArray[np.float64]
Data = Mapping[str, Array]

#: rc settings for paper-column figures.
STYLE = {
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


#: Fixed margins in inches (left, right, top, bottom, gap between panels): a fixed layout is
#: several times cheaper to save than the constrained or tight one.
_MARGINS = (0.62, 0.12, 0.22, 0.42, 0.42)


def _layout(fig: Figure, rows: int) -> None:
    w, h = fig.get_size_inches()
    left, right, top, bottom, gap = _MARGINS
    panel = (h - top - bottom - gap * (rows - 1)) / rows
    fig.subplots_adjust(
        left=left / w, right=1 - right / w, top=1 - top / h, bottom=bottom / h,
        hspace=gap / panel if rows > 1 else 0.2,
    )  # fmt: skip


def _figure(rows: int = 1, height: float = 2.4, sharex: bool = True) -> tuple[Figure, list[Axes]]:
    fig = Figure(figsize=(WIDTH, height))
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
        a0.plot(t, signal[:, j], color=_COLORS[j], label=f"{what} {lab}")
    a0.set_ylabel(f"{what} ({unit})")
    a0.set_title(f"{case}: {what}")
    a0.legend(loc="upper right", ncols=2)
    m = t >= min(2.0, 0.5 * t[-1])
    name, scale = zoom_unit
    for j, lab in enumerate(("x", "y")):
        a1.plot(t[m], scale * signal[m, j], color=_COLORS[j], lw=0.7, label=f"{what} {lab}")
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
    for i, (label, d) in enumerate(runs):
        m = d["t"] <= t_max + 1e-9
        ax.semilogy(d["t"][m], np.maximum(_norm(d["z1"][m]), 1e-9), color=_COLORS[i % 6], label=label)
    if band:
        ax.axhline(5e-3, color="k", lw=0.6, ls=":", label="5 mm")
    ax.set_ylabel("$|z_1|$ (m)")
    ax.legend(loc="upper right", ncols=2)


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


def error_comparison(runs: Mapping[str, Data], title: str, t_max: float | None = None) -> Figure:
    """|z1|(t) of several runs on one log axis."""
    fig, (ax,) = _figure(1, 2.6)
    t_end = t_max if t_max is not None else max(float(d["t"][-1]) for d in runs.values())
    _error_overlay(ax, list(runs.items()), t_end)
    ax.set_xlabel("t (s)")
    ax.set_title(title)
    return fig


@dataclasses.dataclass(frozen=True)
class FigureJob:
    """One figure to draw: its file stem and a builder of the Figure."""

    stem: str
    title: str
    build: Callable[[], Figure]


def _paper_jobs(data: Mapping[str, Data]) -> list[FigureJob]:
    c1, c6 = data["C1"], data["C6"]
    jobs = [
        FigureJob("fig01_C1_trajectory", "Fig 1: C1 trajectory", lambda: trajectory(c1, "C1")),
        FigureJob("fig02_C1_position_error", "Fig 2: C1 position error", lambda: position_error(c1, "C1")),
        FigureJob("fig03_C1_velocity_error", "Fig 3: C1 velocity error", lambda: velocity_error(c1, "C1")),
        FigureJob("fig04_C1_weights", "Fig 4: C1 weight estimates", lambda: weights(c1, "C1")),
        FigureJob("fig04_C1_weight_norms", "Fig 4 (companion): C1 weight norms", lambda: weight_norms(c1, "C1")),
    ]  # fmt: skip
    for num, case in ((5, "C2"), (6, "C3"), (7, "C4"), (8, "C5")):
        d = data[case]
        jobs.append(
            FigureJob(
                f"fig{num:02d}_{case}_position_error",
                f"Fig {num}: {case} position error",
                lambda d=d, case=case: position_error(d, case),  # type: ignore[misc]
            )
        )
    jobs += [
        FigureJob("fig09_C6_trajectory", "Fig 9: C6 trajectory", lambda: trajectory(c6, "C6")),
        FigureJob("fig10_C6_position_error", "Fig 10: C6 position error", lambda: position_error(c6, "C6")),
        FigureJob("fig11_C6_velocity_error", "Fig 11: C6 velocity error", lambda: velocity_error(c6, "C6")),
        FigureJob("fig12_C6_weights", "Fig 12: C6 weight estimates", lambda: weights(c6, "C6")),
        FigureJob("fig12_C6_weight_norms", "Fig 12 (companion): C6 weight norms", lambda: weight_norms(c6, "C6")),
    ]  # fmt: skip
    return jobs


def figure_jobs(
    data: Mapping[str, Data], invariants_c1: tuple[Array, Array, Array]
) -> list[FigureJob]:
    """All figures of the reproduction, in report order.

    Parameters
    ----------
    data : mapping of case id to logged data
        Needs every case of :mod:`spacerobot.reproduce.cases`.
    invariants_c1 : (P, L, r_G) of C1
        Linear momentum (T, 2), angular momentum (T,) and CoM (T, 2) of the C1 run.

    Returns
    -------
    list of FigureJob
    """
    t_k1 = min(10.0, float(data["C1"]["t"][-1]))
    P, L, com = invariants_c1
    extra = [
        FigureJob("fig13_k1_overlay", "|z1| over k1", lambda: k1_overlay(data, t_k1)),
        FigureJob("fig14_k2_overlay", "|z1| over k2 (matched and rest start)", lambda: k2_overlay(data)),
        FigureJob("fig15_C1_theta0", "Base attitude theta0(t)",
                  lambda: base_attitude({"C1": data["C1"], "C1_rest": data["C1_rest"]})),
        FigureJob("fig16_C1_invariants", "Momentum and CoM invariants (C1)",
                  lambda: invariants(data["C1"]["t"], P, L, com, "C1")),
        FigureJob("fig17_torques", "Control torques (C1, C1_rest)",
                  lambda: torques({"C1": data["C1"], "C1_rest": data["C1_rest"]})),
        FigureJob("fig18_disturbance", "|z1| with and without tau_d",
                  lambda: error_comparison({k: data[k] for k in ("C1", "C6", "C1_visible")},
                                           "Effect of the disturbance")),
        FigureJob("fig19_asymptotic", "|z1| without tau_d: model uncertainty vs ideal",
                  lambda: error_comparison({k: data[k] for k in ("C6_long", "C6_ideal")},
                                           "No disturbance: uncertain vs ideal model")),
        FigureJob("fig20_cnn", "|z1| with and without the networks (from rest)",
                  lambda: error_comparison({k: data[k] for k in ("C1_rest", "C1_nocnn_rest")},
                                           "With and without the CNN")),
    ]  # fmt: skip
    return _paper_jobs(data) + extra
