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
Zhang et al. (2015), eqs. (8) and (32); design notes (``docs/design.md``) sections 3 and 6 (the metrics).
"""

from __future__ import annotations

import base64
import html
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from spacerobot.studies._files import write_atomic
from spacerobot.studies.figures import _Figure, _figures, _fmt, _png
from spacerobot.studies.spec import StudySpec
from spacerobot.studies.summary import (
    _BASE_METRICS,
    _KEY_METRICS,
    _MAX_TABLE_ROWS,
    STATUSES,
    _Layout,
    _layout,
    _metric,
    _prepared,
    _Stats,
    _stats,
    _summary,
    _value_label,
)

if TYPE_CHECKING:
    pass

__all__ = ["STATUSES", "write_study_outputs"]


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
    if "time_saturated" in stats.median.columns:  # an actuated base: what it did, too
        metrics += [m for m in _BASE_METRICS if m in stats.median.columns]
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
