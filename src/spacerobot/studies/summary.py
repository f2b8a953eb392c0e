"""What a study's results table says: its layout (the varied fields, the groups), the
statistics of every group, the paired differences of a categorical field's levels, and the
content of ``summary.json``.

A *group* is a grid point (one value of every grid and zip field); its runs are the replicates
and random samples. Statistics are over a group's successful runs. For a categorical grid field
(the controller, say) each level's *paired* differences to the field's first level are formed
draw by draw (runs of the same draw index share their seed, hence their plant and noise), and
their median is given with a seeded 95 % percentile-bootstrap interval. The figures
(:mod:`spacerobot.studies.figures`) and ``report.html`` (:mod:`spacerobot.studies.report`)
are drawn from these.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from spacerobot.analysis.bootstrap import bootstrap_estimate, seed_of
from spacerobot.studies.spec import StudySpec

__all__: list[str] = []  # the study report's own parts

if TYPE_CHECKING:
    pass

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
    "max_base_attitude_deg": _Metric("peak base attitude", "peak base attitude", "deg"),
    "peak_wheel_speed": _Metric("peak wheel speed", "peak wheel speed", "rad/s"),
    "time_saturated": _Metric("time at a base actuator's limit", "time saturated", "s"),
    "propellant": _Metric(r"propellant $\sum\int |f|\,dt$", "propellant (impulse)", "N s"),
    "max_base_drift": _Metric("base position drift", "base drift", "mm", 1e3),
}
_KEY_METRICS = ("rms_z1_5_10", "iae_z1", "gamma_star_ls", "max_abs_tau", "rms_tau", "settling_time_5mm")  # fmt: skip
#: The base's metrics, in the group table of a study with an actuated base.
_BASE_METRICS = (
    "max_base_attitude_deg", "peak_wheel_speed", "time_saturated", "propellant", "max_base_drift",
)  # fmt: skip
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
