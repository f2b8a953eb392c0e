"""The claim rules on synthetic inputs: every possible verdict of every claim, and conclusions
that change with the verdict.

For each rule, per-draw samples are built so that each test's paired quantity lies wholly on
the pass side of its threshold, wholly on the fail side, or symmetric about the threshold (the
interval then straddles it). No simulation runs here.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np
import pytest

from spacerobot.analysis.bootstrap import STATISTICS, Estimate
from spacerobot.reproduce import claims as cl
from spacerobot.reproduce.claims import RULES, Context, evaluate_claim
from spacerobot.reproduce.rules import (
    CONDITIONAL,
    DOES_NOT_HOLD,
    FAIL,
    HOLDS,
    INCONCLUSIVE,
    PASS,
    VERDICTS,
    Check,
    ClaimRule,
    Group,
    verdict_of,
)

N = 41
SPREAD = np.linspace(-1.0, 1.0, N)  # symmetric: the median is the centre


def _target(t: Check, outcome: str) -> np.ndarray:
    """Per-draw values of the check's quantity that give ``outcome``: their statistic lies
    well inside the pass or the fail side, or exactly on the threshold with a wide spread."""
    if isinstance(t.threshold, tuple):
        a, b = t.threshold
        w = b - a
        centre = {PASS: (a + b) / 2, FAIL: b + 2 * w, INCONCLUSIVE: b}[outcome]
        spread = (0.05 if outcome != INCONCLUSIVE else 0.5) * w * SPREAD
    else:
        th = float(t.threshold)
        d = max(abs(th), 1.0)
        sign = -1.0 if t.comparison == "less" else 1.0
        centre = {PASS: th + sign * 0.5 * d, FAIL: th - sign * 0.5 * d, INCONCLUSIVE: th}[outcome]
        spread = (0.05 if outcome != INCONCLUSIVE else 0.3) * d * SPREAD
    return centre + spread - float(STATISTICS[t.statistic](spread))


def _setting_values(t: Check, q: np.ndarray, ref: np.ndarray | None) -> np.ndarray:
    if t.quantity == "value":
        return q
    assert ref is not None
    return {"ratio": q * ref, "difference": q + ref, "relative_change": (q + 1) * ref}[t.quantity]


def synthetic(rule: ClaimRule, outcomes: Mapping[str, str]) -> dict[str, dict[str, np.ndarray]]:
    """Samples (setting -> metric -> values) giving each test the wanted outcome."""
    samples: dict[str, dict[str, np.ndarray]] = {}
    for t in rule.checks:
        ref = None
        if t.reference is not None:
            ref = samples.setdefault(t.reference, {}).setdefault(
                t.metric, 1.0 + 0.1 * np.abs(SPREAD)
            )
        col = samples.setdefault(t.setting, {})
        assert t.metric not in col, f"{rule.id}: {t.setting}.{t.metric} is set twice"
        col[t.metric] = _setting_values(t, _target(t, outcomes[t.id]), ref)
    return samples


def outcomes_for(rule: ClaimRule, verdict: str) -> dict[str, str]:
    """Check outcomes that give ``verdict``: all pass, all fail, all straddle, or the first
    condition passing and the others failing."""
    if verdict == CONDITIONAL:
        first = {t.id for t in rule.groups[0].checks}
        return {t.id: PASS if t.id in first else FAIL for t in rule.checks}
    each = {HOLDS: PASS, DOES_NOT_HOLD: FAIL, INCONCLUSIVE: INCONCLUSIVE}[verdict]
    return {t.id: each for t in rule.checks}


_SETTINGS = {x for r in RULES for t in r.checks for x in (t.setting, t.reference) if x}
CTX = Context(
    {s: f"{s} (synthetic)" for s in _SETTINGS} | {"k1_C2": "1", "k1_C5": "3", "k1_C1": "10", "k1_C3": "15",
     "tau_d_C1": "a = 0.01 N m", "tau_d_C1_visible": "a = 5 N m", "n_C6_long": "20",
     "ripple_band": "1 Hz"},
    "the synthetic draws",
)  # fmt: skip


def _nominal(rule: ClaimRule) -> dict[str, dict[str, np.ndarray]]:
    """One draw per setting, the same for every verdict (its first draw when all pass)."""
    full = synthetic(rule, outcomes_for(rule, HOLDS))
    return {s: {m: v[:1] for m, v in cols.items()} for s, cols in full.items()}


@pytest.mark.parametrize("rule", RULES, ids=[r.id for r in RULES])
def test_every_possible_verdict_and_its_conclusion(rule: ClaimRule) -> None:
    conclusions = {}
    for verdict in rule.possible_verdicts():
        wanted = outcomes_for(rule, verdict)
        claim = evaluate_claim(rule, synthetic(rule, wanted), CTX, _nominal(rule), n_resamples=999)
        assert claim.decision.checks == wanted, verdict
        assert claim.verdict == verdict
        assert claim.to_dict()["verdict"] == verdict
        conclusions[verdict] = set(claim.sentences)
    assert set(conclusions) == set(rule.possible_verdicts())
    # no sentence of one verdict's conclusion survives into another's
    for a in conclusions:
        for b in conclusions:
            if a != b:
                assert not conclusions[a] & conclusions[b], (rule.id, a, b)


@pytest.mark.parametrize("rule", RULES, ids=[r.id for r in RULES])
def test_summary_entry_has_the_acceptance_fields(rule: ClaimRule) -> None:
    claim = evaluate_claim(rule, synthetic(rule, outcomes_for(rule, HOLDS)), CTX, n_resamples=99)
    d = claim.to_dict()
    required = {"id", "text", "rule", "metric", "threshold", "verdict", "estimate", "ci95", "n"}
    assert required <= set(d)
    assert d["verdict"] in VERDICTS and d["n"] == N
    assert len(d["ci95"]) == 2 and d["ci95"][0] <= d["estimate"] <= d["ci95"][1]
    head = rule.check(rule.headline)
    assert d["metric"] == head.metric
    assert d["threshold"] == (
        list(head.threshold) if isinstance(head.threshold, tuple) else head.threshold
    )
    assert [p["id"] for p in d["parts"]] == [t.id for t in rule.checks]
    assert "{" not in d["rule"] and all("{" not in s for s in d["sentences"])


def test_a_changed_number_changes_the_sentence_not_the_verdict() -> None:
    rule = cl.CNN
    a = synthetic(rule, outcomes_for(rule, HOLDS))
    b = {s: {m: v * (1.2 if s == "C1_nocnn_rest" else 1.0) for m, v in c.items()}
         for s, c in a.items()}  # fmt: skip
    ca, cb = (evaluate_claim(rule, x, CTX, n_resamples=999) for x in (a, b))
    assert ca.verdict == cb.verdict == HOLDS
    assert ca.sentences[1] != cb.sentences[1]  # [0] is the verdict sentence


# ---- the pieces ---------------------------------------------------------------------------


def _est(lo: float, hi: float) -> Estimate:
    return Estimate((lo + hi) / 2, lo, hi, 10)


def test_outcome_boundaries() -> None:
    less = Check("x", "m", "S", "less", 1.0)
    assert less.outcome(_est(0.2, 0.9)) == PASS
    assert less.outcome(_est(0.5, 1.0)) == INCONCLUSIVE  # the threshold is the other side
    assert less.outcome(_est(1.0, 1.0)) == FAIL and less.outcome(_est(1.1, 2.0)) == FAIL
    more = Check("y", "m", "S", "greater", 0.0, quantity="difference", reference="R")
    assert more.outcome(_est(0.0, 0.0)) == FAIL and more.outcome(_est(0.1, 1.0)) == PASS
    assert more.outcome(_est(-1.0, 1.0)) == INCONCLUSIVE
    band = Check("z", "m", "S", "within", (-0.2, 0.2), quantity="ratio", reference="R")
    assert band.outcome(_est(-0.2, 0.2)) == PASS and band.outcome(_est(0.1, 0.3)) == INCONCLUSIVE
    assert band.outcome(_est(0.21, 0.5)) == FAIL and band.outcome(_est(-0.5, -0.3)) == FAIL
    assert less.outcome(Estimate(math.nan, math.nan, math.nan, 0)) == INCONCLUSIVE


def test_verdict_table() -> None:
    assert verdict_of([PASS]) == HOLDS and verdict_of([FAIL]) == DOES_NOT_HOLD
    assert verdict_of([INCONCLUSIVE]) == INCONCLUSIVE
    assert verdict_of([PASS, FAIL]) == CONDITIONAL
    assert verdict_of([PASS, FAIL, INCONCLUSIVE]) == CONDITIONAL
    assert verdict_of([PASS, INCONCLUSIVE]) == INCONCLUSIVE
    assert verdict_of([FAIL, INCONCLUSIVE]) == DOES_NOT_HOLD
    with pytest.raises(ValueError):
        verdict_of([])


def test_group_is_the_conjunction_of_its_tests() -> None:
    g = Group("g", "c", (Check("a", "m", "S", "less", 1.0), Check("b", "n", "S", "less", 1.0)))
    assert g.outcome({"a": PASS, "b": PASS}) == PASS
    assert g.outcome({"a": PASS, "b": INCONCLUSIVE}) == INCONCLUSIVE
    assert g.outcome({"a": FAIL, "b": INCONCLUSIVE}) == FAIL


def test_rules_are_validated() -> None:
    with pytest.raises(ValueError, match="comparison"):
        Check("a", "m", "S", "equal", 1.0)
    with pytest.raises(ValueError, match="threshold"):
        Check("a", "m", "S", "within", 1.0)
    with pytest.raises(ValueError, match="reference"):
        Check("a", "m", "S", "less", 1.0, quantity="ratio")
    t = Check("a", "m", "S", "less", 1.0)
    with pytest.raises(ValueError, match="unique"):
        ClaimRule("c", "text", (Group("g", "", (t, t)),), "a")
    with pytest.raises(ValueError, match="headline"):
        ClaimRule("c", "text", (Group("g", "", (t,)),), "b")


def test_thresholds_are_the_stated_constants() -> None:
    """The numbers in the rules are the module constants the report names."""
    assert cl.TRACKING.check("small_error").threshold == cl.TRACKING_RMS_MAX == 3e-3
    assert cl.TRACKING.check("minor_overshoot").threshold == cl.OVERSHOOT_REL_MAX
    assert cl.CNN.check("factor").threshold == cl.CNN_FACTOR_MIN
    assert cl.WEIGHTS.check("growth").statistic == "p90"
    assert cl.K2.check("t10_rest").threshold == (-cl.RATE_CHANGE_MAX, cl.RATE_CHANGE_MAX)
    assert cl.L2.check("k2_z1").metric == "gamma_star_ls_z1"
    assert cl.OVERSHOOTS.check("count_visible").reference == "C6"
    assert len(RULES) == len({r.id for r in RULES}) == 9


def test_templates_are_filled_from_the_context() -> None:
    ctx = dataclasses.replace(CTX, values={**CTX.values, "k1_C2": "2.5"})
    claim = evaluate_claim(cl.K1, synthetic(cl.K1, outcomes_for(cl.K1, HOLDS)), ctx, n_resamples=99)
    d = claim.to_dict()
    assert d["groups"][0]["condition"] == "from k1 = 2.5 to 3"
    assert claim.sentences[1].startswith("Step k1 = 2.5 -> 3 passes")


# ---- stability, flip points, too few runs ---------------------------------------------------


def test_an_unstable_part_is_decided_inconclusive() -> None:
    """A threshold just inside the recorded seed's interval end: the recorded seed passes,
    another of the 10 seeds does not, so the part is unstable and decided inconclusive."""
    from spacerobot.analysis.bootstrap import bootstrap_estimate
    from spacerobot.reproduce.rules import seeds_of

    x = np.random.default_rng(4).normal(1.0, 0.3, 40)
    lows = [bootstrap_estimate(x, statistic="mean", n_resamples=2000, seed=k).low
            for k in seeds_of("c.m", 10)]  # fmt: skip
    if lows[0] > min(lows):  # claimed "greater": pass at the recorded seed, not at another
        th, comparison = (lows[0] + min(lows)) / 2, "greater"
    else:  # the recorded interval starts lowest: the mirror case on its upper end
        his = [bootstrap_estimate(x, statistic="mean", n_resamples=2000, seed=k).high
               for k in seeds_of("c.m", 10)]  # fmt: skip
        assert his[0] < max(his)
        th, comparison = (his[0] + max(his)) / 2, "less"
    rule = ClaimRule("c", "text", (Group("g", "", (Check("m", "v", "S", comparison, th,
                     statistic="mean", name="the part"),)),), "m")  # fmt: skip
    samples = {"S": {"v": x}}
    claim = evaluate_claim(rule, samples, CTX, n_resamples=2000, n_seeds=10)
    d = claim.to_dict()
    part = d["parts"][0]
    assert part["stable"] is False and part["outcome"] == INCONCLUSIVE
    assert part["outcome_recorded_seed"] == PASS and d["unstable"] == ["m"]
    assert len(set(part["seed_outcomes"])) > 1
    assert d["verdict"] == INCONCLUSIVE  # the recorded seed alone would say 'holds'
    assert "unstable, so decided as inconclusive" in d["conclusion"]
    # with one seed there is nothing to disagree: the recorded outcome stands
    assert evaluate_claim(rule, samples, CTX, n_resamples=2000, n_seeds=1).verdict == HOLDS


def test_stable_parts_keep_their_outcome() -> None:
    rule = cl.TRACKING
    claim = evaluate_claim(rule, synthetic(rule, outcomes_for(rule, HOLDS)), CTX,
                           n_resamples=999, n_seeds=10)  # fmt: skip
    d = claim.to_dict()
    assert all(p["stable"] and len(p["seed_outcomes"]) == 10 for p in d["parts"])
    assert d["verdict"] == HOLDS and d["unstable"] == []


def _flip_claim(lo: float, hi: float) -> dict:  # type: ignore[type-arg]
    """The tracking claim with given intervals for its overshoot part (others pass)."""
    from spacerobot.reproduce.claims import Claim

    rule = cl.TRACKING
    est = {t.id: Estimate(0.5 * t.threshold, 0.4 * t.threshold, 0.6 * t.threshold, 30)  # type: ignore[operator]
           for t in rule.checks}  # fmt: skip
    est["minor_overshoot"] = Estimate((lo + hi) / 2, lo, hi, 30)
    d = rule.decide(est)
    return Claim(rule, d, est, None, None, (), CTX).to_dict()


def test_flip_points_and_the_verdict_there() -> None:
    """The issue's case: overshoot 26.3 % [25.4, 27.1] against < 20 %: raising the threshold
    past 25.4 % makes the claim inconclusive, past 27.1 % makes it hold."""
    d = _flip_claim(0.254, 0.271)
    assert d["verdict"] == DOES_NOT_HOLD
    part = next(p for p in d["parts"] if p["id"] == "minor_overshoot")
    assert part["flip_threshold"] == part["flips"][0]
    (a, b) = part["flips"]
    assert (a["threshold"], a["direction"], a["outcome"], a["claim_verdict"]) == (
        0.254, "raise", INCONCLUSIVE, INCONCLUSIVE)  # fmt: skip
    assert (b["threshold"], b["direction"], b["outcome"], b["claim_verdict"]) == (
        0.271, "raise", PASS, HOLDS)  # fmt: skip
    assert d["verdict_at_flip"]["minor_overshoot"] == INCONCLUSIVE
    # each flip is where the outcome really changes: just short of it, it does not
    t = cl.TRACKING.check("minor_overshoot")
    e = Estimate(0.26, 0.254, 0.271, 30)
    for f, before in ((a, FAIL), (b, INCONCLUSIVE)):
        x = f["threshold"]
        assert dataclasses.replace(t, threshold=x).outcome(e) == before
        assert (
            dataclasses.replace(t, threshold=float(np.nextafter(x, 1.0))).outcome(e) == f["outcome"]
        )
    # a passing part flips when the threshold is lowered past its upper end
    small = next(p for p in d["parts"] if p["id"] == "small_error")
    assert (
        small["flips"][0]["direction"] == "lower" and small["flips"][0]["outcome"] == INCONCLUSIVE
    )
    assert small["flips"][0]["threshold"] == pytest.approx(0.6 * cl.TRACKING_RMS_MAX)


def test_flip_points_of_a_band_and_without_data() -> None:
    from spacerobot.reproduce.rules import flips

    band = Check("z", "m", "S", "within", (-0.2, 0.2), quantity="ratio", reference="R")
    fl = flips(band, Estimate(-0.5, -0.756, -0.287, 30))  # fails below the band
    assert fl[0].edge == "low" and fl[0].threshold == -0.287 and fl[0].outcome == INCONCLUSIVE
    assert fl[1].edge == "low" and fl[1].threshold == -0.756 and fl[1].outcome == PASS
    assert flips(band, Estimate(math.nan, math.nan, math.nan, 0)) == []


def test_too_few_runs_are_not_decided() -> None:
    rule = cl.ASYMPTOTIC
    full = synthetic(rule, outcomes_for(rule, HOLDS))
    assert evaluate_claim(rule, full, CTX, n_resamples=999).to_dict()["decided"] is True  # N = 41
    few = {s: {m: v[:6] for m, v in c.items()} for s, c in full.items()}
    d = evaluate_claim(rule, few, CTX, n_resamples=999).to_dict()
    assert d["decided"] is False and d["verdict"] == INCONCLUSIVE
    assert "6 runs, the rule needs at least 30" in d["not_decided"]
    part = next(p for p in d["parts"] if p["id"] == "decay_uncertain")
    assert part["too_few_runs"] is True and part["outcome_recorded_seed"] == PASS
    none = {s: {m: v[:0] if s == "C6_long" else v for m, v in c.items()} for s, c in full.items()}
    assert "not decided: no run" in " ".join(evaluate_claim(rule, none, CTX).sentences)
