"""The reproduction report, ``report.md`` and a self-contained ``report.html``, from the summary.

Both are rendered from one list of blocks (headings, paragraphs, tables, figures); the HTML
embeds every figure as a base64 PNG (and the animation as a base64 GIF), so it is one file.
"""

from __future__ import annotations

import base64
import dataclasses
import html
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = ["METRIC_UNITS", "Block", "build_blocks", "fmt", "render_html", "render_markdown"]

#: Units of the case metrics (as shown in the report).
METRIC_UNITS = {
    "rms_z1_5_10": "m",
    "max_abs_z1_after_5": "m",
    "settling_time_5mm": "s",
    "convergence_time_10pct": "s",
    "iae_z1": "m s",
    "overshoot": "m",
    "max_abs_tau": "N m",
    "max_W1_fro": "-",
    "max_W2_fro": "-",
    "gamma_star_ls": "-",
    "gamma_star_resid": "-",
    "gamma_star_taud": "-",
    "momentum_drift": "kg m/s, kg m^2/s",
    "com_drift": "m",
    "rms_tau": "N m",
    "gamma_mu": "-",
    "W1_ls_fro2": "-",
    "W2_ls_fro2": "-",
    "gamma_star_ls_from5": "-",
    "gamma_star_resid_from5": "-",
    "gamma_star_taud_from5": "-",
    "time_to_1e": "s",
    "settling_time_5mm_first10": "s",
    "iae_z1_first10": "m s",
    "rms_z1_last10": "m",
    "ripple_z1dot_rms": "m/s",
    "ripple_peak_hz": "Hz",
    "W1_growth": "-",
    "W2_growth": "-",
    "final_time": "s",
}


@dataclasses.dataclass(frozen=True)
class Block:
    """One element of the report.

    Attributes
    ----------
    kind : {"h2", "h3", "p", "table", "figure", "pre"}
    text : str
        Heading, paragraph or preformatted text, or the figure caption.
    headers : tuple of str
        Table headers.
    rows : tuple of tuple of str
        Table cells, already formatted.
    path : str
        Figure path relative to the report.
    """

    kind: str
    text: str = ""
    headers: tuple[str, ...] = ()
    rows: tuple[tuple[str, ...], ...] = ()
    path: str = ""


def fmt(v: Any) -> str:
    """A value for a table cell: None as "n/a", floats to 4 significant digits."""
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list | tuple):
        return ", ".join(fmt(x) for x in v)
    if isinstance(v, dict):
        return "; ".join(f"{k}: {fmt(x)}" for k, x in v.items())
    return str(v)


def _table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> Block:
    return Block(
        "table", headers=tuple(headers), rows=tuple(tuple(fmt(c) for c in r) for r in rows)
    )


def _intro(s: Mapping[str, Any]) -> list[Block]:
    run = s["run"]
    return [
        Block("h2", "Reproduction of Zhang, Wang, Wei & Xiao (2015)"),
        Block(
            "p",
            '"End-Effector Trajectory Tracking Control of Space Robot with L2 Gain Performance", '
            "Math. Probl. Eng. 2015, art. 175342. The paper reports no numbers; every number "
            "below is simulated by spacerobot from the design specification, and every verdict "
            "is computed from these numbers by a stated rule.",
        ),
        Block(
            "p",
            f"Mode: {run['mode']} (paper cases {fmt(run['t_final'])} s, long runs "
            f"{fmt(run['t_long'])} s); spacerobot {run['version']}; wall time "
            f"{run['wall_time_s']:.1f} s (simulation {run['simulation_time_s']:.1f} s, first run "
            "including the compile)."
            + (
                " Quick mode: the paper cases run 10 s instead of 20 s, so the whole-run numbers "
                "(settling over the run, gamma*) differ from a full run; use the full run for "
                "the record."
                if run["mode"] == "quick"
                else ""
            ),
        ),
    ]


def _claims_overview(s: Mapping[str, Any]) -> list[Block]:
    rows = [(c["id"], c["verdict"], c["evidence"]["conclusion"]) for c in s["claims"]]
    return [
        Block("h2", "Claims of the paper and verdicts"),
        _table(("claim", "verdict", "numbers"), rows),
    ]


def _parameters(s: Mapping[str, Any]) -> list[Block]:
    rows = [
        (p["symbol"], p["value"], p["unit"], p["meaning"], p["source"]) for p in s["parameters"]
    ]
    return [
        Block("h2", "Parameters and their source"),
        _table(("symbol", "value", "unit", "meaning", "source"), rows),
    ]


def _cases(s: Mapping[str, Any]) -> list[Block]:
    rows = []
    for cid, c in s["cases"].items():
        g = c["gains"]
        rows.append(
            (
                cid,
                c["description"],
                g["k1"],
                g["k2"],
                c["disturbance"],
                c["initial_condition"],
                c["uncertainty"],
                c["networks"],
                c["t_final"],
                c["status"],
            )
        )
    head = ("case", "what", "k1", "k2", "tau_d", "IC", "p_true", "CNN", "T (s)", "status")
    return [
        Block("h2", "Cases"),
        Block("p", "All cases use eta1 = 0.5, eta2 = 0.7, xi1 = 0.3, xi2 = 0.5, rho1 = 2.2."),
        _table(head, rows),
    ]


def _metrics(s: Mapping[str, Any]) -> list[Block]:
    out = [
        Block("h2", "Metrics per case"),
        Block(
            "p",
            "One column per case. rms_z1_5_10: rms |z1| on [5, 10] s; settling_time_5mm: from "
            "when |z1| stays within 5 mm; convergence_time_10pct / time_to_1e: first time |z1| "
            "reaches 10 % / 1/e of |z1(0)|; overshoot: max |z1| after that; *_first10: the run "
            "cut at 10 s (the spec's k1 table); ripple_z1dot_rms: rms of the velocity error "
            "above 1 Hz after 5 s; W*_growth: max ||W_i||_F over the second half / first half; "
            "gamma*: spec section 3 (mu = 1e-3), *_from5 over [5 s, T].",
        ),
    ]
    groups = (
        ("Paper cases", [c for c in s["cases"] if "_" not in c]),
        ("Variants", [c for c in s["cases"] if "_" in c]),
    )
    for title, ids in groups:
        keys = list(s["cases"][ids[0]]["metrics"])
        rows = [
            [k, METRIC_UNITS.get(k, "")] + [s["cases"][c]["metrics"][k] for c in ids] for k in keys
        ]
        out += [Block("h3", title), _table(("metric", "unit", *ids), rows)]
    return out


def _gamma(s: Mapping[str, Any]) -> list[Block]:
    rows = [(r["case"], r["t_start"], r["ls"], r["resid"], r["taud"]) for r in s["gamma_star"]]
    return [
        Block("h2", "L2-gain index gamma* (eq. 32) in its three variants"),
        Block(
            "p",
            "gamma* = sqrt(int ||y||^2 / int ||Gamma||^2), y = [z1; z2] (lambda = 1), Gamma = "
            "[tau_d; eps1; eps2]. ls: eps from a ridge fit W*_LS (mu = 1e-3); resid: eps replaced "
            "by the running residual (optimistic); taud: Gamma = tau_d only. Over [0, T] the "
            "index is dominated by the initial transient (V(0) in eq. 31); the window from 5 s "
            "excludes it. n/a: int ||Gamma||^2 = 0.",
        ),
        _table(("case", "from t (s)", "gamma*_LS", "gamma*_resid", "gamma*_taud"), rows),
    ]


def _theorem4(s: Mapping[str, Any]) -> list[Block]:
    b_rows = [
        (b["name"], b["delta_J"], b["sigma_J"], b["delta_Minv"], b["min_abs_det"])
        for b in s["bounds"]
    ]
    rows = [
        (
            r["case"],
            r["k1"],
            r["k2"],
            r["bounds"],
            r["W_M_source"],
            r["W_M1"],
            r["W_M2"],
            r["gamma_min_printed"],
            r["gamma_min_corrected"],
            r["gamma_observed_ls"],
            r["margin_19"],
            r["margin_20_printed"],
            r["margin_20_corrected"],
        )
        for r in s["theorem4"]
    ]
    head = (
        "case",
        "k1",
        "k2",
        "bounds",
        "W_M",
        "W_M1",
        "W_M2",
        "gamma_min printed (20)",
        "gamma_min corrected (20)",
        "gamma*_LS of run",
        "margin (19)",
        "margin (20) printed",
        "margin (20) corrected",
    )
    return [
        Block("h2", "Theorem 4: gain conditions (19)-(20)"),
        Block(
            "p",
            "Printed (20) uses Delta_J = sup ||J_G0|| in -rho1 Delta_J^2 (the wrong inequality "
            "direction); the corrected (20) uses sigma_J = inf sigma_min(J_G0) (spec section 7, "
            "item 9). gamma_min: the smallest gamma for which (19) and (20) hold (n/a: infeasible "
            "for every gamma). W_M = 1 is an assumption; LS is ||W_i*_LS||_F^2 of that run. "
            "Margins k - rhs are evaluated at gamma = the run's gamma*_LS: a negative margin "
            "means the sufficient conditions do not certify the attenuation the run achieved.",
        ),
        _table(("bounds", "Delta_J", "sigma_J", "Delta_Minv", "min |det J_G0|"), b_rows),
        _table(head, rows),
    ]


def _claims_detail(s: Mapping[str, Any]) -> list[Block]:
    out = [Block("h2", "Claims in detail")]
    for c in s["claims"]:
        ev = c["evidence"]
        rows = [(k, v) for k, v in ev["values"].items()]
        out += [
            Block("h3", f"{c['id']}: {c['verdict']}"),
            Block("p", f"Claim: {c['text']}"),
            Block("p", f"Rule: {ev['rule']}."),
            Block("p", f"Result: {ev['conclusion']}"),
            _table(("quantity", "value"), rows),
        ]
    return out


def _figures(figures: Sequence[Mapping[str, str]]) -> list[Block]:
    out = [Block("h2", "Figures")]
    out += [Block("figure", f["title"], path=f["png"]) for f in figures]
    return out


def build_blocks(summary: Mapping[str, Any], figures: Sequence[Mapping[str, str]]) -> list[Block]:
    """The report's blocks, in order.

    Parameters
    ----------
    summary : mapping
        The content of ``summary.json``.
    figures : sequence of mapping
        ``{'title', 'png'}`` per figure (path relative to the report), the GIF included.

    Returns
    -------
    list of Block
    """
    return [
        *_intro(summary),
        *_claims_overview(summary),
        *_parameters(summary),
        *_cases(summary),
        *_metrics(summary),
        *_gamma(summary),
        *_theorem4(summary),
        *_claims_detail(summary),
        *_figures(figures),
    ]


def _md_cell(x: str) -> str:
    return x.replace("|", "\\|").replace("\n", " ")


def render_markdown(blocks: Sequence[Block]) -> str:
    """The blocks as GitHub-flavoured Markdown (figures linked by relative path)."""
    out: list[str] = []
    for b in blocks:
        if b.kind in ("h2", "h3"):
            out.append(("## " if b.kind == "h2" else "### ") + b.text)
        elif b.kind == "p":
            out.append(b.text)
        elif b.kind == "pre":
            out.append("```\n" + b.text + "\n```")
        elif b.kind == "figure":
            out.append(f"![{b.text}]({b.path})\n\n*{b.text}*")
        elif b.kind == "table":
            lines = [
                "| " + " | ".join(map(_md_cell, b.headers)) + " |",
                "|" + "---|" * len(b.headers),
            ]
            lines += ["| " + " | ".join(map(_md_cell, r)) + " |" for r in b.rows]
            out.append("\n".join(lines))
    return "\n\n".join(out) + "\n"


_CSS = """
body { font-family: sans-serif; max-width: 70em; margin: 2em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }
th { background: #eee; }
figure { display: inline-block; margin: 0.5em; vertical-align: top; max-width: 32em; }
figure img { max-width: 100%; }
figcaption { font-size: 0.85em; }
"""


def _data_uri(path: Path) -> str:
    mime = "image/gif" if path.suffix == ".gif" else "image/png"
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def render_html(blocks: Sequence[Block], root: Path) -> str:
    """The blocks as one self-contained HTML page (figures read from ``root`` and embedded)."""
    e = html.escape
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<title>spacerobot: reproduction of Zhang et al. (2015)</title>",
        f"<style>{_CSS}</style></head><body>",
    ]
    for b in blocks:
        if b.kind in ("h2", "h3"):
            out.append(f"<{b.kind}>{e(b.text)}</{b.kind}>")
        elif b.kind == "p":
            out.append(f"<p>{e(b.text)}</p>")
        elif b.kind == "pre":
            out.append(f"<pre>{e(b.text)}</pre>")
        elif b.kind == "figure":
            out.append(
                f'<figure><img src="{_data_uri(root / b.path)}" alt="{e(b.text)}">'
                f"<figcaption>{e(b.text)} ({e(b.path)})</figcaption></figure>"
            )
        elif b.kind == "table":
            head = "".join(f"<th>{e(h)}</th>" for h in b.headers)
            body = "".join(
                "<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>" for r in b.rows
            )
            out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"
