"""The conclusions of the claims, sentence by sentence, written from the numbers and the
outcomes (:mod:`spacerobot.reproduce.claims` decides; this module words it): which parts pass,
fail or straddle their thresholds, the estimates with their 95 % intervals in display units,
and the paper's nominal plant beside the population. Values such as gains and frequencies come
from the scenarios through the :class:`Context`, never from literals.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

from spacerobot.analysis.bootstrap import Estimate
from spacerobot.reproduce.rules import (
    CONDITIONAL,
    FAIL,
    HOLDS,
    INCONCLUSIVE,
    PASS,
    Check,
    ClaimRule,
    Decision,
    fmt_quantity,
)

__all__ = ["Context", "conclusion"]


@dataclasses.dataclass(frozen=True)
class Context:
    """What the conclusions read from the scenarios and the population.

    Attributes
    ----------
    values : mapping of str to str
        Template fields of the conditions and names: a label per setting id (``"C4"`` ->
        ``"C4 (k1 = 10, k2 = 50)"``), ``k1_<id>``, ``tau_d_<id>``, ``n_<id>`` (draws),
        ``ripple_band`` ...
    population : str
        A short name of the population for the verdict sentences ("the 100 random plants").
    description : str
        What the population is ("100 random plants (every mass and inertia x U(0.7, 1.3) ...),
        10-s runs"), for ``summary.json``.
    """

    values: Mapping[str, str]
    population: str = "the Monte Carlo population"
    description: str = ""

    def fill(self, text: str) -> str:
        """A template with its fields from ``values`` (unknown fields stay as written)."""
        return text.format_map(_Keep(self.values))


class _Keep(dict[str, str]):
    def __missing__(self, key: str) -> str:
        return "{" + key + "}"


def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _display(t: Check, e: Estimate) -> str:
    """The estimate and its interval in display units: "1.41 mm [1.36, 1.52]" (the value
    alone where the interval rounds to it)."""
    lo, hi, v = (f"{t.scale * x:.3g}" for x in (e.low, e.high, e.value))
    if e.n <= 1 or lo == hi == v:
        return fmt_quantity(t, e.value)
    return f"{fmt_quantity(t, e.value)} [{lo}, {hi}]"


_STAT = {"median": "the median", "p90": "the 90 % quantile", "mean": "the mean"}
_SIDE = {"less": ("below", "at or above"), "greater": ("above", "at or below"),
         "within": ("inside", "outside")}  # fmt: skip


def _what(t: Check, ctx: Context) -> str:
    desc, s = ctx.fill(t.description), ctx.fill("{" + t.setting + "}")
    r = "" if t.reference is None else ctx.fill("{" + t.reference + "}")
    return {
        "value": f"the {desc} of {s}",
        "ratio": f"the ratio of the {desc}, {s} over {r}",
        "difference": f"the difference in the {desc}, {s} minus {r}",
        "relative_change": f"the relative change of the {desc} from {r} to {s}",
    }[t.quantity]


_OUTCOME_WORD = {PASS: "passes", FAIL: "fails", INCONCLUSIVE: "is inconclusive"}


def _where(t: Check, outcome: str) -> str:
    yes, no = _SIDE[t.comparison]
    th = t.threshold_text()
    if outcome == PASS:
        return f"the whole interval lies {yes} {th}"
    if outcome == FAIL:
        return f"the whole interval lies {no} {th}"
    return f"the interval straddles {th}"


def _check_sentence(
    t: Check,
    e: Estimate,
    outcome: str,
    verdict: str,
    ctx: Context,
    seeds: Sequence[str] | None = None,
) -> str:
    """One part: its outcome and the claim's verdict, the estimate, interval and threshold;
    for a part unstable over the bootstrap seeds, what the seeds gave."""
    head = (
        f"{_cap(ctx.fill(t.name))} {_OUTCOME_WORD[outcome]} (verdict: {verdict}): "
        f"{_STAT[t.statistic]} of {_what(t, ctx)}"
    )
    if e.n == 0 and t.min_n:
        return f"{head} is not decided: no run, the rule needs at least {t.min_n}."
    if e.n == 0:
        return f"{head} has no value (every run failed or never reached it)."
    dropped = f", {e.n_dropped} left out" if e.n_dropped else ""
    ci = (
        f"(one run{dropped})"
        if e.n == 1
        else f"(95 % CI {fmt_quantity(t, e.low)} to {fmt_quantity(t, e.high)}, n = {e.n}{dropped})"
    )
    where = _where(t, outcome)
    if e.n < t.min_n:
        where = f"not decided: {e.n} runs, the rule needs at least {t.min_n}"
    elif seeds is not None and len(set(seeds)) > 1:
        counts = ", ".join(f"{o} at {seeds.count(o)}" for o in dict.fromkeys(seeds))
        where = (
            f"at the recorded bootstrap seed it would {_OUTCOME_VERB[t.outcome(e)]} "
            f"({_where(t, t.outcome(e))}), but over {len(seeds)} seeds it gives {counts}: "
            "unstable, so decided as inconclusive"
        )
    return f"{head} is {fmt_quantity(t, e.value)} {ci}; {where}."


_OUTCOME_VERB = {PASS: "pass", FAIL: "fail", INCONCLUSIVE: "be inconclusive"}


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


def _join(items: Sequence[str]) -> str:
    """ "a", "a and b", "a; b and c" (conditions may contain commas)."""
    return items[0] if len(items) == 1 else "; ".join(items[:-1]) + " and " + items[-1]


def _names(rule: ClaimRule, d: Decision, outcome: str, ctx: Context) -> list[str]:
    """The conditions with this outcome (several groups), else the checks with it."""
    if len(rule.groups) > 1:
        return [ctx.fill(g.condition) for g in rule.groups if d.groups[g.id] == outcome]
    return [ctx.fill(t.name) for t in rule.checks if d.checks[t.id] == outcome]


def _verdict_sentence(rule: ClaimRule, d: Decision, ctx: Context) -> str:
    passed, failed = _names(rule, d, PASS, ctx), _names(rule, d, FAIL, ctx)
    undecided = _names(rule, d, INCONCLUSIVE, ctx)
    if d.verdict == HOLDS:
        what = "every condition" if len(rule.groups) > 1 else "every part"
        return f"Over {ctx.population}, {what} passes: the claim holds."
    if d.verdict == CONDITIONAL:
        rest = f" (undecided: {_join(undecided)})" if undecided else ""
        return (
            f"Over {ctx.population}, the claim holds {_join(passed)}, but not "
            f"{_join(failed)}{rest}: it holds only under a condition."
        )
    if d.verdict == INCONCLUSIVE:
        verb = "straddles its threshold" if len(undecided) == 1 else "straddle their thresholds"
        return (
            f"Over {ctx.population}, nothing fails but {_join(undecided)} {verb}: the claim is "
            "inconclusive at this sample size."
        )
    verb = "fails" if len(failed) == 1 else "fail"
    if len(rule.groups) == 1:
        though = ""
        if passed:
            though = f", although {_join(passed)} {'passes' if len(passed) == 1 else 'pass'}"
        return f"Over {ctx.population}, {_join(failed)} {verb}{though}: the claim does not hold."
    rest = f" (undecided: {_join(undecided)})" if undecided else ""
    good = [ctx.fill(t.name) for t in rule.checks if d.checks[t.id] == PASS]
    some = ""
    if good:
        some = f"; {'the part that passes is' if len(good) == 1 else 'the parts that pass are'} "
        some += _join(good)
    return (
        f"Over {ctx.population}, the claim fails {_join(failed)}{rest} and holds under no "
        f"condition{some}: it does not hold."
    )


def _nominal_sentence(claim_rule: ClaimRule, d: Decision, nom: Mapping[str, Estimate],
                      nd: Decision, ctx: Context) -> str:  # fmt: skip
    items = ", ".join(
        f"{ctx.fill(t.name)} {fmt_quantity(t, nom[t.id].value)} ({nd.checks[t.id]})"
        for t in claim_rule.checks
    )
    same = (
        "the same verdict as the population"
        if nd.verdict == d.verdict
        else f"against '{d.verdict}' over the population"
    )
    return (
        f"On the paper's nominal plant (one run per setting, not used for the verdict): {items}; "
        f"the rule would give '{nd.verdict}' there, {same}."
    )


def conclusion(
    rule: ClaimRule,
    d: Decision,
    estimates: Mapping[str, Estimate],
    ctx: Context,
    nominal: Mapping[str, Estimate] | None = None,
    nominal_decision: Decision | None = None,
    *,
    seed_outcomes: Mapping[str, Sequence[str]] | None = None,
) -> tuple[str, ...]:
    """The conclusion of a claim, every sentence written from the numbers and the outcomes.

    Parameters
    ----------
    rule : ClaimRule
    d : Decision
        The population's decision.
    estimates : mapping of test id to Estimate
    ctx : Context
    nominal, nominal_decision : optional
        The nominal plant's estimates and decision.
    seed_outcomes : mapping of test id to outcomes, optional
        Each test's outcome per bootstrap seed (an unstable test's sentence says so).

    Returns
    -------
    tuple of str
        The verdict sentence, one sentence per check (each naming its outcome and the
        verdict) and, with the nominal plant, its sentence: no sentence is the same under
        another verdict.
    """
    out = [_verdict_sentence(rule, d, ctx)]
    seeds = seed_outcomes or {}
    out += [
        _check_sentence(t, estimates[t.id], d.checks[t.id], d.verdict, ctx, seeds.get(t.id))
        for t in rule.checks
    ]
    if nominal is not None and nominal_decision is not None:
        out.append(_nominal_sentence(rule, d, nominal, nominal_decision, ctx))
    return tuple(out)
