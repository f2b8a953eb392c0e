"""The verdicts in words: the report's opening paragraph, its "which controller wins where",
and the README's summary, every sentence written from ``summary.json`` (no sentence survives a
flipped verdict; a test flips them).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from spacerobot.reproduce.blocks import Block

__all__ = [
    "README_BEGIN",
    "README_END",
    "part_text",
    "readme_block",
    "reason",
    "tuning_sentence",
    "verdict_summary",
    "wins",
]


def _mm(v: Any) -> str:
    return "n/a" if v is None else f"{1e3 * v:.3g} mm"


def _ratio_words(e: Mapping[str, Any]) -> str:
    lo, hi = e["ci95"]
    if lo is None or hi is None:
        return "no estimate"
    side = "smaller" if hi < 1 else ("larger" if lo > 1 else "not clearly different")
    return f"{e['estimate']:.3g} x CNN-L2's (95 % CI {lo:.3g} to {hi:.3g}): {side}"


def wins(b: Mapping[str, Any]) -> list[str]:
    """Sentences: which controller tracks best in each case, and the paired Monte Carlo ratios."""
    ctrls = b["controllers"]
    label = lambda n: ctrls[n]["label"]
    out = []
    for case in b["cases"]:
        vals = sorted(
            ((n, e["cases"][case]["rms_z1_5_10"]) for n, e in ctrls.items()),
            key=lambda x: float("inf") if x[1] is None else x[1],
        )
        rest = ", ".join(f"{label(n)} {_mm(v)}" for n, v in vals[1:])
        where = _CASE_WORDS.get(case, case)
        out.append(
            f"{where}: {label(vals[0][0])} tracks best ({_mm(vals[0][1])} rms |z1| on [5, 10] s); "
            f"then {rest}."
        )
    for case, start in (("MC", "from the matched start"), ("MC_rest", "from rest")):
        ratios = [
            f"{label(n)} {_ratio_words(e['cases'][case]['ratio_to_cnn_l2'])}"
            for n, e in ctrls.items()
            if case in e["cases"] and "ratio_to_cnn_l2" in e["cases"][case]
        ]
        if ratios:
            out.append(
                f"Paired over the held-out Monte Carlo plants {start}, each controller's error "
                "against CNN-L2 with the paper's gains is " + "; ".join(ratios) + "."
            )
    return out


_CASE_WORDS = {
    "C1": "On C1 (the paper's plant and tau_d)",
    "C1_visible": "Under the visible disturbance (C1_visible)",
    "C1_rest": "From rest (C1_rest)",
    "MC": "Over the held-out Monte Carlo plants (medians)",
    "MC_rest": "Over the held-out Monte Carlo plants from rest (medians)",
}


def winners(s: Mapping[str, Any]) -> list[Block]:
    b = s["baselines"]
    return [Block("h2", "Which controller wins where"), Block("p", " ".join(wins(b)))]


_VERBS = {  # verdict -> (one claim, several claims)
    "holds": ("holds", "hold"),
    "holds only under a condition": ("holds only under a condition", "hold only under a condition"),
    "does not hold": ("does not hold", "do not hold"),
    "inconclusive": ("is inconclusive", "are inconclusive"),
}


def _and(items: Sequence[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def part_text(p: Mapping[str, Any]) -> str:
    """A part with its estimate and threshold: "minor overshoot 26.3 % [25.4, 27.1] against
    < 20 %" (and "unstable over the bootstrap seeds" where it is)."""
    text = f"{p['name']} {p['display']} against {p['threshold_text']}"
    if p.get("too_few_runs"):
        text += f" (not decided: {p['n']} runs are too few)"
    elif not p.get("stable", True):
        n = len(p.get("seed_outcomes", []))
        text += f" (unstable over {n} bootstrap seeds: decided inconclusive)"
    return text


def _parts(c: Mapping[str, Any], outcome: str) -> list[Mapping[str, Any]]:
    return [p for p in c["parts"] if p["outcome"] == outcome]


def _why(c: Mapping[str, Any]) -> str:
    """Why a claim did not simply hold: its conditions, or every failing or straddling part
    with its numbers, then the parts that pass (none is left out)."""
    if c["verdict"] == "holds only under a condition":
        yes = [g["label"] for g in c["groups"] if g["outcome"] == "pass"]
        no = [g["label"] for g in c["groups"] if g["outcome"] != "pass"]
        bad = [part_text(p) for p in c["parts"] if p["outcome"] != "pass"]
        return f"{_and(yes)}, not {_and(no)}: " + "; ".join(bad)
    wanted = "fail" if c["verdict"] == "does not hold" else "inconclusive"
    text = "; ".join(part_text(p) for p in _parts(c, wanted))
    rest = [] if wanted == "inconclusive" else _parts(c, "inconclusive")
    if rest:
        text += "; undecided: " + "; ".join(part_text(p) for p in rest)
    good = [p["name"] for p in _parts(c, "pass")]
    return text + (f"; {_and(good)} {'passes' if len(good) == 1 else 'pass'}" if good else "")


def reason(c: Mapping[str, Any]) -> str:
    """The one-line reason of a verdict, with the numbers of every part that decides it."""
    if c["verdict"] == "holds":
        return "every part passes: " + "; ".join(part_text(p) for p in c["parts"])
    return _why(c)


def tuning_sentence(b: Mapping[str, Any]) -> str:
    """How the controllers were tuned, true to what the tuning found, and where the budget
    held on the held-out plants (no final period)."""
    ctrls = b["controllers"]
    tuned = [e for e in ctrls.values() if e.get("tuning") is not None]
    ok = [e["short"] for e in tuned if e["tuning"]["feasible"]]
    failed = [e["short"] for e in tuned if not e["tuning"]["feasible"]]
    n = b.get("training", {}).get("n", "the")
    where = f"the CNN law's torque budget on {n} training plants"
    if tuned and not failed:
        head = f"Every controller, CNN-L2 included, was tuned to {where}"
    elif ok:
        head = (
            f"{_cap(_and(ok))} {'was' if len(ok) == 1 else 'were'} tuned to {where}; for "
            f"{_and(failed)} no candidate met the budget, so the defaults are used"
        )
    else:
        head = f"No controller could be tuned to {where} ({_and(failed)}: the defaults are used)"
    held = [e["short"] for e in ctrls.values() if e.get("budget_held")]
    broke = [e["short"] for e in ctrls.values() if not e.get("budget_held")]
    if not broke:
        return head + "; on the held-out plants the budget held for every controller"
    return (
        f"{head}; on the held-out plants the budget held for {_and(held) if held else 'none'}, "
        f"not for {_and(broke)}"
    )


def verdict_summary(s: Mapping[str, Any]) -> str:
    """The verdicts, their sensitivity to mu and the baselines in a few sentences, from the summary.

    The report's summary paragraph; every claim that does not simply hold carries all its
    deciding parts (:func:`_why`), and the tuning sentence is true to what the tuning found
    (:func:`tuning_sentence`).
    """
    by: dict[str, list[str]] = {}
    for c in s["claims"]:
        why = "" if c["verdict"] == "holds" else f" ({_why(c)})"
        by.setdefault(c["verdict"], []).append(f'"{c["short"]}"{why}')
    head = "; ".join(
        f"{_and(items)} {_VERBS[v][len(items) > 1]}" for v, items in _ordered(by).items()
    )
    b = s["baselines"]
    w = b["winners"]
    short = lambda case: b["controllers"][w[case]]["short"]
    mu = s["gamma_mu_sensitivity"]
    mu_text = ""
    if len({r["verdict"] for r in mu["l2"]}) > 1:
        mu_text = "The L2 claim with other ridge weights of gamma*: "
        mu_text += mu_verdicts(mu["l2"], mu["main_mu"]) + " "
    where = [f"{short(case)}'s {_WHERE[case]}" for case in w if w[case] is not None]
    return (
        f"Over {s['population']['n']} random plants ({s['run']['mode']} run): {head}. "
        + mu_text
        + f"{tuning_sentence(b)}. The lowest steady error is {_and(where)}."
    )


def _ordered(by: Mapping[str, list[str]]) -> dict[str, list[str]]:
    return {v: by[v] for v in _VERBS if v in by}


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


#: The markers of the README's summary of the verdicts.
README_BEGIN = "<!-- verdicts: written by scripts/update_docs_report.sh from docs/reproduction/summary.json -->"
README_END = "<!-- /verdicts -->"


def readme_block(s: Mapping[str, Any]) -> str:
    """The README's summary of the verdicts between its markers: one line per verdict, naming
    the claims each with its reason (the deciding parts and their numbers), then where each
    controller wins."""
    by: dict[str, list[str]] = {}
    for c in s["claims"]:
        by.setdefault(c["verdict"], []).append(f'"{c["short"]}" ({reason(c)})')
    lines = [
        README_BEGIN,
        f"Verdicts over {s['population']['n']} random plants ({s['run']['mode']} run; the rules, "
        "estimates and 95 % intervals are in the report):",
        "",
    ]
    lines += [f"- **{v}**: {'; '.join(items)}." for v, items in _ordered(by).items()]
    b = s["baselines"]
    best: dict[str, list[str]] = {}
    for case, name in b["winners"].items():
        if name is not None:
            best.setdefault(b["controllers"][name]["short"], []).append(_WHERE[case])
    lines.append(
        f"- **baselines**: {tuning_sentence(b)}. The lowest steady error is "
        + "; ".join(f"{who}'s {_and(where)}" for who, where in best.items())
        + "."
    )
    mu = s["gamma_mu_sensitivity"]
    if len({r["verdict"] for r in mu["l2"]}) > 1:
        lines.append("- **gamma***: the L2 verdict depends on its ridge weight: "
                     + mu_verdicts(mu["l2"], mu["main_mu"]))  # fmt: skip
    lines.append(README_END)
    return "\n".join(lines)


_WHERE = {"C1": "on C1", "C1_visible": "under the visible disturbance",
          "C1_rest": "from rest", "MC": "over the held-out plants",
          "MC_rest": "over the held-out plants from rest"}  # fmt: skip


def mu_verdicts(rows: Sequence[Mapping[str, Any]], main: float) -> str:
    """Which verdict the L2 claim gets at which mu, and whether that is the main one."""
    by: dict[str, list[str]] = {}
    for r in rows:
        by.setdefault(r["verdict"], []).append(f"{r['mu']:g}")
    main_verdict = next(r["verdict"] for r in rows if r["mu"] == main)
    text = "; ".join(f"'{v}' for mu = {', '.join(mus)}" for v, mus in by.items())
    same = (
        "the same verdict at every mu"
        if len(by) == 1
        else f"the verdict depends on mu (the record uses mu = {main:g}: '{main_verdict}')"
    )
    return f"{text}: {same}."
