"""Figures, ``summary.json`` and a self-contained ``report.html`` from a study's results table.

What is drawn follows what the study varies (its grid, zip and random fields, its replicates):

===================================  ==============================================================
the study varies                     figures
===================================  ==============================================================
exactly two grid fields              ``heatmap_<metric>.png``: the median over each cell's runs
                                     of gamma*_LS, IAE and RMS |z1|, annotated up to 64 cells
one numeric grid field (or 3+)       ``lines.png``: median and interquartile band against the field
                                     (with three or more fields: each field's main effect)
a categorical field (controller...)  ``comparison_bars.png`` (median, IQR error bars) and
                                     ``comparison_box.png``, one bar or box per grid point
replicates or random samples         ``distributions.png``: histograms (one grid point), violins
                                     (up to 40 grid points) or pooled histograms (more)
numeric random fields                ``random_scatter.png``: metrics against the sampled value
always                               ``status.png``: runs per status (and per grid point)
===================================  ==============================================================

A *group* is a grid point (one value of every grid and zip field); its runs are the replicates
and random samples. For a categorical grid field (the controller, say) the report also gives
each level's *paired* differences to the field's first level: runs of different levels with the
same draw index (sample and replicate) share their seed, hence their plant and noise, so the
difference is formed draw by draw (at equal values of the other grid fields), and its median is
given with a seeded 95 % percentile-bootstrap interval (``summary.json``: ``paired``). Statistics are over a group's successful runs: a failed run (status other
than "success", metrics None or NaN) is counted, listed with its message, and otherwise left
out. A successful run can still lack a metric (a settling time when it never settled, gamma*
without networks); "k/n" marks a statistic over only k of the n successful runs, "n/a" none. ``summary.json`` holds the status counts and every group's median and quartiles in SI
units, as in ``results.parquet``; the figures and ``report.html`` use the display units named
on their axes and column heads (mm for position errors).

Glossary
--------
|z1|       : end-effector position error norm (m), eq. (8).
tau        : joint torques (N m).
gamma*     : the L2-gain index of eq. (32) (dimensionless; mixes units like the paper's).
IQR        : interquartile range, the 25 % to 75 % quantiles.

References
----------
Zhang et al. (2015), eqs. (8) and (32); design specification sections 3 and 6 (the metrics).
"""

from __future__ import annotations

import base64
import dataclasses
import html
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from spacerobot.analysis.bootstrap import bootstrap_estimate, seed_of
from spacerobot.studies._files import write_atomic
from spacerobot.studies.spec import StudySpec

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["STATUSES", "write_study_outputs"]

#: The statuses a run can end with: the simulator's, and "invalid" (a bad scenario).
STATUSES = ("success", "singularity", "nan", "diverged", "torque_limit", "invalid")

_STATUS_COLOURS = {
    "success": "#2ca02c", "singularity": "#9467bd", "nan": "#7f7f7f", "diverged": "#d62728",
    "torque_limit": "#ff7f0e", "invalid": "#8c564b",
}  # fmt: skip
_ID_COLUMNS = ("run_id", "index", "seed", "status", "message")
_DPI = 100
_MAX_GROUPS_PLOTTED = 40  # per-group bars, boxes and violins; beyond this they are unreadable
_MAX_TABLE_ROWS = 500
_MAX_ANNOTATED = 64  # heatmap cells written into (text is the slowest part of a figure)


@dataclasses.dataclass(frozen=True)
class _Metric:
    """How a metric is shown: mathtext and plain labels, display unit, factor from SI."""

    tex: str
    text: str
    unit: str
    scale: float = 1.0

    def axis_label(self) -> str:
        return f"{self.tex} ({self.unit})" if self.unit else self.tex

    def head(self) -> str:
        return f"{self.text} [{self.unit}]" if self.unit else self.text


_METRICS = {
    "rms_z1_5_10": _Metric(r"RMS $|z_1|$, 5-10 s", "RMS |z1|, 5-10 s", "mm", 1e3),
    "max_abs_z1_after_5": _Metric(r"max $|z_1|$ after 5 s", "max |z1| after 5 s", "mm", 1e3),
    "settling_time_5mm": _Metric("settling time (5 mm band)", "settling time (5 mm)", "s"),
    "convergence_time_10pct": _Metric(r"time to 10 % of $|z_1(0)|$", "10 % convergence time", "s"),
    "iae_z1": _Metric(r"IAE $\int |z_1|\,dt$", "IAE of |z1|", "mm s", 1e3),
    "overshoot": _Metric(r"max $|z_1|$ after convergence", "overshoot", "mm", 1e3),
    "rms_tau": _Metric(r"RMS $\tau$", "RMS tau", "N m"),
    "max_abs_tau": _Metric(r"max $|\tau_j|$", "max |tau|", "N m"),
    "max_W1_fro": _Metric(r"max $\|\hat W_1\|_F$", "max |W1|_F", "-"),
    "max_W2_fro": _Metric(r"max $\|\hat W_2\|_F$", "max |W2|_F", "-"),
    "momentum_drift": _Metric("momentum drift", "momentum drift", "SI, mixed"),
    "com_drift": _Metric("CoM drift", "CoM drift", "mm", 1e3),
    "gamma_star_ls": _Metric(r"$\gamma^*$ (LS $\varepsilon$)", "gamma* (LS)", "-"),
    "gamma_star_resid": _Metric(r"$\gamma^*$ (residual $\varepsilon$)", "gamma* (resid)", "-"),
    "gamma_star_taud": _Metric(r"$\gamma^*$ ($\tau_d$ only)", "gamma* (tau_d)", "-"),
    "elapsed_s": _Metric("wall time per run", "wall time", "s"),
}
_KEY_METRICS = ("rms_z1_5_10", "iae_z1", "gamma_star_ls", "max_abs_tau", "rms_tau", "settling_time_5mm")  # fmt: skip
_DIST_METRICS = ("rms_z1_5_10", "iae_z1", "gamma_star_ls", "max_abs_tau")
_HEATMAP_METRICS = ("gamma_star_ls", "iae_z1", "rms_z1_5_10")
_FIELD_UNITS = {
    "k1": "1/s", "k2": "1/s", "amplitude": "N m", "frequency": "rad/s", "t_final": "s",
    "dt": "s", "torque_limit": "N m", "divergence_limit": "m", "radius": "m", "omega": "rad/s",
    "delta": "-", "filter_time": "s", "z1_scale": "m", "magnitude": "N m", "time": "s",
}  # fmt: skip


def _metric(key: str) -> _Metric:
    return _METRICS.get(key, _Metric(key, key, ""))


def _field_label(key: str) -> str:
    unit = _FIELD_UNITS.get(key.rsplit(".", 1)[-1])
    return f"{key} ({unit})" if unit else key


# --------------------------------------------------------------------------- the table


@dataclasses.dataclass(frozen=True)
class _Layout:
    """What the study varies, as found in the results table."""

    axes: tuple[str, ...]  # grid fields, then the first zip field (zip fields vary together)
    keys: tuple[str, ...]  # every field that defines a group (grid and zip)
    numeric: frozenset[str]  # axes whose values are real numbers
    random: tuple[str, ...]  # random fields
    repeated: bool  # some group has more than one run
    metrics: tuple[str, ...]  # numeric metric columns


@dataclasses.dataclass(frozen=True)
class _Stats:
    """Per-group counts and statistics of the successful runs (index: group number)."""

    fields: pd.DataFrame  # the group's field values
    labels: list[str]
    counts: pd.DataFrame  # runs per status
    median: pd.DataFrame
    q25: pd.DataFrame
    q75: pd.DataFrame
    n_values: pd.DataFrame  # successful runs with a value (settling time: those that settled)
    ticks: list[str]  # compact labels for category axes: the values only
    title: str  # what a category axis shows: the field(s)


def _is_numeric(column: pd.Series) -> bool:
    return bool(pd.api.types.is_numeric_dtype(column) and not pd.api.types.is_bool_dtype(column))


def _metric_columns(frame: pd.DataFrame, fields: set[str]) -> list[str]:
    """Numeric result columns (the metrics and elapsed_s), known metrics first."""
    rest = [c for c in frame.columns if c not in fields and c not in _ID_COLUMNS]
    keep = [c for c in rest if _is_numeric(frame[c]) or frame[c].isna().all()]
    shown = {*_KEY_METRICS, *_DIST_METRICS, *_HEATMAP_METRICS}
    known = [k for k in _METRICS if k in keep or k in shown]
    return known + [c for c in keep if c not in known]


def _layout(spec: StudySpec, frame: pd.DataFrame) -> _Layout:
    cols = set(frame.columns)
    grid = [k for k in spec.grid if k in cols]
    zipped = [k for k in spec.zip if k in cols]
    axes = tuple(grid + zipped[:1])
    rand = tuple(k for k in spec.random.fields() if k in cols)
    keys = tuple(grid + zipped)
    sizes = frame.groupby(list(keys), sort=False).size() if keys else pd.Series([len(frame)])
    return _Layout(
        axes=axes, keys=keys, numeric=frozenset(k for k in axes if _is_numeric(frame[k])),
        random=rand, repeated=bool(len(frame) and sizes.max() > 1),
        metrics=tuple(_metric_columns(frame, {*keys, *rand})),
    )  # fmt: skip


def _prepared(frame: pd.DataFrame, layout: _Layout) -> pd.DataFrame:
    """A copy in run order: float metrics (None becomes NaN), ``status`` as str, ``_group``."""
    f = frame.sort_values("index") if "index" in frame.columns else frame.copy()
    f = f.reset_index(drop=True)
    f["status"] = f["status"].astype(str) if "status" in f.columns else "success"
    for key in layout.metrics:
        f[key] = (
            pd.to_numeric(f[key], errors="coerce").astype(float) if key in f.columns else np.nan
        )
    f["_group"] = f.groupby(list(layout.keys), sort=False).ngroup() if layout.keys else 0
    return f


def _decoded(value: Any) -> Any:
    """A field value as data: the engine writes dict and list values as JSON strings."""
    if isinstance(value, str) and value[:1] in ("{", "["):
        try:
            return json.loads(value)
        except json.JSONDecodeError:
            return value
    return value


def _value_label(value: Any) -> str:
    """A short label: 5, 0.01, 'cnn_l2', 'pd (kp=200)'."""
    v = _decoded(value)
    if isinstance(v, dict):
        head = str(v.get("type", ""))
        rest = ", ".join(f"{k}={_value_label(x)}" for k, x in v.items() if k != "type")
        text = f"{head} ({rest})" if head and rest else head or rest
    elif isinstance(v, float | np.floating):
        text = f"{v:g}"
    elif isinstance(v, list):
        text = json.dumps(v)
    else:
        text = str(v)
    return text if len(text) <= 40 else text[:39] + "..."


def _short_names(keys: Sequence[str]) -> dict[str, str]:
    """The last non-index part of each dotted field, or the full path where those clash."""
    last = {k: next((p for p in reversed(k.split(".")) if not p.isdigit()), k) for k in keys}
    clash = {v for v in last.values() if list(last.values()).count(v) > 1}
    return {k: k if v in clash else v for k, v in last.items()}


def _group_labels(fields: pd.DataFrame, keys: Sequence[str]) -> list[str]:
    if not keys:
        return ["all runs"] * len(fields)
    if len(keys) == 1:
        return [_value_label(v) for v in fields[keys[0]]]
    short = _short_names(keys)
    return [
        ", ".join(f"{short[k]}={_value_label(row[k])}" for k in keys)
        for _, row in fields.iterrows()
    ]


def _stats(f: pd.DataFrame, layout: _Layout) -> _Stats:
    groups = f.groupby("_group", sort=True)
    fields = (
        groups[list(layout.keys)].first()
        if layout.keys
        else pd.DataFrame(index=groups.size().index)
    )
    statuses = [*STATUSES, *sorted(set(f["status"]) - set(STATUSES))]
    counts = pd.crosstab(f["_group"], f["status"]).reindex(
        index=fields.index, columns=statuses, fill_value=0
    )
    ok = f.loc[f["status"] == "success", ["_group", *layout.metrics]].groupby("_group")
    stat = {q: ok.quantile(q).reindex(fields.index) for q in (0.25, 0.5, 0.75)}
    n_values = ok.count().reindex(fields.index, fill_value=0)
    labels = _group_labels(fields, layout.keys)
    ticks = [", ".join(_value_label(v) for v in row) for row in fields.itertuples(index=False)]
    title = (
        _field_label(layout.keys[0])
        if len(layout.keys) == 1
        else ", ".join(_short_names(layout.keys).values())
    )
    return _Stats(fields, labels, counts, stat[0.5], stat[0.25], stat[0.75], n_values,
                  ticks if layout.keys else labels, title)  # fmt: skip


def _axis_values(f: pd.DataFrame, key: str, numeric: bool) -> list[Any]:
    values = list(pd.unique(f[key]))
    return sorted(values) if numeric else values


def _heatmap_matrix(f: pd.DataFrame, stats: _Stats, layout: _Layout, metric: str) -> pd.DataFrame:
    """Medians of ``metric`` over each cell's successful runs: rows the second axis, columns the first."""
    x, y = layout.axes
    cells = pd.DataFrame({"x": stats.fields[x], "y": stats.fields[y], "v": stats.median[metric]})
    table = cells.pivot_table(index="y", columns="x", values="v", aggfunc="first", dropna=False)
    return table.reindex(
        index=_axis_values(f, y, y in layout.numeric),
        columns=_axis_values(f, x, x in layout.numeric),
    )


# --------------------------------------------------------------------------- figures


@dataclasses.dataclass(frozen=True)
class _Figure:
    name: str
    caption: str
    figure: Figure


def _figure(nrows: int, ncols: int, width: float, height: float) -> tuple[Figure, np.ndarray]:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False)


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=_DPI)
    return buf.getvalue()


def _no_data(ax: Axes, text: str = "no successful run") -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.4")
    ax.set_xticks([])
    ax.set_yticks([])


def _finite(values: Any) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    return a[np.isfinite(a)]


def _log_scale(values: Any) -> bool:
    """Whether positive values spanning more than 30x read better on a log axis."""
    a = _finite(values)
    return bool(a.size > 1 and a.min() > 0 and a.max() / a.min() > 30)


def _fmt(value: Any) -> str:
    if value is None or (isinstance(value, float | np.floating) and not math.isfinite(value)):
        return "-"
    return f"{value:.3g}" if isinstance(value, float | np.floating) else str(value)


def _status_figure(f: pd.DataFrame, stats: _Stats) -> _Figure:
    from matplotlib.ticker import MaxNLocator

    totals = stats.counts.sum()
    per_group = 1 < len(stats.labels) <= _MAX_GROUPS_PLOTTED
    height = max(3.2, 0.28 * len(stats.labels) + 1.6) if per_group else 3.2
    fig, axs = _figure(1, 2 if per_group else 1, 11 if per_group else 6, height)
    ax = axs[0, 0]
    bars = ax.bar(
        totals.index,
        totals.to_numpy(),
        color=[_STATUS_COLOURS.get(s, "#17becf") for s in totals.index],
    )
    ax.bar_label(bars, labels=[str(int(v)) for v in totals])
    ax.set(ylabel="runs", title=f"status of {len(f)} runs")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.tick_params(axis="x", labelrotation=30)
    ax.margins(y=0.15)
    if per_group:
        _stacked_status(axs[0, 1], stats)
    return _Figure("status.png", "Runs per status (left) and per grid point (right).", fig)


def _stacked_status(ax: Axes, stats: _Stats) -> None:
    from matplotlib.ticker import MaxNLocator

    y = np.arange(len(stats.labels))
    left = np.zeros(len(y))
    for status in stats.counts.columns:
        n = stats.counts[status].to_numpy(dtype=float)
        if n.any():
            ax.barh(y, n, left=left, color=_STATUS_COLOURS.get(status, "#17becf"), label=status)
            left += n
    ax.set_yticks(y, stats.labels)
    ax.invert_yaxis()
    ax.set(xlabel="runs", title="status per grid point")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")


def _heatmap_figure(
    matrix: pd.DataFrame, fails: pd.DataFrame, x: str, y: str, metric: str
) -> Figure:
    """One annotated heatmap; ``fails`` holds the failed-run count of each cell."""
    from matplotlib.colors import LogNorm

    m = _metric(metric)
    values = matrix.to_numpy(dtype=float) * m.scale
    ny, nx = values.shape
    fig, axs = _figure(1, 1, max(4.8, 0.95 * nx + 3.0), max(3.4, 0.62 * ny + 2.0))
    ax = axs[0, 0]
    cmap = _cmap()
    norm = LogNorm(*_range(values)) if _log_scale(values) else None
    image = ax.imshow(
        np.ma.masked_invalid(values), cmap=cmap, norm=norm, origin="lower", aspect="auto"
    )
    fig.colorbar(image, ax=ax, label=m.axis_label())
    ax.set_xticks(
        range(nx), [_value_label(v) for v in matrix.columns], rotation=30 if nx > 6 else 0
    )
    ax.set_yticks(range(ny), [_value_label(v) for v in matrix.index])
    ax.set(xlabel=_field_label(x), ylabel=_field_label(y), title=f"median {m.tex}")
    if nx * ny <= _MAX_ANNOTATED:
        _annotate(ax, image, values, fails.to_numpy(dtype=int))
    return fig


def _cmap() -> Any:
    import matplotlib

    return matplotlib.colormaps["viridis"].with_extremes(bad="0.85")


def _range(values: np.ndarray) -> tuple[float, float]:
    a = _finite(values)
    return float(a.min()), float(a.max())


def _annotate(ax: Axes, image: Any, values: np.ndarray, fails: np.ndarray) -> None:
    """Each cell's value (and failed runs), in black or white for contrast."""
    for (i, j), v in np.ndenumerate(values):
        text = "no run ok" if not math.isfinite(v) else f"{v:.3g}"
        if fails[i, j]:
            text += f"\n{fails[i, j]} failed"
        rgb = image.cmap(image.norm(v))[:3] if math.isfinite(v) else (0.85, 0.85, 0.85)
        dark = 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2] < 0.5
        colour = "white" if dark else "black"
        ax.text(
            j, i, text, ha="center", va="center", fontsize="small", color=colour, in_layout=False
        )


def _heatmaps(f: pd.DataFrame, stats: _Stats, layout: _Layout) -> list[_Figure]:
    x, y = layout.axes
    fails = pd.DataFrame({"x": stats.fields[x], "y": stats.fields[y],
                          "n": stats.counts.sum(axis=1) - stats.counts["success"]})  # fmt: skip
    failed = fails.pivot_table(index="y", columns="x", values="n", aggfunc="sum", fill_value=0)
    out = []
    for metric in _HEATMAP_METRICS:
        matrix = _heatmap_matrix(f, stats, layout, metric)
        cells = failed.reindex(index=matrix.index, columns=matrix.columns, fill_value=0)
        caption = (f"Median {_metric(metric).text} over each grid point's successful runs; "
                   "grey: no successful run.")  # fmt: skip
        out.append(
            _Figure(f"heatmap_{metric}.png", caption, _heatmap_figure(matrix, cells, x, y, metric))
        )
    return out


def _lines_figure(f: pd.DataFrame, layout: _Layout) -> _Figure:
    """Median and IQR band of the key metrics against each numeric axis (2 x 3 panels for one)."""
    keys = [k for k in layout.axes if k in layout.numeric][:4]
    one = len(keys) == 1
    nrows, ncols = (2, 3) if one else (len(keys), len(_KEY_METRICS))
    fig, axs = _figure(nrows, ncols, 3.4 * ncols, 3.0 * nrows)
    ok = f[f["status"] == "success"]
    for row, key in enumerate(keys):
        q = ok.groupby(key)[list(_KEY_METRICS)].quantile([0.25, 0.5, 0.75])
        for ax, metric in zip(axs.flat if one else axs[row], _KEY_METRICS, strict=True):
            _line_panel(ax, q[metric].unstack() if len(q) else None, key, metric, layout.repeated)
    main = " (each field's main effect: the other fields pooled)" if len(layout.axes) > 1 else ""
    caption = f"Median (line) and interquartile band of the successful runs{main}."
    return _Figure("lines.png", caption, fig)


def _line_panel(ax: Axes, q: pd.DataFrame | None, key: str, metric: str, band: bool) -> None:
    m = _metric(metric)
    if q is None or not np.isfinite(q[0.5].to_numpy(dtype=float)).any():
        _no_data(ax)
    else:
        x = q.index.to_numpy(dtype=float)
        ax.plot(x, q[0.5] * m.scale, "o-", color="C0")
        if band:
            ax.fill_between(
                x, q[0.25] * m.scale, q[0.75] * m.scale, color="C0", alpha=0.25, linewidth=0
            )
        if _log_scale(x):
            ax.set_xscale("log")
        elif len(x) <= 6:
            ax.set_xticks(x, [f"{v:g}" for v in x])
        if _log_scale(q.to_numpy()):
            ax.set_yscale("log")
    ax.set(xlabel=_field_label(key), ylabel=m.axis_label())


def _groups_of(f: pd.DataFrame, metric: str, n_groups: int) -> list[np.ndarray]:
    ok = f[f["status"] == "success"]
    by = dict(tuple(ok.groupby("_group")[metric]))
    return [_finite(by[g]) if g in by else np.empty(0) for g in range(n_groups)]


def _comparison_bars(f: pd.DataFrame, stats: _Stats) -> _Figure:
    n = len(stats.labels)
    fig, axs = _figure(2, 3, max(11.0, 1.65 * n + 3), 7.5)
    for ax, metric in zip(axs.flat, _KEY_METRICS, strict=True):
        m = _metric(metric)
        med = stats.median[metric].to_numpy(dtype=float) * m.scale
        if not np.isfinite(med).any():
            _no_data(ax)
            continue
        lo, hi = (stats.q25[metric] * m.scale).to_numpy(), (stats.q75[metric] * m.scale).to_numpy()
        err = np.nan_to_num(np.vstack([med - lo, hi - med]))
        colours = [f"C{i % 10}" for i in range(n)]
        ax.bar(np.arange(n), np.nan_to_num(med), yerr=err, capsize=3, color=colours)
        if _log_scale(med):
            ax.set_yscale("log")
        _mark_counts(ax, stats, metric)
        _category_axis(ax, stats)
        ax.set(ylabel=m.axis_label())
    caption = ("Median of the successful runs per grid point; error bars: IQR; k/n: only k of the "
               "n successful runs have a value (e.g. never settled); n/a: none has.")  # fmt: skip
    return _Figure("comparison_bars.png", caption, fig)


def _mark_counts(ax: Axes, stats: _Stats, metric: str) -> None:
    """'n/a' where no successful run has a value, 'k/n' where only some have."""
    n_ok = stats.counts["success"].to_numpy()
    n_val = stats.n_values[metric].to_numpy()
    trans = ax.get_xaxis_transform()
    for i, (k, n) in enumerate(zip(n_val, n_ok, strict=True)):
        if n and k < n:
            text, y = ("n/a", 0.02) if not k else (f"{int(k)}/{int(n)}", 0.92)
            ax.text(i, y, text, transform=trans, ha="center", fontsize="small", color="0.3")


def _category_axis(ax: Axes, stats: _Stats) -> None:
    labels = stats.ticks
    long = sum(len(s) + 2 for s in labels) > 40 or len(labels) > 8
    rotation, ha = (35, "right") if long else (0, "center")
    ax.set_xticks(range(len(labels)), labels, rotation=rotation, ha=ha)
    ax.set_xlim(-0.6, len(labels) - 0.4)
    ax.set_xlabel(stats.title)


def _comparison_box(f: pd.DataFrame, stats: _Stats) -> _Figure:
    n = len(stats.labels)
    fig, axs = _figure(2, 3, max(11.0, 1.65 * n + 3), 7.5)
    for ax, metric in zip(axs.flat, _KEY_METRICS, strict=True):
        m = _metric(metric)
        data = [d * m.scale for d in _groups_of(f, metric, n)]
        full = [i for i, d in enumerate(data) if d.size]
        if not full:
            _no_data(ax)
            continue
        ax.boxplot(
            [data[i] for i in full], positions=full, widths=0.6, flierprops={"markersize": 3}
        )
        if _log_scale(np.concatenate([data[i] for i in full])):
            ax.set_yscale("log")
        _mark_counts(ax, stats, metric)
        _category_axis(ax, stats)
        ax.set(ylabel=m.axis_label())
    caption = ("Successful runs per grid point: median, quartiles, whiskers to 1.5 IQR, outliers; "
               "k/n and n/a as in comparison_bars.png.")  # fmt: skip
    return _Figure("comparison_box.png", caption, fig)


def _distributions(f: pd.DataFrame, stats: _Stats) -> _Figure:
    """One group: histograms; up to 40: violins per group; more: all groups pooled."""
    n = len(stats.labels)
    mode = "hist" if n == 1 else "violin" if n <= _MAX_GROUPS_PLOTTED else "pooled"
    fig, axs = _figure(2, 2, max(10.0, 1.0 * n + 3) if mode == "violin" else 10.0, 7.0)
    for ax, metric in zip(axs.flat, _DIST_METRICS, strict=True):
        m = _metric(metric)
        data = [d * m.scale for d in _groups_of(f, metric, n)]
        if not any(d.size for d in data):
            _no_data(ax)
        elif mode == "violin":
            _violins(ax, data, stats, m)
        else:
            _histogram(ax, np.concatenate(data), m)
    how = {"hist": "histograms", "violin": "violins per grid point, median marked",
           "pooled": f"histograms, all {n} grid points pooled"}  # fmt: skip
    n_ok = int((f["status"] == "success").sum())
    fig.suptitle(
        f"{n_ok} successful runs" + (f", all {n} grid points pooled" if mode == "pooled" else "")
    )
    return _Figure("distributions.png", f"Distributions of the successful runs ({how[mode]}).", fig)


def _histogram(ax: Axes, data: np.ndarray, m: _Metric) -> None:
    from matplotlib.ticker import MaxNLocator

    log = _log_scale(data)
    lo, hi = float(data.min()), float(data.max())
    if hi <= lo:
        lo, hi = lo - 0.5 * abs(lo) - 0.5, hi + 0.5 * abs(hi) + 0.5
    bins = list(np.geomspace(lo, hi, 31) if log else np.linspace(lo, hi, 31))
    ax.hist(data, bins=bins, color="C0", alpha=0.75)
    ax.axvline(float(np.median(data)), color="k", linestyle="--", linewidth=1, label="median")
    if log:
        ax.set_xscale("log")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set(xlabel=m.axis_label(), ylabel="runs")
    ax.legend(fontsize="small")


def _violins(ax: Axes, data: list[np.ndarray], stats: _Stats, m: _Metric) -> None:
    """Violins where a group has spread, ticks where it has one value; log10 for wide ranges."""
    log = _log_scale(np.concatenate(data))
    data = [np.log10(d) if log else d for d in data]
    spread = [i for i, d in enumerate(data) if d.size > 1 and np.ptp(d) > 0]
    if spread:
        ax.violinplot([data[i] for i in spread], positions=spread, showmedians=True, widths=0.8)
    for i, d in enumerate(data):
        if d.size and i not in spread:
            ax.plot(np.full(d.size, i), d, "_", color="C0", markersize=14)
        elif not d.size:
            ax.text(i, 0.02, "n/a", transform=ax.get_xaxis_transform(), ha="center", color="0.3")
    if log:
        from matplotlib.ticker import FuncFormatter

        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{10**v:.3g}"))
    _category_axis(ax, stats)
    ax.set(ylabel=m.axis_label() + (" (log scale)" if log else ""))


def _random_scatter(f: pd.DataFrame, stats: _Stats, layout: _Layout) -> _Figure:
    keys = [k for k in layout.random if _is_numeric(f[k])][:4]
    fig, axs = _figure(len(keys), len(_DIST_METRICS), 3.2 * len(_DIST_METRICS), 2.9 * len(keys))
    ok = f[f["status"] == "success"]
    colour = len(stats.labels) <= 6
    for row, key in enumerate(keys):
        for col, metric in enumerate(_DIST_METRICS):
            ax, m = axs[row, col], _metric(metric)
            for g, part in ok.groupby("_group") if colour else [(0, ok)]:
                ax.plot(part[key], part[metric] * m.scale, ".", alpha=0.6, color=f"C{int(g) % 10}",
                        label=stats.labels[int(g)] if colour else None)  # fmt: skip
            ax.set(xlabel=_field_label(key), ylabel=m.axis_label())
            if colour and 1 < len(stats.labels) and row == col == 0:
                ax.legend(fontsize="small")
    return _Figure(
        "random_scatter.png", "Metrics of the successful runs against each sampled field.", fig
    )


def _figures(f: pd.DataFrame, stats: _Stats, layout: _Layout) -> list[_Figure]:
    """The figures this study's layout calls for (see the module docstring)."""
    out: list[_Figure] = []
    n_axes, n_groups = len(layout.axes), len(stats.labels)
    if n_axes == 2:
        out += _heatmaps(f, stats, layout)
    if n_axes != 2 and layout.numeric:
        out.append(_lines_figure(f, layout))
    if set(layout.axes) - layout.numeric and n_groups <= _MAX_GROUPS_PLOTTED:
        out += [_comparison_bars(f, stats), _comparison_box(f, stats)]
    if layout.repeated:
        out.append(_distributions(f, stats))
    if any(_is_numeric(f[k]) for k in layout.random):
        out.append(_random_scatter(f, stats, layout))
    return [*out, _status_figure(f, stats)]


# --------------------------------------------------------------------------- paired differences

_MAX_PAIRED_ROWS = 200


def _n_draws(spec: StudySpec) -> int:
    """Runs per grid point and zip entry: the draws that share seeds across grid points."""
    return (spec.random.samples if spec.random.fields() else 1) * spec.replicates


def _paired_rows(spec: StudySpec, f: pd.DataFrame, layout: _Layout) -> list[dict[str, Any]]:
    """Per categorical grid field, level and metric: the median paired difference to the
    field's first level over the draws (module docstring), with its 95 % interval.

    Draws where either run failed or lacks the metric are left out (``n_dropped``).
    """
    fields = [k for k in layout.axes if k not in layout.numeric and k in spec.grid]
    metrics = [m for m in _KEY_METRICS if m in layout.metrics]
    if not fields or "index" not in f.columns:
        return []
    g = f.assign(_draw=f["index"] % _n_draws(spec))
    ok = g["status"] == "success"
    rows: list[dict[str, Any]] = []
    for field in fields:
        others = [k for k in layout.keys if k != field]
        levels = list(pd.unique(g[field]))
        for key, part in g.groupby(others, sort=False) if others else [((), g)]:
            at = dict(zip(others, key if isinstance(key, tuple) else (key,), strict=True))
            for metric in metrics:
                values = part[metric].where(ok.loc[part.index])
                table = part.assign(_v=values).pivot_table(
                    index="_draw", columns=field, values="_v", aggfunc="first", dropna=False
                )
                rows += [_paired_row(spec, field, levels[0], lvl, at, metric, table)
                         for lvl in levels[1:]]  # fmt: skip
    return rows[:_MAX_PAIRED_ROWS]


def _paired_row(
    spec: StudySpec, field: str, ref: Any, level: Any, at: dict[str, Any], metric: str,
    table: pd.DataFrame,
) -> dict[str, Any]:  # fmt: skip
    def col(v: Any) -> np.ndarray:
        return table[v].to_numpy(dtype=float) if v in table.columns else np.full(len(table), np.nan)

    label = f"{spec.name}.{field}.{_value_label(level)}.{metric}.{_value_label(at)}"
    e = bootstrap_estimate(col(level) - col(ref), seed=seed_of(label, spec.seed))
    return {
        "field": field, "reference": _jsonable(ref), "level": _jsonable(level),
        "at": {k: _jsonable(v) for k, v in at.items()}, "metric": metric,
        "median_difference": _jsonable(e.value), "ci95": [_jsonable(e.low), _jsonable(e.high)],
        "n": e.n, "n_dropped": e.n_dropped,
    }  # fmt: skip


# --------------------------------------------------------------------------- summary.json


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return _decoded(value)


def _row_dict(frame: pd.DataFrame, i: Any) -> dict[str, Any]:
    return {k: _jsonable(v) for k, v in frame.loc[i].items()}


def _group_summaries(stats: _Stats) -> list[dict[str, Any]]:
    return [
        {
            "fields": _row_dict(stats.fields, g),
            "label": stats.labels[k],
            "n_runs": int(stats.counts.loc[g].sum()),
            "status_counts": {s: int(n) for s, n in stats.counts.loc[g].items() if n},
            "median": _row_dict(stats.median, g),
            "q25": _row_dict(stats.q25, g),
            "q75": _row_dict(stats.q75, g),
            "n_values": {m: int(n) for m, n in stats.n_values.loc[g].items()},
        }
        for k, g in enumerate(stats.fields.index)
    ]


def _overall(f: pd.DataFrame, layout: _Layout) -> dict[str, Any]:
    ok = f.loc[f["status"] == "success", list(layout.metrics)]
    return {
        name: _jsonable(ok.quantile(q).to_dict())
        for name, q in (("median", 0.5), ("q25", 0.25), ("q75", 0.75))
    }


def _summary(
    spec: StudySpec, f: pd.DataFrame, stats: _Stats, layout: _Layout, names: list[str]
) -> dict[str, Any]:
    counts = {s: int(n) for s, n in stats.counts.sum().items()}
    summary: dict[str, Any] = {
        "name": spec.name, "n_runs": len(f), "n_failed": len(f) - counts.get("success", 0),
        "status_counts": counts, "grid": list(spec.grid), "zip": list(spec.zip),
        "random": list(layout.random), "replicates": spec.replicates, "seed": spec.seed,
        "statistics": "over each group's successful runs; SI units, as in results.parquet",
        "metrics": list(layout.metrics), "figures": names, "overall": _overall(f, layout),
        "groups": _group_summaries(stats),
    }  # fmt: skip
    if len(layout.axes) == 2:
        summary["heatmaps"] = {m: _heatmap_json(f, stats, layout, m) for m in _HEATMAP_METRICS}
    summary["paired"] = _paired_rows(spec, f, layout)
    return summary


def _heatmap_json(f: pd.DataFrame, stats: _Stats, layout: _Layout, metric: str) -> dict[str, Any]:
    matrix = _heatmap_matrix(f, stats, layout, metric)
    return {
        "x": layout.axes[0], "y": layout.axes[1], "x_values": _jsonable(list(matrix.columns)),
        "y_values": _jsonable(list(matrix.index)), "median": _jsonable(matrix.to_numpy().tolist()),
    }  # fmt: skip


# --------------------------------------------------------------------------- report.html

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1200px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #f0f0f0; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1em 0 2em; } figure img { max-width: 100%; } figcaption { color: #555; }
.note { color: #666; font-style: italic; }
"""


def _table(head: Sequence[str], rows: Sequence[Sequence[Any]], numeric: Sequence[bool] = ()) -> str:
    def cell(j: int, v: Any) -> str:
        cls = ' class="num"' if j < len(numeric) and numeric[j] else ""
        return f"<td{cls}>{html.escape(str(v))}</td>"

    ths = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    trs = "".join("<tr>" + "".join(cell(j, v) for j, v in enumerate(r)) + "</tr>" for r in rows)
    return f"<table><thead><tr>{ths}</tr></thead><tbody>{trs}</tbody></table>"


def _varied_rows(spec: StudySpec, layout: _Layout) -> list[list[str]]:
    rows = [[k, "grid", ", ".join(_value_label(v) for v in vals)] for k, vals in spec.grid.items()]
    rows += [[k, "zip", ", ".join(_value_label(v) for v in vals)] for k, vals in spec.zip.items()]
    for key, dist in spec.random.fields().items():
        params = {k: v for k, v in dist.model_dump(exclude_none=True).items() if k != "dist"}
        rows.append(
            [key, f"random ({spec.random.samples} samples)", f"{dist.dist} {_value_label(params)}"]
        )
    if spec.replicates > 1:
        seeds = f"{spec.replicates} per point; seeds from SeedSequence({spec.seed}), the same at every point"
        rows.append(["(seed)", "replicates", seeds])
    return rows


def _group_rows(stats: _Stats, layout: _Layout) -> tuple[list[str], list[list[str]]]:
    metrics = [m for m in _KEY_METRICS if m in stats.median.columns]
    head = [*(layout.keys or ["group"]), "runs", "success", *(_metric(m).head() for m in metrics)]
    rows = []
    for k, g in enumerate(stats.fields.index[:_MAX_TABLE_ROWS]):
        fields = (
            [_value_label(v) for v in stats.fields.loc[g]] if layout.keys else [stats.labels[k]]
        )
        counts = stats.counts.loc[g]
        cells = [_median_iqr(stats, g, m) for m in metrics]
        rows.append([*fields, str(int(counts.sum())), str(int(counts["success"])), *cells])
    return head, rows


def _median_iqr(stats: _Stats, g: Any, metric: str) -> str:
    """'median [q25, q75]', with '(k/n)' when only k of the n successful runs have a value."""
    s = _metric(metric).scale
    med, lo, hi = (float(t.loc[g, metric]) * s for t in (stats.median, stats.q25, stats.q75))
    text = (
        _fmt(med) if not math.isfinite(med) or lo == hi else f"{_fmt(med)} [{_fmt(lo)}, {_fmt(hi)}]"
    )
    k, n = int(stats.n_values.loc[g, metric]), int(stats.counts.loc[g, "success"])
    return f"{text} ({k}/{n})" if 0 < k < n else text


def _failure_rows(f: pd.DataFrame, layout: _Layout) -> list[list[str]]:
    bad = f[f["status"] != "success"].head(_MAX_TABLE_ROWS)
    cols = [
        c
        for c in ("run_id", "status", "message", *layout.keys, *layout.random, "seed")
        if c in bad.columns
    ]
    return [[_value_label(v) if c in layout.keys else str(v) for c, v in zip(cols, r, strict=True)]
            for r in bad[cols].itertuples(index=False)]  # fmt: skip


def _html(
    spec: StudySpec,
    f: pd.DataFrame,
    stats: _Stats,
    layout: _Layout,
    figs: list[tuple[_Figure, bytes]],
    paired: Sequence[dict[str, Any]] = (),
) -> str:
    counts = stats.counts.sum()
    tally = ", ".join(f"{int(n)} {s}" for s, n in counts.items() if n) or "no runs"
    base = spec.base if isinstance(spec.base, str) else "inline table"
    varied = _varied_rows(spec, layout)
    parts = [
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(spec.name)}</title>",
        f"<style>{_CSS}</style></head><body><h1>Study {html.escape(spec.name)}</h1>",
        f"<p>{len(f)} runs: {html.escape(tally)}. Base scenario: {html.escape(base)}; seed {spec.seed}.</p>",
        "<h2>What varies</h2>",
        _table(["field", "kind", "values"], varied) if varied else "<p>Nothing: one run.</p>",
    ]  # fmt: skip
    if spec.overrides:
        rows = [[k, json.dumps(v, default=str)] for k, v in spec.overrides.items()]
        parts += ["<h2>Fixed overrides</h2>", _table(["field", "value"], rows)]
    parts.append("<h2>Figures</h2>")
    for fig, png in figs:
        data = base64.b64encode(png).decode("ascii")
        parts.append(f"<figure><img alt='{fig.name}' src='data:image/png;base64,{data}'>"
                     f"<figcaption>{html.escape(fig.name)}: {html.escape(fig.caption)}</figcaption></figure>")  # fmt: skip
    parts += _paired_html(paired)
    parts += _html_tables(f, stats, layout)
    parts.append("</body></html>")
    return "\n".join(parts)


def _paired_html(paired: Sequence[dict[str, Any]]) -> list[str]:
    if not paired:
        return []
    rows = []
    for r in paired:
        m = _metric(r["metric"])
        d, (lo, hi) = r["median_difference"], r["ci95"]
        scaled = [None if v is None else v * m.scale for v in (d, lo, hi)]
        text = (
            "n/a"
            if scaled[0] is None
            else f"{_fmt(scaled[0])} [{_fmt(scaled[1])}, {_fmt(scaled[2])}]"
        )
        at = ", ".join(f"{k}={_value_label(v)}" for k, v in r["at"].items())
        rows.append([_value_label(r["level"]), _value_label(r["reference"]), at or "-", m.head(),
                     text, str(r["n"])])  # fmt: skip
    note = ("<p class='note'>Median over the draws of (level - reference), each draw's two runs "
            "sharing their seed (plant and noise); [95 % bootstrap interval]; n draws with both "
            "runs successful.</p>")  # fmt: skip
    head = ["level", "reference", "at", "metric", "median paired difference [95 % CI]", "n"]
    return ["<h2>Paired differences to the reference level</h2>", note,
            _table(head, rows, [False] * 4 + [True, True])]  # fmt: skip


def _html_tables(f: pd.DataFrame, stats: _Stats, layout: _Layout) -> list[str]:
    head, rows = _group_rows(stats, layout)
    n_num = len(head) - len(layout.keys or ["group"])
    note = ("<p class='note'>Median [25 %, 75 %] over each grid point's successful runs; (k/n): "
            "only k of its n successful runs have a value (e.g. never settled). summary.json has "
            "every metric in SI units.</p>")  # fmt: skip
    parts = ["<h2>Per grid point</h2>", note,
             _table(head, rows, [False] * (len(head) - n_num) + [True] * n_num)]  # fmt: skip
    if len(stats.labels) > _MAX_TABLE_ROWS:
        parts.append(
            f"<p class='note'>First {_MAX_TABLE_ROWS} of {len(stats.labels)} grid points.</p>"
        )
    n_bad = int((f["status"] != "success").sum())
    parts.append(f"<h2>Failed runs ({n_bad})</h2>")
    if not n_bad:
        parts.append("<p>Every run succeeded.</p>")
        return parts
    cols = [
        c
        for c in ("run_id", "status", "message", *layout.keys, *layout.random, "seed")
        if c in f.columns
    ]
    parts.append(_table(cols, _failure_rows(f, layout)))
    if n_bad > _MAX_TABLE_ROWS:
        parts.append(
            f"<p class='note'>First {_MAX_TABLE_ROWS} of {n_bad}; results.parquet has all.</p>"
        )
    return parts


# --------------------------------------------------------------------------- writing


def _write(path: Path, data: bytes) -> None:
    """Write to a unique temporary name in the same folder, then move it into place."""
    write_atomic(path, lambda tmp: tmp.write_bytes(data))


def write_study_outputs(out: Path, spec: StudySpec, frame: pd.DataFrame) -> None:
    """Write a study's figures, ``summary.json`` and ``report.html`` into ``out``.

    Parameters
    ----------
    out : Path
        The results folder (created if missing). Every file is written to a temporary name and
        then moved into place, so a reader never sees half a file.
    spec : StudySpec
        The study: its grid, zip and random fields choose the figures (module docstring).
    frame : pandas.DataFrame
        The results table, one row per run: ``run_id``, ``index``, the varied fields (columns
        named by dotted path; dict and list values as JSON strings), ``seed``, ``status``,
        ``message``, the metrics (None or NaN where a run failed) and ``elapsed_s``.

    Notes
    -----
    Figures: ``status.png`` always; ``heatmap_<metric>.png``, ``lines.png``,
    ``comparison_bars.png``, ``comparison_box.png``, ``distributions.png`` and
    ``random_scatter.png`` when the study varies what they show. Statistics are over each grid
    point's successful runs.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    layout = _layout(spec, frame)
    f = _prepared(frame, layout)
    stats = _stats(f, layout)
    figs = [(fig, _png(fig.figure)) for fig in _figures(f, stats, layout)]
    for fig, png in figs:
        _write(out / fig.name, png)
    summary = _summary(spec, f, stats, layout, [fig.name for fig, _ in figs])
    _write(out / "summary.json", json.dumps(summary, indent=1, allow_nan=False).encode())
    _write(out / "report.html", _html(spec, f, stats, layout, figs, summary["paired"]).encode())
