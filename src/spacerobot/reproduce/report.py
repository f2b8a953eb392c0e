"""The reproduction report, ``report.md`` and a self-contained ``report.html``, from the summary.

Both are rendered from one list of blocks (headings, paragraphs, tables, figures); the HTML
embeds every figure as a base64 PNG (and the animation as a base64 GIF), so it is one file.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = [
    "METRIC_UNITS",
    "README_BEGIN",
    "README_END",
    "Block",
    "build_blocks",
    "fmt",
    "readme_block",
    "render_html",
    "render_markdown",
    "verdict_summary",
]

from spacerobot.reproduce.blocks import Block, ci, fmt, render_html, render_markdown, table
from spacerobot.reproduce.wording import (
    README_BEGIN,
    README_END,
    mu_verdicts,
    readme_block,
    verdict_summary,
    winners,
)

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
    "gamma_star_ls_z1": "-",
    "momentum_drift": "kg m/s, kg m^2/s",
    "com_drift": "m",
    "rms_tau": "N m",
    "gamma_mu": "-",
    "W1_ls_fro2": "-",
    "W2_ls_fro2": "-",
    "gamma_star_ls_from5": "-",
    "gamma_star_resid_from5": "-",
    "gamma_star_taud_from5": "-",
    "gamma_star_ls_z1_from5": "-",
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
            f"{run['wall_time_s']:.1f} s (cases {run['simulation_time_s']:.1f} s, first run "
            f"including the compile; verdict stage {run.get('verdict_time_s', 0.0):.1f} s)."
            + (
                f" Quick mode: the paper cases run {fmt(run['t_final'])} s and the Monte Carlo "
                f"has {s['population']['n']} plants, so the whole-run numbers (settling over the "
                "run, gamma*) and the intervals differ from a full run; use the full run for the "
                "record."
                if run["mode"] == "quick"
                else ""
            ),
        ),
    ]


def _verdict_sentence(c: Mapping[str, Any]) -> str:
    return str(c["sentences"][0])


def _short(s: Mapping[str, Any]) -> list[Block]:
    return [Block("p", verdict_summary(s))]


def _headline(c: Mapping[str, Any]) -> str:
    part = next(p for p in c["parts"] if p["id"] == c["headline"])
    return f"{part['name']} ({part['threshold_text']})"


def _claims_overview(s: Mapping[str, Any]) -> list[Block]:
    rows = [
        (c["id"], c["verdict"], _headline(c), c["display"], c["n"], _verdict_sentence(c))
        for c in s["claims"]
    ]  # fmt: skip
    pop = s["population"]
    return [
        Block("h2", "Claims of the paper and verdicts"),
        Block(
            "p",
            f"Every claim is decided over the Monte Carlo population: {pop['description']}; "
            "plant j is the same in every setting (common random numbers), so each comparison "
            "is paired draw by draw. Each part of a claim names a metric, the settings it "
            "compares, a statistic (the median unless stated), a comparison and a threshold, "
            "all fixed in code (spacerobot.reproduce.claims) before the Monte Carlo was first "
            "run. The statistic's 95 % interval is a seeded percentile bootstrap. A part passes "
            "when the whole interval lies on the claimed side of its threshold, fails when it "
            "lies wholly on the other side, and is inconclusive when it straddles it; a claim "
            "holds when every condition passes, holds only under a condition when some pass and "
            "some fail, is inconclusive when none fails and some straddle, and does not hold "
            "otherwise. The paper's nominal plant (one run per setting) is decided by the same "
            "rule and shown beside the population; it decides nothing.",
        ),
        table(
            ("claim", "verdict", "headline part (claimed)", "estimate [95 % CI]", "n", "why"), rows
        ),
    ]


def _parameters(s: Mapping[str, Any]) -> list[Block]:
    rows = [
        (p["symbol"], p["value"], p["unit"], p["meaning"], p["source"]) for p in s["parameters"]
    ]
    return [
        Block("h2", "Parameters and their source"),
        table(("symbol", "value", "unit", "meaning", "source"), rows),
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
        Block("p", _shared_gains(s["cases"])),
        table(head, rows),
    ]


_OTHER_GAINS = ("eta1", "eta2", "xi1", "xi2", "rho1")


def _shared_gains(cases: Mapping[str, Any]) -> str:
    """The gains other than k1, k2: one sentence if every case shares them, else per case."""
    sets = {cid: tuple(c["gains"][k] for k in _OTHER_GAINS) for cid, c in cases.items()}
    text = lambda v: ", ".join(f"{k} = {x:g}" for k, x in zip(_OTHER_GAINS, v, strict=True))
    if len(set(sets.values())) == 1:
        return f"All {len(sets)} cases use {text(next(iter(sets.values())))}."
    return "Gains other than k1, k2: " + "; ".join(f"{c}: {text(v)}" for c, v in sets.items()) + "."


def _mu_of(s: Mapping[str, Any]) -> str:
    mus = {r["mu"] for r in s["gamma_star"] if r["mu"] is not None}
    return ", ".join(f"{m:g}" for m in sorted(mus)) or "n/a"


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
            f"gamma*: spec section 3 (mu = {_mu_of(s)}), *_from5 over [5 s, T]; "
            "gamma_star_ls_z1: the ls variant with y = z1 alone.",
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
        out += [Block("h3", title), table(("metric", "unit", *ids), rows)]
    return out


def _gamma(s: Mapping[str, Any]) -> list[Block]:
    rows = [
        (r["case"], r["t_start"], r["ls"], r.get("ls_z1"), r["resid"], r["taud"])
        for r in s["gamma_star"]
    ]
    return [
        Block("h2", "L2-gain index gamma* (eq. 32) in its three variants"),
        Block(
            "p",
            "gamma* = sqrt(int ||y||^2 / int ||Gamma||^2), y = [z1; z2] (lambda = 1), Gamma = "
            f"[tau_d; eps1; eps2]. ls: eps from a ridge fit W*_LS (mu = {_mu_of(s)}); resid: eps replaced "
            "by the running residual (optimistic); taud: Gamma = tau_d only. Over [0, T] the "
            "index is dominated by the initial transient (V(0) in eq. 31); the window from 5 s "
            "excludes it. n/a: int ||Gamma||^2 = 0.",
        ),
        table(
            (
                "case",
                "from t (s)",
                "gamma*_LS",
                "gamma*_LS (y = z1)",
                "gamma*_resid",
                "gamma*_taud",
            ),
            rows,
        ),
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
        table(("bounds", "Delta_J", "sigma_J", "Delta_Minv", "min |det J_G0|"), b_rows),
        table(head, rows),
    ]


def _part_row(p: Mapping[str, Any]) -> tuple[Any, ...]:
    nom = p["nominal"]
    return (
        p["name"], p["group"], p["formula"], p["display"], p["n"], p["outcome"],
        "n/a" if nom is None else f"{nom['display']} ({nom['outcome']})",
    )  # fmt: skip


def _claims_detail(s: Mapping[str, Any]) -> list[Block]:
    out = [Block("h2", "Claims in detail")]
    head = ("part", "condition", "rule", "estimate [95 % CI]", "n", "outcome", "nominal plant")
    for c in s["claims"]:
        conds = "; ".join(f"{g['id']}: {g['condition']} ({g['outcome']})" for g in c["groups"])
        out += [
            Block("h3", f"{c['id']}: {c['verdict']}"),
            Block("p", f"Claim: {c['text']}"),
            Block("p", f"Rule: {c['rule']}."),
            Block("p", f"Conditions: {conds}."),
            table(head, [_part_row(p) for p in c["parts"]]),
            Block("p", f"Conclusion: {c['conclusion']}"),
        ]
    return out


def _population(s: Mapping[str, Any]) -> list[Block]:
    pop = s["population"]
    rows = [(sid, n, pop["failed"][sid]) for sid, n in pop["runs"].items()]
    return [
        Block("h2", "Monte Carlo population"),
        Block(
            "p",
            f"{pop['description']}; the first {pop['n_long']} plants also run "
            f"{fmt(pop['t_long'])} s without tau_d (C6_long). The seeds are those that "
            f"'spacerobot study' gives draw j with seed = {pop['seed']} and replicates = "
            f"{pop['n']} (true_robot.uncertainty = 'random', delta = {fmt(pop['delta'])}); every "
            f"run's metrics are in {pop['table']}."
            + (
                " Quick mode: a smaller population; use the full run for the record."
                if s["run"]["mode"] == "quick"
                else ""
            ),
        ),
        table(("setting", "runs", "failed"), rows),
    ]


def _baselines(s: Mapping[str, Any]) -> list[Block]:
    b = s["baselines"]
    cases = b["cases"]
    head = (
        "controller",
        "gains",
        *(f"{c}: rms |z1| (mm) / rms tau / max |tau| (N m)" for c in cases),
    )
    rows = [
        (e["label"], fmt(e["gains"]), *(_cells(e["cases"][c]) for c in cases))
        for e in b["controllers"].values()
    ]
    tuned = [
        f"{e['label']}: {fmt(e['gains'])} ({e['tuning']['evaluations']} runs, "
        f"{'feasible' if e['tuning']['feasible'] else 'no feasible run: defaults kept'}; "
        f"within the budget on C1: {fmt(e['within_budget_C1'])})"
        for e in b["controllers"].values()
        if e["tuning"] is not None
    ]
    budget = b["budget"]
    return [
        Block("h2", "Baselines at the CNN law's torque budget"),
        Block(
            "p",
            "Each baseline's gains are chosen by 'spacerobot tune' (seeded differential "
            f"evolution, files under tuning/) to minimise {b['objective']} on C1 (the paper's "
            "plant and tau_d, every controller from the CNN law's matched joint rates "
            f"{fmt(b['start_rates'])} rad/s) subject to rms tau <= {budget['rms_tau']:.4g} N m "
            f"and max |tau| <= {budget['max_abs_tau']:.4g} N m, the CNN law's own on C1. Tuned: "
            + "; ".join(tuned)
            + ". The Monte Carlo column gives medians over the plants (same plants for every "
            "controller).",
        ),
        table(head, rows),
    ]


def _cells(case: Mapping[str, Any]) -> str:
    """'rms |z1| (mm) / rms tau / max |tau|', and the status where the run(s) failed."""
    nums = " / ".join(
        fmt(None if case[k] is None else case[k] * f)
        for k, f in (("rms_z1_5_10", 1e3), ("rms_tau", 1.0), ("max_abs_tau", 1.0))
    )
    return nums if case.get("status", "success") == "success" else f"{nums} ({case['status']})"


def _mu_sensitivity(s: Mapping[str, Any]) -> list[Block]:
    m = s["gamma_mu_sensitivity"]
    rows = [
        (r["mu"], f"[{r['t_start']:g}, {r['t_end']:g}]", r["gamma_star_ls"], r["gamma_star_ls_z1"],
         r["W1_ls_fro2"], r["W2_ls_fro2"])
        for r in m["C1"]
    ]  # fmt: skip
    spread = "; ".join(f"{k}: {fmt(v)}" for k, v in m["C1_spread"].items())
    l2 = []
    for r in m["l2"]:
        parts = "; ".join(
            f"{tid} {ci(t['estimate'], t['ci95'])} ({t['outcome']})"
            for tid, t in r["tests"].items()
        )
        l2.append((r["mu"], r["verdict"], parts))
    return [
        Block("h2", "Sensitivity of gamma* to the ridge weight mu"),
        Block(
            "p",
            f"The main value uses mu = {m['main_mu']:g} (spec section 3). C1 on the paper's plant "
            f"(the full run) for every mu; max / min over mu: {spread}. Below: the L2 claim "
            "decided with each mu (its ratios over the Monte Carlo plants): "
            + mu_verdicts(m["l2"], m["main_mu"]),
        ),
        table(
            ("mu", "window (s)", "gamma*_LS", "gamma*_LS (y = z1)", "||W1*||_F^2", "||W2*||_F^2"),
            rows,
        ),
        table(("mu", "L2 verdict", "parts: estimate [95 % CI] (outcome)"), l2),
    ]


def _monotone(
    rows: Sequence[Mapping[str, Any]], key: str, along: str, across: str
) -> tuple[int, int]:
    """At how many values of ``across`` gamma* strictly falls at every step up in ``along``."""
    lines: dict[float, list[tuple[float, float | None]]] = {}
    for r in rows:
        lines.setdefault(r[across], []).append((r[along], r[key]))
    falls = 0
    for pts in lines.values():
        vals = [v for _, v in sorted(pts)]
        falls += all(a is not None and b is not None and b < a for a, b in itertools.pairwise(vals))
    return falls, len(lines)


def _grid_facts(rows: Sequence[Mapping[str, Any]]) -> str:
    """What the grid shows, counted from its rows."""
    parts = []
    for key, out in (("gamma_star_ls", "[z1; z2]"), ("gamma_star_ls_z1", "z1")):
        k2 = _monotone(rows, key, "k2", "k1")
        k1 = _monotone(rows, key, "k1", "k2")
        parts.append(
            f"for y = {out}, gamma* falls at every step up in k2 at {k2[0]} of {k2[1]} values "
            f"of k1, and at every step up in k1 at {k1[0]} of {k1[1]} values of k2"
        )
    done = sum(bool(r["certified_LS"]) for r in rows)
    return (
        f"On the grid, {parts[0]}; {parts[1]}. Theorem 4 (corrected, fitted W_M) certifies the "
        f"run's own gamma*_LS at {done} of {len(rows)} points."
    )


def _grid(s: Mapping[str, Any]) -> list[Block]:
    g = s["gamma_grid"]
    rows = [
        (r["k1"], r["k2"], r["status"], r["gamma_star_ls"], r["gamma_star_ls_z1"],
         None if r["rms_z1_5_10"] is None else 1e3 * r["rms_z1_5_10"], r["gamma_min_WM1"],
         r["W_M1_ls"], r["W_M2_ls"], r["gamma_min_LS"], r["certified_LS"])
        for r in g["rows"]
    ]  # fmt: skip
    n = len(g["rows"])
    feasible = sum(r["gamma_min_LS"] is not None for r in g["rows"])
    feasible1 = sum(r["gamma_min_WM1"] is not None for r in g["rows"])
    return [
        Block("h2", "gamma* over the k1 x k2 grid and Theorem 4"),
        Block(
            "p",
            f"C1 on the paper's plant at every grid point, {fmt(g['horizon'])}-s runs through "
            "'spacerobot study' (files under studies/gamma_grid/). gamma_min: the corrected "
            f"(19)-(20) with the bounds {g['bounds']}, for W_M = 1 (feasible at {feasible1} of "
            f"{n} points) and for the run's fitted W_M = ||W_i*_LS||_F^2 (feasible at "
            f"{feasible} of {n}); certified: the conditions hold at the run's own gamma*_LS. "
            + _grid_facts(g["rows"]),
        ),
        table(
            (
                "k1",
                "k2",
                "status",
                "gamma*_LS",
                "gamma*_LS (y = z1)",
                "rms |z1| (mm)",
                "gamma_min (W_M = 1)",
                "W_M1 (LS)",
                "W_M2 (LS)",
                "gamma_min (LS)",
                "certified",
            ),
            rows,
        ),
    ]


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
        *_short(summary),
        *_claims_overview(summary),
        *winners(summary),
        *_population(summary),
        *_baselines(summary),
        *_parameters(summary),
        *_cases(summary),
        *_metrics(summary),
        *_gamma(summary),
        *_mu_sensitivity(summary),
        *_theorem4(summary),
        *_grid(summary),
        *_claims_detail(summary),
        *_figures(figures),
    ]
