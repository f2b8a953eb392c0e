"""The reproduction report, ``report.md`` and a self-contained ``report.html``, from the summary.

Both are rendered from one list of blocks (headings, paragraphs, tables, figures); the HTML
embeds every figure as a base64 PNG (and the animation as a base64 GIF), so it is one file.

The report is a sequence of :class:`Section` s (:data:`SECTIONS`, in order): the opening, one
panel per claim (its verdict, the figure of each part over the Monte Carlo plants, the reason,
the margins and the alternative readings), the summary, then the tables, then the paper's
figures. A section is a function of the summary and the figure list that returns blocks (none
when its part of the summary is absent), so a new part of the reproduction adds one function
and one entry: ``SECTIONS`` is the only list to edit, e.g. ``Section("implementation", f)``
after ``"empirical_l2_gain"``.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Mapping, Sequence
from typing import Any

__all__ = [
    "METRIC_UNITS",
    "README_BEGIN",
    "README_END",
    "SECTIONS",
    "Block",
    "Section",
    "build_blocks",
    "fmt",
    "implementation_sentence",
    "readme_block",
    "render_html",
    "render_markdown",
    "transient_sentence",
    "verdict_summary",
]

from spacerobot.reproduce.blocks import Block, ci, fmt, render_html, render_markdown, table
from spacerobot.reproduce.wording import (
    README_BEGIN,
    README_END,
    mu_verdicts,
    readme_block,
    reason,
    tuning_sentence,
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
            "below is simulated by spacerobot from the design notes (``docs/design.md``), and every verdict "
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
            "cut at 10 s (the design notes' k1 table); ripple_z1dot_rms: rms of the velocity error "
            "above 1 Hz after 5 s; W*_growth: max ||W_i||_F over the second half / first half; "
            f"gamma*: design notes section 3 (mu = {_mu_of(s)}), *_from5 over [5 s, T]; "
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
            "by the running residual (optimistic); taud: Gamma = tau_d only. The window from "
            "5 s leaves out the initial transient (V(0) in eq. 31). "
            + transient_sentence(s["gamma_star"])
            + " n/a: int ||Gamma||^2 = 0.",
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


#: Two gamma* differing by less than this share are "about the same".
SAME_SHARE = 0.05


def transient_sentence(rows: Sequence[Mapping[str, Any]], case: str = "C1") -> str:
    """What leaving out the transient does to a case's gamma*_LS, from the table's numbers.

    Parameters
    ----------
    rows : sequence of mapping
        ``summary.json``'s ``gamma_star`` rows (``case``, ``t_start``, ``ls``).
    case : str

    Returns
    -------
    str
        E.g. "For C1, gamma*_LS is 0.2474 over the whole run and 0.2481 from 5 s: about the
        same (within 5 %), so the transient does not dominate it."; "" without both numbers.
    """
    by = {r["t_start"]: r["ls"] for r in rows if r["case"] == case}
    whole, late = by.get(0.0), next((v for t, v in by.items() if t > 0), None)
    if whole is None or late is None or late == 0:
        return ""
    t0 = next(t for t in by if t > 0)
    ratio = whole / late
    if abs(ratio - 1.0) <= SAME_SHARE:
        what = (
            f"about the same (within {100 * SAME_SHARE:g} %), so the transient does not dominate it"
        )
    elif ratio > 1:
        what = f"the transient raises it {ratio:.3g}-fold"
    else:
        what = f"the whole run's is {1 / ratio:.3g} times smaller: the transient lowers it"
    return (
        f"For {case}, gamma*_LS is {whole:.4g} over the whole run and {late:.4g} from "
        f"{t0:g} s: {what}."
    )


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
            "direction); the corrected (20) uses sigma_J = inf sigma_min(J_G0) (design notes section 7, "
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
    f = p.get("flip_threshold")
    flip = "n/a" if f is None else f"{f['direction']} past {f['display']}: {f['outcome']}"
    return (
        p["name"], p["group"], p["formula"], p["display"], p["n"], p["outcome"],
        p.get("stable", True), flip,
        "n/a" if nom is None else f"{nom['display']} ({nom['outcome']})",
    )  # fmt: skip


def _claims_detail(s: Mapping[str, Any]) -> list[Block]:
    out = [Block("h2", "Claims in detail")]
    head = ("part", "condition", "rule", "estimate [95 % CI]", "n", "outcome", "stable",
            "nearest flip", "nominal plant")  # fmt: skip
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


def _budget_cells(e: Mapping[str, Any], start: str) -> str:
    h = e["held_out"][start]
    nums = f"{fmt(h['p95_rms_tau'])} / {fmt(h['p95_max_abs_tau'])}"
    return f"{nums} ({'within' if h['within'] else 'over'})"


def _baselines(s: Mapping[str, Any]) -> list[Block]:
    b = s["baselines"]
    cases = b["cases"]
    ctrls = b["controllers"]
    head = (
        "controller", "gains",
        *(f"{c}: rms |z1| (mm) / rms tau / max |tau| (N m)" for c in cases),
        "held-out p95 rms tau / max |tau| (N m), matched", "from rest",
        "budget held (held-out, matched)",
    )  # fmt: skip
    rows = [
        (e["label"], fmt(e["gains"]), *(_cells(e["cases"][c]) for c in cases),
         _budget_cells(e, "matched"), _budget_cells(e, "rest"), e["budget_held"])
        for e in ctrls.values()
    ]  # fmt: skip
    tuned = [
        f"{e['label']}: {fmt(e['gains'])} ({e['tuning']['evaluations']} candidates x "
        f"{b['training']['n']} plants, "
        + (
            f"feasible: median {1e3 * e['tuning']['value']:.3g} mm, p95 rms tau "
            f"{e['tuning']['p95_rms_tau']:.4g} N m, p95 max |tau| "
            f"{e['tuning']['p95_max_abs_tau']:.4g} N m"
            if e["tuning"]["feasible"]
            else "no candidate met the budget: the defaults are used"
        )
        + ")"
        for e in ctrls.values()
        if e["tuning"] is not None
    ]
    budget = b["budget"]
    held = [e["short"] for e in ctrls.values() if e["budget_held"]]
    broke = [e["short"] for e in ctrls.values() if not e["budget_held"]]
    held_text = (
        f"The budget held on the held-out plants (matched start) for {', '.join(held) or 'none'}"
    )
    held_text += f"; not for {', '.join(broke)}." if broke else "."
    paper, tuned_cnn = ctrls.get("cnn_l2"), ctrls.get("cnn_l2_tuned")
    side = []
    if paper is not None and tuned_cnn is not None:
        side = [
            table(
                ("CNN-L2", "gains", "C1 rms |z1| (mm)", "held-out median (mm), matched",
                 "held-out median (mm), from rest", "held-out p95 rms / max |tau|, matched"),
                [(e["label"], fmt(e["gains"]), _mm(e["cases"]["C1"]["rms_z1_5_10"]),
                  _mm(e["cases"]["MC"]["rms_z1_5_10"]), _mm(e["cases"]["MC_rest"]["rms_z1_5_10"]),
                  _budget_cells(e, "matched")) for e in (paper, tuned_cnn)],
            )
        ]  # fmt: skip
    return [
        Block("h2", "Controllers at the CNN law's torque budget, over the plant population"),
        Block(
            "p",
            f"{tuning_sentence(b)}. Every controller, CNN-L2 included, is tuned by the same "
            "procedure: seeded differential evolution over its two gains (log scale), each "
            f"candidate run on C1 on {b['training']['n']} training plants (seeds disjoint from "
            f"the {b['held_out']['n']} held-out Monte Carlo plants: "
            f"{'disjoint' if b['disjoint'] else 'NOT disjoint'}), minimising the median "
            f"{b['objective']} subject to the 95th percentiles of rms tau <= "
            f"{budget['rms_tau']:.4g} N m and of max |tau| <= {budget['max_abs_tau']:.4g} N m, "
            "the CNN law's own with the paper's gains on those plants. Every controller "
            f"starts from the CNN law's matched joint rates {fmt(b['start_rates'])} rad/s. "
            "Tuned: " + "; ".join(tuned) + ". " + held_text + " The MC columns give medians "
            "over the held-out plants (the same plants for every controller); 'budget held' "
            "compares each controller's 95th percentiles there with the CNN law's (the paper's "
            "gains) on the same plants and start.",
        ),
        *side,
        table(head, rows),
    ]


def _mm(v: Any) -> str:
    return "n/a" if v is None else f"{1e3 * v:.3g}"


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
            f"The main value uses mu = {m['main_mu']:g} (design notes section 3). C1 on the paper's plant "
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


def _figures(s: Mapping[str, Any], figures: Sequence[Mapping[str, str]]) -> list[Block]:
    """The paper's Figs 1-12 and the other figures (the claim panels are in the panels)."""
    panels = {c.get("figure") for c in s["claims"]}
    out = [Block("h2", "Figures")]
    out += [
        Block("figure", f["title"], path=f["png"])
        for f in figures
        if f["png"] not in panels and f["stem"] not in _IMPLEMENTATION_STEMS
    ]
    return out


def _flip_text(p: Mapping[str, Any]) -> str:
    """Where a part's outcome flips, and the claim's verdict there."""
    if not p.get("flips"):
        return f"{p['name']}: no interval, no flip point"
    steps = [
        f"{'raising' if f['direction'] == 'raise' else 'lowering'} "
        + ("the threshold" if f["edge"] == "threshold" else f"the band's {f['edge']} edge")
        + f" past {f['display']} makes it {f['outcome']} (claim: {f['claim_verdict']})"
        for f in p["flips"]
    ]
    return f"{p['name']} ({p['outcome']} against {p['threshold_text']}): " + "; ".join(steps)


def _reading_text(r: Mapping[str, Any]) -> str:
    return (
        f"Alternative reading ({r['label']}), {r['title']}: {r['verdict']}. {r['why']} "
        f"Rule: {r['rule']}. Reason: {reason(r)}."
    )


def _panel(c: Mapping[str, Any], i: int, mode: str) -> list[Block]:
    undecided = ""
    if c.get("decided") is False:
        undecided = " (not decided in quick mode)" if mode == "quick" else " (not decided)"
    out = [
        Block("h3", f"{i}. {c['short']}: {c['verdict']}{undecided}"),
        Block("p", f"Claim ({c['id']}): {c['text']} Verdict: {c['verdict']}. {c['sentences'][0]}"),
    ]
    if undecided:
        where = " in quick mode" if mode == "quick" else ""
        out.append(Block("p", f"Not decided{where}: {c['not_decided']}."))
    if c.get("figure"):
        out.append(
            Block(
                "figure",
                f"{c['id']}: each part's quantity on the {c['parts'][0]['n']} Monte Carlo plants "
                "(dots), the threshold (dashed), the statistic with its 95 % CI (square, "
                "coloured by outcome) and the nominal plant (diamond)",
                path=c["figure"],
                wide=True,
            )
        )
    out.append(Block("p", f"Reason: {reason(c)}."))
    out.append(Block("p", "Margins: " + " | ".join(_flip_text(p) for p in c["parts"]) + "."))
    out += [Block("p", _reading_text(r)) for r in c.get("alternative_readings", [])]
    return out


def _panels(s: Mapping[str, Any], figures: Sequence[Mapping[str, str]]) -> list[Block]:
    out = [
        Block("h2", "The claims, one panel each"),
        Block(
            "p",
            f"Each claim is decided over {s['population']['description']} by a rule fixed "
            "before the data (the tables below give it in full); a part's statistic passes "
            "when its 95 % bootstrap interval lies wholly on the claimed side of the "
            f"threshold. Intervals use {s['run'].get('n_resamples', 'n/a')} resamples; a part "
            f"whose outcome differs across {s['run'].get('n_bootstrap_seeds', 'n/a')} bootstrap "
            "seeds is unstable and decided as inconclusive. The margins give the thresholds "
            "at which each part's outcome would change, and the claim's verdict there.",
        ),
    ]
    for i, c in enumerate(s["claims"], 1):
        out += _panel(c, i, s["run"]["mode"])
    return out


def _l2_gain(s: Mapping[str, Any], figures: Sequence[Mapping[str, str]]) -> list[Block]:
    g = s.get("empirical_l2_gain")
    if not g:
        return []
    rows = []
    for r in g["settings"]:
        a, b = r["z1z2"] or {}, r["z1"] or {}
        rows.append((r["case"] or "", r["k1"], r["k2"], a.get("gain"), a.get("worst"),
                     b.get("gain"), b.get("worst"), r["gamma_star_ls"], r["gamma_star_ls_z1"],
                     r["gamma_min_WM1"], r["gamma_min_LS"]))  # fmt: skip
    top = max(g["frequencies"])
    edge = [
        f"k1 = {r['k1']:g}, k2 = {r['k2']:g}" for r in g["settings"]
        if r["z1z2"] and r["z1z2"]["worst"].endswith(f"{top:.3g} rad/s")
    ]  # fmt: skip
    edge_text = (
        f" At {len(edge)} of {len(g['settings'])} settings the worst disturbance is the "
        f"highest frequency of the set ({top:g} rad/s), so the true worst case may lie above it."
        if edge
        else ""
    )
    scope = (
        "over the k1 x k2 grid"
        if g.get("grid")
        else "for the L2 claim's gain settings (the grid: full run only)"
    )
    return [
        Block("h2", "Empirical L2 gain (worst case over disturbances) beside gamma* and Theorem 4"),
        Block(
            "p",
            f"C1 on the paper's plant at each gain setting ({scope}), {fmt(g['horizon'])}-s runs "
            f"with each of {len(g['disturbances'])} disturbances of equal energy "
            f"||tau_d||_2 = {g['energy']:.4g} N m s^(1/2) ({g['energy_of']}): sinusoids on each "
            f"joint at {len(g['frequencies'])} frequencies from {min(g['frequencies']):g} to "
            f"{top:g} rad/s, steps and seeded band-limited noise ({g['runs']} runs). The gain "
            "is the largest ratio ||y||_2 / ||tau_d||_2, y the output the disturbance causes "
            "(the run minus the same run without tau_d): a lower bound of the closed loop's L2 "
            "gain at this energy. gamma*_LS is the energy index of the run with the paper's "
            "tau_d; gamma_min is Theorem 4's corrected bound (W_M = 1, and the run's fitted "
            "W_M)." + edge_text,
        ),
        table(
            ("case", "k1", "k2", "L2 gain, y = [z1; z2]", "worst disturbance", "L2 gain, y = z1",
             "worst disturbance", "gamma*_LS", "gamma*_LS (y = z1)", "gamma_min (W_M = 1)",
             "gamma_min (LS)"),
            rows,
        ),
    ]  # fmt: skip


#: The implementation part's figures (shown in its section, not among the other figures).
_IMPLEMENTATION_STEMS = ("fig23_rms_vs_period", "fig24_rms_vs_delay")


def implementation_sentence(imp: Mapping[str, Any]) -> str:
    """Whether the paper's tracking claim survives a 100 Hz controller with a one-period
    delay: the recorded rule's verdict on the CNN law's runs there, with its parts."""
    t = imp["tracking_at_100hz_one_period_delay"]
    parts = "; ".join(
        f"{p['name']}: {p['outcome']}" for p in t["parts"] if p.get("name") is not None
    )
    survives = {
        "holds": "survives",
        "does not hold": "does not survive",
    }.get(t["verdict"], "is not decided by")
    return (
        f"On a flight computer (the CNN law at {1e3 * t['period_s']:g} ms, the command applied "
        f"{1e3 * t['delay_s']:g} ms after its measurement), the tracking claim's recorded rule "
        f"gives '{t['verdict']}' over {t['n']} plants ({parts}): the paper's tracking claim "
        f"{survives} this implementation"
        + ("." if survives != "is not decided by" else " (its verdict is inconclusive).")
    )


def _implementation(s: Mapping[str, Any], figures: Sequence[Mapping[str, str]]) -> list[Block]:
    imp = s.get("implementation")
    if not imp:
        return []
    rows = []
    for c in imp["controllers"].values():
        by_p = {r["period_s"]: r for r in c["rms_vs_period"]}
        by_d = {r["delay_periods"]: r for r in c["rms_vs_delay"]}
        capped = " (at least: the cap)" if c["margin_capped"] else ""
        rows.append((
            c["label"],
            *(1e3 * by_p[p]["rms_z1_5_10_median"] for p in imp["periods_s"]),
            *(1e3 * by_d[k]["rms_z1_5_10_median"] for k in imp["delay_periods"]),
            f"{1e3 * c['delay_margin_s']:g} ms{capped}",
            f"{1e3 * c['delay_margin_median_s']:g} ms",
        ))  # fmt: skip
    figs = [
        Block("figure", f["title"], path=f["png"])
        for f in figures
        if f["stem"] in _IMPLEMENTATION_STEMS
    ]
    return [
        Block("h2", "Robustness to implementation: the control period, the delay, the margin"),
        Block(
            "p",
            f"CNN-L2 (the paper's gains) and the tuned baselines on C1 as sampled-data "
            f"controllers ({fmt(imp['horizon'])}-s runs on the first {imp['n_plants']} Monte "
            "Carlo plants, from the matched start): the torque held between updates, the "
            "controller's states updated once per period, no sensor noise. The delay margin "
            f"is the largest delay (whole ms, up to {1e3 * imp['margin_max_s']:g} ms) at which "
            f"the {1e3 * imp['margin_period_s']:g}-ms run still finishes without diverging, by "
            "bisection per plant (a run failing at a delay is taken to fail at longer ones); "
            "the table gives the smallest over the plants and the median.",
        ),
        Block("p", implementation_sentence(imp)),
        *figs,
        table(
            ("controller", *(f"rms, T = {1e3 * p:g} ms (mm)" for p in imp["periods_s"]),
             *(f"rms, delay {k} T (mm)" for k in imp["delay_periods"]),
             "delay margin (smallest)", "delay margin (median)"),
            rows,
        ),
    ]  # fmt: skip


def _opening(s: Mapping[str, Any], figures: Sequence[Mapping[str, str]]) -> list[Block]:
    return _intro(s)


def _summary(s: Mapping[str, Any], figures: Sequence[Mapping[str, str]]) -> list[Block]:
    return [Block("h2", "In short"), *_short(s)]


def _only_summary(
    f: Callable[[Mapping[str, Any]], list[Block]], key: str | None = None
) -> Callable[[Mapping[str, Any], Sequence[Mapping[str, str]]], list[Block]]:
    """A section of the summary alone (none when ``key`` is absent from it)."""

    def build(s: Mapping[str, Any], figures: Sequence[Mapping[str, str]]) -> list[Block]:
        return [] if key is not None and key not in s else f(s)

    return build


@dataclasses.dataclass(frozen=True)
class Section:
    """One section of the report.

    Attributes
    ----------
    id : str
    build : callable(summary, figures) -> list of Block
        Its blocks; an empty list leaves the section out.
    """

    id: str
    build: Callable[[Mapping[str, Any], Sequence[Mapping[str, str]]], list[Block]]


#: The report's sections, in order: figures first, then the tables, then the paper's figures.
SECTIONS: tuple[Section, ...] = (
    Section("opening", _opening),
    Section("panels", _panels),
    Section("summary", _summary),
    Section("claims", _only_summary(_claims_overview)),
    Section("winners", _only_summary(winners, "baselines")),
    Section("population", _only_summary(_population)),
    Section("baselines", _only_summary(_baselines, "baselines")),
    Section("empirical_l2_gain", _l2_gain),
    Section("implementation", _implementation),
    Section("parameters", _only_summary(_parameters)),
    Section("cases", _only_summary(_cases)),
    Section("metrics", _only_summary(_metrics)),
    Section("gamma_star", _only_summary(_gamma)),
    Section("gamma_mu_sensitivity", _only_summary(_mu_sensitivity, "gamma_mu_sensitivity")),
    Section("theorem4", _only_summary(_theorem4)),
    Section("gamma_grid", _only_summary(_grid, "gamma_grid")),
    Section("claims_detail", _only_summary(_claims_detail)),
    Section("figures", _figures),
)


def build_blocks(
    summary: Mapping[str, Any],
    figures: Sequence[Mapping[str, str]],
    sections: Sequence[Section] = SECTIONS,
) -> list[Block]:
    """The report's blocks, section by section.

    Parameters
    ----------
    summary : mapping
        The content of ``summary.json``.
    figures : sequence of mapping
        ``{'title', 'png'}`` per figure (path relative to the report), the GIF included.
    sections : sequence of Section
        Default :data:`SECTIONS`.

    Returns
    -------
    list of Block
    """
    return [b for sec in sections for b in sec.build(summary, figures)]
