"""The verdicts in words: the report's opening paragraph, its "which controller wins where",
and the README's summary, every sentence written from ``summary.json`` (no sentence survives a
flipped verdict; a test flips them).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from spacerobot.reproduce.blocks import Block

__all__ = ["README_BEGIN", "README_END", "readme_block", "verdict_summary", "wins"]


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
    ratios = [
        f"{label(n)} {_ratio_words(e['cases']['MC']['ratio_to_cnn_l2'])}"
        for n, e in ctrls.items()
        if "ratio_to_cnn_l2" in e["cases"]["MC"]
    ]
    out.append(
        "Paired over the Monte Carlo plants, each baseline's error is " + "; ".join(ratios) + "."
    )
    return out


_CASE_WORDS = {
    "C1": "On C1 (the paper's plant and tau_d)",
    "C1_visible": "Under the visible disturbance (C1_visible)",
    "C1_rest": "From rest (C1_rest)",
    "MC": "Over the Monte Carlo plants (medians)",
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


def _why(c: Mapping[str, Any]) -> str:
    """Why a claim did not simply hold: its conditions, or its failing or straddling parts."""
    if c["verdict"] == "holds only under a condition":
        yes = [g["label"] for g in c["groups"] if g["outcome"] == "pass"]
        no = [g["label"] for g in c["groups"] if g["outcome"] != "pass"]
        return f"{_and(yes)}, not {_and(no)}"
    wanted = "fail" if c["verdict"] == "does not hold" else "inconclusive"
    bad = [p for p in c["parts"] if p["outcome"] == wanted]
    text = " and ".join(
        f"{p['name']} {p['display']} against {p['threshold_text']}" for p in bad[:2]
    )
    text += f" and {len(bad) - 2} more" if len(bad) > 2 else ""
    good = [p["name"] for p in c["parts"] if p["outcome"] == "pass"]
    return text + (f"; {_and(good)} {'passes' if len(good) == 1 else 'pass'}" if good else "")


def verdict_summary(s: Mapping[str, Any]) -> str:
    """The verdicts, their sensitivity to mu and the baselines in a few sentences, from the summary.

    The report's opening paragraph and the README's summary (:func:`readme_block`).
    """
    by: dict[str, list[str]] = {}
    for c in s["claims"]:
        why = "" if c["verdict"] == "holds" else f" ({_why(c)})"
        by.setdefault(c["verdict"], []).append(f'"{c["short"]}"{why}')
    head = "; ".join(
        f"{_and(items)} {_VERBS[v][len(items) > 1]}" for v, items in _ordered(by).items()
    )
    b = s["baselines"]
    w, short = b["winners"], lambda case: b["controllers"][w[case]]["short"]
    mu = s["gamma_mu_sensitivity"]
    mu_text = ""
    if len({r["verdict"] for r in mu["l2"]}) > 1:
        mu_text = "The L2 claim with other ridge weights of gamma*: "
        mu_text += mu_verdicts(mu["l2"], mu["main_mu"]) + " "
    return (
        f"In short, over {s['population']['n']} random plants ({s['run']['mode']} run): {head}. "
        + mu_text
        + f"With every baseline tuned to the CNN law's torque budget on C1, the lowest steady "
        f"error is {short('C1')}'s on C1, {short('C1_visible')}'s under the visible "
        f"disturbance, {short('C1_rest')}'s from rest and {short('MC')}'s over the plants."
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
    the claims (and a conditional claim's condition), then where each controller wins; the
    numbers and intervals are in the report."""
    by: dict[str, list[str]] = {}
    for c in s["claims"]:
        cond = f" ({_why(c)})" if c["verdict"] == "holds only under a condition" else ""
        by.setdefault(c["verdict"], []).append(f'"{c["short"]}"{cond}')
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
        best.setdefault(b["controllers"][name]["short"], []).append(_WHERE[case])
    lines.append(
        "- **baselines**, each tuned to the CNN law's torque budget on C1: the lowest steady "
        "error is " + "; ".join(f"{who}'s {_and(where)}" for who, where in best.items()) + "."
    )
    mu = s["gamma_mu_sensitivity"]
    if len({r["verdict"] for r in mu["l2"]}) > 1:
        lines.append("- **gamma***: the L2 verdict depends on its ridge weight: "
                     + mu_verdicts(mu["l2"], mu["main_mu"]))  # fmt: skip
    lines.append(README_END)
    return "\n".join(lines)


_WHERE = {"C1": "on C1", "C1_visible": "under the visible disturbance",
          "C1_rest": "from rest", "MC": "over the plants"}  # fmt: skip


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
