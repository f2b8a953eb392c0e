"""The figures of a study report, chosen by what the study varies (see
:mod:`spacerobot.studies.report`): heatmaps, lines, comparison bars and boxes, distributions,
random-field scatter plots and the status counts, each a PNG.
"""

from __future__ import annotations

import dataclasses
import io
import math
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from spacerobot.studies.summary import (
    _DIST_METRICS,
    _DPI,
    _HEATMAP_METRICS,
    _KEY_METRICS,
    _MAX_ANNOTATED,
    _MAX_GROUPS_PLOTTED,
    _STATUS_COLOURS,
    _field_label,
    _heatmap_matrix,
    _is_numeric,
    _Layout,
    _Metric,
    _metric,
    _Stats,
    _value_label,
)

__all__: list[str] = []  # the study report's own parts

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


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
