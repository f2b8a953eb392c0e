"""The paper's claims (design notes section 6), each with a rule fixed before the data, and their verdicts.

Every claim is a :class:`~spacerobot.reproduce.rules.ClaimRule` defined below, with its
thresholds as module constants: the metric, the settings compared draw by draw over the Monte
Carlo population (random plants, every mass and inertia x U(1 - delta, 1 + delta), the same
plant j in every setting), the statistic (the median unless stated), the comparison and the
threshold. :func:`evaluate_claims` estimates each test with a seeded 95 % bootstrap interval,
decides it (``rules.Check.outcome``), and writes the conclusion from the numbers and the
outcomes; the paper's nominal plant (one run per setting) is decided by the same rule and shown
beside it, without deciding anything.

Settings (the case ids of :mod:`spacerobot.reproduce.cases`, on the Monte Carlo plants)
-------------------------------------------------------------------------------------
C1, C2, C3, C4, C5 : the paper's gain cases with its tau_d; C6: C1 without tau_d; C1_visible:
C1 with the visible disturbance; C1_rest, C4_rest: from rest; C1_nocnn_rest: C1 from rest
without the networks; C6_long: C6 over the long horizon (a subset of the plants); C6_ideal:
p_true = p_nom (one run: there is no population without model uncertainty).

Verdicts are exactly ``"holds"``, ``"holds only under a condition"``, ``"does not hold"`` and
``"inconclusive"`` (the interval straddles the threshold).

References
----------
Zhang et al. (2015), section 4 and Theorem 4; design notes (``docs/design.md``) sections 5.2, 5.3 and 6.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

from spacerobot.analysis.bootstrap import Estimate
from spacerobot.reproduce.conclusions import Context, _display, _num, conclusion
from spacerobot.reproduce.rules import (
    CONDITIONAL,
    DOES_NOT_HOLD,
    HOLDS,
    INCONCLUSIVE,
    N_RESAMPLES,
    N_SEEDS,
    VERDICTS,
    Check,
    ClaimRule,
    Decision,
    Group,
    Samples,
    flips,
    fmt_quantity,
    verdict_of,
)

__all__ = [
    "CONDITIONAL",
    "DOES_NOT_HOLD",
    "HOLDS",
    "INCONCLUSIVE",
    "RULES",
    "VERDICTS",
    "Claim",
    "Context",
    "evaluate_claims",
]

# ---- thresholds, fixed before the Monte Carlo was first run ------------------------------

#: tracking: the median rms |z1| on [5, 10] s below this (m).
TRACKING_RMS_MAX = 3e-3
#: tracking, "minor overshoot": the peak of |z1| after the transient below this share of
#: |z1(0)| (twice the 10 % band that defines "converged"; a second-order response with
#: damping ratio 0.46 overshoots by 20 %).
OVERSHOOT_REL_MAX = 0.2
#: tracking, "converges": settled into the 5 mm band before the steady window starts (s).
SETTLING_MAX = 5.0
#: networks: the error without them at least this factor of the error with them.
CNN_FACTOR_MIN = 2.0
#: weights: the 90 % quantile of the growth ratio (second-half max / first-half max) below this.
WEIGHT_GROWTH_MAX = 1.5
#: k1: each step up in k1 shortens the settling time by at least 10 % (ratio below this).
K1_RATIO_MAX = 0.9
#: k2: "no material change" of a response time is a relative change inside +-20 %.
RATE_CHANGE_MAX = 0.2
#: L2: a larger gain lowers gamma* by at least 10 % (ratio below this).
GAMMA_RATIO_MAX = 0.9
#: overshoots: the disturbance raises the peak after the transient by more than 10 % ...
PEAK_RATIO_MIN = 1.1
#: ... and the number of overshoots (local maxima of |z1| above OVERSHOOT_LEVEL |z1(0)|).
COUNT_INCREASE_MIN = 0.0
#: The level of a counted overshoot, as a share of |z1(0)| (the band that defines "converged").
OVERSHOOT_LEVEL = 0.1
#: asymptotic: rms |z1| over the last 10 s at most half that over [5, 10] s.
DECAY_RATIO_MAX = 0.5
#: asymptotic: the fewest long runs (plants) the uncertain-model part is decided on.
MIN_LONG_RUNS = 30
#: vibration: without tau_d less than half of the ripple with it remains.
RIPPLE_SHARE_MAX = 0.5

_SETTLE = "settling time into the 5 mm band (never settled: the horizon)"
_RMS = "rms |z1| on [5, 10] s"


def _group(gid: str, condition: str, *checks: Check) -> Group:
    return Group(gid, condition, checks)


TRACKING = ClaimRule(
    "tracking",
    "The end-effector converges from its initial offset onto the desired circle and tracks it "
    "with a small error and minor overshoot (Figs 1-2).",
    (
        _group(
            "C1",
            "{C1}",
            Check("small_error", "rms_z1_5_10", "C1", "less", TRACKING_RMS_MAX,
                 name="small error", description=_RMS, unit="mm", scale=1e3),
            Check("minor_overshoot", "overshoot_rel", "C1", "less", OVERSHOOT_REL_MAX,
                 name="minor overshoot",
                 description="peak |z1| after the transient (from the first time |z1| is "
                 f"{100 * OVERSHOOT_LEVEL:g} % of |z1(0)|) as a share of |z1(0)|",
                 unit="%", scale=100.0),
            Check("converges", "settling_time_5mm", "C1", "less", SETTLING_MAX,
                 name="convergence", description=_SETTLE, unit="s"),
        ),
    ),
    headline="small_error",
    short="the end-effector tracks with a small error and minor overshoot",
)  # fmt: skip

CNN = ClaimRule(
    "cnn_compensation",
    "The Chebyshev neural networks approximate and compensate the uncertain kinematics and "
    "dynamics.",
    (
        _group(
            "rest",
            "{C1_nocnn_rest} against {C1_rest}",
            Check("factor", "rms_z1_5_10", "C1_nocnn_rest", "greater", CNN_FACTOR_MIN,
                 quantity="ratio", reference="C1_rest", name="error factor without the networks",
                 description=_RMS),
        ),
    ),
    headline="factor",
    short="the networks compensate the uncertainty",
)  # fmt: skip

WEIGHTS = ClaimRule(
    "bounded_weights",
    "The adaptive weight estimates W_e1, W_e2 stay bounded: they rise during the transient and "
    "then stay nearly constant (Figs 4 and 12).",
    (
        _group(
            "C1",
            "{C1}",
            Check("growth", "weight_growth", "C1", "less", WEIGHT_GROWTH_MAX, statistic="p90",
                 name="levelling off",
                 description="growth of the weight norms, max ||W_i||_F over the second half of "
                 "the run / over the first half (the larger of the two networks)"),
        ),
    ),
    headline="growth",
    short="the weights stay bounded and level off",
)  # fmt: skip


def _k1_group(lo: str, hi: str) -> Group:
    return _group(
        f"{lo}_{hi}",
        f"from k1 = {{k1_{lo}}} to {{k1_{hi}}}",
        Check(f"faster_{lo}_{hi}", "settling_time_5mm", hi, "less", K1_RATIO_MAX,
             quantity="ratio", reference=lo, name=f"step k1 = {{k1_{lo}}} -> {{k1_{hi}}}",
             description=_SETTLE),
    )  # fmt: skip


K1 = ClaimRule(
    "k1_faster",
    "A larger k1 gives faster convergence of the tracking error (Figs 5-8).",
    (_k1_group("C2", "C5"), _k1_group("C5", "C1"), _k1_group("C1", "C3")),
    headline="faster_C2_C5",
    short="a larger k1 converges faster",
)


def _k2_group(gid: str, lo: str, hi: str, start: str) -> Group:
    band = (-RATE_CHANGE_MAX, RATE_CHANGE_MAX)
    return _group(
        gid,
        f"{start} ({{{hi}}} against {{{lo}}})",
        Check(f"t10_{gid}", "convergence_time_10pct", hi, "within", band,
             quantity="relative_change", reference=lo, name=f"time to 10 % of |z1(0)| {start}",
             description="time to 10 % of |z1(0)|", unit="%", scale=100.0),
        Check(f"t1e_{gid}", "time_to_1e", hi, "within", band, quantity="relative_change",
             reference=lo, name=f"time to |z1(0)|/e {start}",
             description="time to |z1(0)|/e", unit="%", scale=100.0),
    )  # fmt: skip


K2 = ClaimRule(
    "k2_rate",
    "At fixed k1, a larger k2 does not materially change the response rate (Fig 7/8 text).",
    (
        _k2_group("matched", "C1", "C4", "from the matched start"),
        _k2_group("rest", "C1_rest", "C4_rest", "from rest"),
    ),
    headline="t10_matched",
    short="a larger k2 does not change the response rate",
)


def _l2_group(gid: str, metric: str, output: str) -> Group:
    return _group(
        gid,
        f"for y = {output}",
        Check(f"k2_{gid}", metric, "C4", "less", GAMMA_RATIO_MAX, quantity="ratio",
             reference="C1", name=f"larger k2 for y = {output}",
             description=f"gamma*_LS with y = {output} over the run"),
        Check(f"k1_{gid}", metric, "C3", "less", GAMMA_RATIO_MAX, quantity="ratio",
             reference="C1", name=f"larger k1 for y = {output}",
             description=f"gamma*_LS with y = {output} over the run"),
    )  # fmt: skip


L2 = ClaimRule(
    "l2_attenuation",
    "Any small level of L2-gain attenuation gamma can be achieved by choosing the gains "
    "(Theorem 4); a larger k2 attenuates better.",
    (_l2_group("z1z2", "gamma_star_ls", "[z1; z2]"), _l2_group("z1", "gamma_star_ls_z1", "z1")),
    headline="k2_z1z2",
    short="the gains set the L2 attenuation, a larger k2 attenuating better",
)


def _overshoot_group(gid: str, disturbed: str, condition: str) -> Group:
    which = {"paper": "the paper's", "visible": "the visible"}[gid]
    return _group(
        gid,
        condition,
        Check(f"peak_{gid}", "overshoot", disturbed, "greater", PEAK_RATIO_MIN, quantity="ratio",
             reference="C6", name=f"larger peak with {which} tau_d",
             description="peak |z1| after the transient"),
        Check(f"count_{gid}", "n_overshoots", disturbed, "greater", COUNT_INCREASE_MIN,
             quantity="difference", reference="C6", name=f"more overshoots with {which} tau_d",
             description=f"number of overshoots (local maxima of |z1| above "
             f"{100 * OVERSHOOT_LEVEL:g} % of |z1(0)| after the transient)"),
    )  # fmt: skip


OVERSHOOTS = ClaimRule(
    "fewer_overshoots_without_disturbance",
    "Without the external disturbance the response shows fewer overshoots (Figs 9-10 vs Figs 1-2).",
    (
        _overshoot_group("paper", "C1", "with the paper's tau_d ({tau_d_C1}) against {C6}"),
        _overshoot_group(
            "visible", "C1_visible", "with the visible tau_d ({tau_d_C1_visible}) against {C6}"
        ),
    ),
    headline="peak_paper",
    short="fewer overshoots without the disturbance",
)

ASYMPTOTIC = ClaimRule(
    "asymptotic_without_disturbance",
    "Without the external disturbance the tracking error converges asymptotically to zero "
    "(Theorem 4, Figs 9-12).",
    (
        _group(
            "uncertain",
            "with model uncertainty ({C6_long}, {n_C6_long} plants)",
            Check("decay_uncertain", "decay_ratio", "C6_long", "less", DECAY_RATIO_MAX,
                 name="decay with model uncertainty",
                 description="rms |z1| over the last 10 s / rms |z1| on [5, 10] s",
                 min_n=MIN_LONG_RUNS),
        ),
        _group(
            "ideal",
            "with p_true = p_nom ({C6_ideal}; one run, no population)",
            Check("decay_ideal", "decay_ratio", "C6_ideal", "less", DECAY_RATIO_MAX,
                 name="decay with p_true = p_nom",
                 description="rms |z1| over the last 10 s / rms |z1| on [5, 10] s"),
        ),
    ),
    headline="decay_uncertain",
    short="asymptotic convergence without the disturbance",
)  # fmt: skip

VIBRATION = ClaimRule(
    "vibration_from_disturbance",
    "The high-frequency vibration of the velocity error is induced by the external "
    "disturbances (Fig 3 text).",
    (
        _group(
            "paper",
            "{C6} against {C1}",
            Check("share", "ripple_z1dot_rms", "C6", "less", RIPPLE_SHARE_MAX, quantity="ratio",
                 reference="C1", name="ripple left without tau_d",
                 description="rms of the velocity error above {ripple_band} after 5 s"),
        ),
    ),
    headline="share",
    short="the velocity ripple comes from the disturbance",
)  # fmt: skip

#: Every claim's rule, in report order.
RULES = (TRACKING, CNN, WEIGHTS, K1, K2, L2, OVERSHOOTS, ASYMPTOTIC, VIBRATION)


# ---- evaluation ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Claim:
    """A claim with its rule, estimates, outcomes, the nominal plant's numbers and conclusion.

    Attributes
    ----------
    rule : ClaimRule
    decision : Decision
        Over the population.
    estimates : dict of test id to Estimate
    nominal : dict of test id to Estimate, or None
        The same quantities on the paper's nominal plant (n = 1 each).
    nominal_decision : Decision or None
    sentences : tuple of str
        The conclusion, sentence by sentence.
    context : Context
    seed_outcomes : dict of test id to list of str
        Each test's outcome at each bootstrap seed (the recorded one first); empty when not
        computed (then every test counts as stable).
    """

    rule: ClaimRule
    decision: Decision
    estimates: dict[str, Estimate]
    nominal: dict[str, Estimate] | None
    nominal_decision: Decision | None
    sentences: tuple[str, ...]
    context: Context
    seed_outcomes: dict[str, list[str]] = dataclasses.field(default_factory=dict)

    @property
    def id(self) -> str:
        """The claim id."""
        return self.rule.id

    @property
    def verdict(self) -> str:
        """One of ``VERDICTS``."""
        return self.decision.verdict

    def to_dict(self) -> dict[str, Any]:
        """The entry of ``summary.json``'s ``claims`` list (see :func:`evaluate_claims`)."""
        head = self.rule.check(self.rule.headline)
        est = self.estimates[head.id]
        th = list(head.threshold) if isinstance(head.threshold, tuple) else head.threshold
        return {
            "id": self.rule.id,
            "text": self.rule.text,
            "short": self.rule.short,
            "rule": self.context.fill(self.rule.rule_text()),
            "metric": head.metric,
            "threshold": th,
            "comparison": head.comparison,
            "quantity": head.quantity,
            "statistic": head.statistic,
            "verdict": self.verdict,
            "estimate": _num(est.value),
            "ci95": [_num(est.low), _num(est.high)],
            "n": est.n,
            "display": _display(head, est),
            "headline": head.id,
            "population": self.context.description or self.context.population,
            "groups": [
                {"id": g.id, "condition": self.context.fill(g.condition),
                 "label": self.context.fill(g.label), "outcome": self.decision.groups[g.id]}
                for g in self.rule.groups
            ],
            "parts": [self._part(g, t) for g in self.rule.groups for t in g.checks],
            "nominal_verdict": None if self.nominal_decision is None else self.nominal_decision.verdict,
            "unstable": sorted(self.decision.unstable),
            "decided": not self.decision.too_few,
            "not_decided": self._not_decided(),
            "verdict_at_flip": {t.id: self._flip_verdicts(t)[0] for t in self.rule.checks},
            "conclusion": " ".join(self.sentences),
            "sentences": list(self.sentences),
        }  # fmt: skip

    def _not_decided(self) -> str | None:
        """Why the claim is not decided (a part with too few runs), or None."""
        few = [t for t in self.rule.checks if t.id in self.decision.too_few]
        if not few:
            return None
        return "; ".join(
            f"{self.context.fill(t.name)} has {self.estimates[t.id].n} runs, the rule needs at "
            f"least {t.min_n}"
            for t in few
        )

    def _flip_verdicts(self, t: Check) -> list[str | None]:
        """The claim's verdict at each of the test's flip points (the others as decided)."""
        return [
            self.rule.verdict_with(self.decision.checks | {t.id: f.outcome})
            for f in flips(t, self.estimates[t.id])
        ] or [None]

    def _flips(self, t: Check) -> list[dict[str, Any]]:
        fl = flips(t, self.estimates[t.id])
        verdicts = self._flip_verdicts(t)
        return [
            f.to_dict() | {"display": fmt_quantity(t, f.threshold), "claim_verdict": v}
            for f, v in zip(fl, verdicts, strict=False)
        ]

    def _part(self, g: Group, t: Check) -> dict[str, Any]:
        e = self.estimates[t.id]
        out = t.to_dict() | {
            "name": self.context.fill(t.name),
            "group": g.id,
            "estimate": _num(e.value),
            "ci95": [_num(e.low), _num(e.high)],
            "n": e.n,
            "n_dropped": e.n_dropped,
            "outcome": self.decision.checks[t.id],
            "outcome_recorded_seed": t.outcome(e),
            "stable": t.id not in self.decision.unstable,
            "too_few_runs": t.id in self.decision.too_few,
            "seed_outcomes": self.seed_outcomes.get(t.id, [t.outcome(e)]),
            "flip_threshold": next(iter(self._flips(t)), None),
            "flips": self._flips(t),
            "display": _display(t, e),
            "nominal": None,
        }
        if self.nominal is not None and self.nominal_decision is not None:
            out["nominal"] = {
                "estimate": _num(self.nominal[t.id].value),
                "outcome": self.nominal_decision.checks[t.id],
                "display": fmt_quantity(t, self.nominal[t.id].value),
            }
        return out


def evaluate_claim(
    rule: ClaimRule,
    samples: Samples,
    ctx: Context,
    nominal_samples: Samples | None = None,
    *,
    n_resamples: int = N_RESAMPLES,
    n_seeds: int = N_SEEDS,
) -> Claim:
    """Estimate, decide and conclude one claim.

    Parameters
    ----------
    rule : ClaimRule
    samples : mapping of setting id to (mapping of metric to array of shape (n,))
        The population's runs, draw j at position j of every setting.
    ctx : Context
    nominal_samples : same shape, one value per metric, optional
        The paper's nominal plant.
    n_resamples : int
        Bootstrap resamples.
    n_seeds : int
        Bootstrap seeds a test's outcome must agree over to be stable (1: no check); an
        unstable test is decided as inconclusive.

    Returns
    -------
    Claim
    """
    est = rule.estimates(samples, n_resamples=n_resamples)
    seeds = rule.seed_outcomes(samples, n_resamples=n_resamples, n_seeds=n_seeds)
    d = rule.decide(est, unstable=[k for k, v in seeds.items() if len(set(v)) > 1])
    nom = nd = None
    if nominal_samples is not None:
        nom = rule.estimates(nominal_samples, n_resamples=n_resamples)
        nd = rule.decide(nom)
    text = conclusion(rule, d, est, ctx, nom, nd, seed_outcomes=seeds)
    return Claim(rule, d, est, nom, nd, text, ctx, seeds)


def evaluate_claims(
    samples: Samples,
    ctx: Context,
    nominal_samples: Samples | None = None,
    *,
    rules: Sequence[ClaimRule] = RULES,
    n_resamples: int = N_RESAMPLES,
    n_seeds: int = N_SEEDS,
) -> list[Claim]:
    """The verdicts of all claims of design notes section 6.

    Parameters
    ----------
    samples : mapping of setting id to (mapping of metric to array of shape (n,))
        Per-run metrics of the population (see the module docstring for the settings).
    ctx : Context
    nominal_samples : optional
        The same settings on the paper's nominal plant, one run each.
    rules : sequence of ClaimRule
    n_resamples, n_seeds : int
        See :func:`evaluate_claim`.

    Returns
    -------
    list of Claim
        ``Claim.to_dict()`` gives ``id``, ``text``, ``rule``, ``metric``, ``threshold``,
        ``verdict``, ``estimate``, ``ci95``, ``n`` (the headline test's), ``parts`` (every
        test with its estimate, interval, outcome and nominal value), ``groups`` and
        ``conclusion``.
    """
    return [
        evaluate_claim(r, samples, ctx, nominal_samples, n_resamples=n_resamples, n_seeds=n_seeds)
        for r in rules
    ]


def verdict_counts(claims: Sequence[Claim]) -> dict[str, int]:
    """How many claims got each verdict."""
    out = dict.fromkeys(VERDICTS, 0)
    for c in claims:
        out[c.verdict] += 1
    return out


__all__ += ["conclusion", "evaluate_claim", "verdict_counts", "verdict_of"]
