"""Alternative readings of three claims, added after the data and labelled so.

The recorded rules (:mod:`spacerobot.reproduce.claims`) were fixed before the Monte Carlo and
their verdicts stay primary. A reviewer may read three claims differently; each reading here is
a :class:`~spacerobot.reproduce.rules.ClaimRule` decided by the same machinery (estimates,
stability over the bootstrap seeds, outcomes, verdict) and reported beside the recorded one
with the label :data:`POST_HOC`:

* L2 attenuation, "k2 only": the recorded rule also asks a larger k1 to lower gamma* by 10 %;
  at k2 = 5 Theorem 4's bound does not move with k1 (its binding term is the k2 one), so this
  reading keeps the k2 parts alone.
* L2 attenuation, "worst-case gain": a larger k2 gives a smaller empirical L2 gain (the worst
  ratio over a set of equal-energy disturbances, :mod:`spacerobot.reproduce.empirical_gain`) on
  the paper's nominal plant (one value per setting, so the interval is the value itself).
* Fewer overshoots, "count only": the claim counts overshoots; the recorded rule also asks for
  a larger peak. This reading keeps the count parts alone.
* Tracking, "from rest": the recorded rule on C1 started from rest instead of the matched
  start.

A reading that reuses a recorded part keeps its bootstrap seed, so its estimate is the same
number.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from spacerobot.reproduce.claims import (
    GAMMA_RATIO_MAX,
    L2,
    OVERSHOOTS,
    TRACKING,
    Context,
    evaluate_claim,
)
from spacerobot.reproduce.rules import N_RESAMPLES, N_SEEDS, Check, ClaimRule, Group, Samples

__all__ = ["POST_HOC", "READINGS", "Reading", "evaluate_readings"]

#: The label of every alternative reading.
POST_HOC = "post hoc, added after the data"


@dataclasses.dataclass(frozen=True)
class Reading:
    """An alternative reading of a claim.

    Attributes
    ----------
    id : str
    claim : str
        The claim's id.
    title : str
        A few words ("k2 only (Theorem 4's binding term)").
    why : str
        Why a reviewer may read the claim this way.
    rule : ClaimRule
        Its rule (the claim's id, so reused parts keep their seeds).
    nominal_only : bool
        Decided on the nominal plant's values (no population).
    """

    id: str
    claim: str
    title: str
    why: str
    rule: ClaimRule
    nominal_only: bool = False


def _only(rule: ClaimRule, prefix: str) -> ClaimRule:
    """The rule with, in each group, only the parts whose id starts with ``prefix``."""
    groups = tuple(
        dataclasses.replace(g, checks=tuple(t for t in g.checks if t.id.startswith(prefix)))
        for g in rule.groups
    )
    head = next(t.id for g in groups for t in g.checks)
    return dataclasses.replace(rule, groups=groups, headline=head)


def _gain_rule() -> ClaimRule:
    def group(gid: str, metric: str, output: str) -> Group:
        return Group(
            gid,
            f"for y = {output}",
            (
                Check(f"gain_k2_{gid}", metric, "C4", "less", GAMMA_RATIO_MAX, quantity="ratio",
                      reference="C1", name=f"larger k2, worst-case gain for y = {output}",
                      description=f"empirical L2 gain with y = {output} (the worst ratio "
                      "||y||_2 / ||tau_d||_2 over the disturbance set)"),
            ),
        )  # fmt: skip

    return ClaimRule(
        L2.id,
        "A larger k2 gives a smaller worst-case gain (the empirical L2 gain, nominal plant).",
        (group("z1z2", "empirical_l2_gain", "[z1; z2]"), group("z1", "empirical_l2_gain_z1", "z1")),
        headline="gain_k2_z1z2",
        short="a larger k2 gives a smaller worst-case gain",
    )


def _from_rest(rule: ClaimRule) -> ClaimRule:
    groups = tuple(
        dataclasses.replace(
            g,
            condition="{C1_rest}",
            checks=tuple(dataclasses.replace(t, setting="C1_rest") for t in g.checks),
        )
        for g in rule.groups
    )
    return dataclasses.replace(rule, groups=groups)


READINGS = (
    Reading(
        "k2_only", L2.id, "k2 only (Theorem 4's binding term)",
        "At k2 = 5 the corrected Theorem 4 bound gamma_min does not change with k1, so the "
        "paper's sentence 'a larger k2 attenuates better' is read without the k1 parts.",
        _only(L2, "k2_"),
    ),
    Reading(
        "worst_case_gain", L2.id, "worst-case gain (empirical L2 gain)",
        "gamma* is an energy ratio for one disturbance signal; the L2 gain is the worst case "
        "over disturbances, so this reading compares the empirical worst-case gains.",
        _gain_rule(), nominal_only=True,
    ),
    Reading(
        "count_only", OVERSHOOTS.id, "count only",
        "The claim is about the number of overshoots; the recorded rule also asks the peak "
        "to grow by 10 %.",
        _only(OVERSHOOTS, "count_"),
    ),
    Reading(
        "from_rest", TRACKING.id, "from rest",
        "The recorded rule examines the matched start; the same rule from rest.",
        _from_rest(TRACKING),
    ),
)  # fmt: skip


def evaluate_readings(
    samples: Samples,
    ctx: Context,
    nominal_samples: Samples | None,
    gain_samples: Samples,
    *,
    n_resamples: int = N_RESAMPLES,
    n_seeds: int = N_SEEDS,
) -> dict[str, list[dict[str, Any]]]:
    """Every reading, decided, grouped by claim id.

    Parameters
    ----------
    samples, nominal_samples : as for :func:`~spacerobot.reproduce.claims.evaluate_claims`
    gain_samples : mapping of setting to (mapping of metric to array of shape (1,))
        The empirical L2 gains of C1, C3, C4 on the nominal plant (``empirical_l2_gain``,
        ``empirical_l2_gain_z1``); a reading that needs them and lacks them is left out.
    n_resamples, n_seeds : int

    Returns
    -------
    dict of claim id to list of dict
        Each reading's ``Claim.to_dict()`` with ``reading`` (id), ``title``, ``label``
        (:data:`POST_HOC`) and ``why``.
    """
    out: dict[str, list[dict[str, Any]]] = {}
    nominal_ctx = dataclasses.replace(
        ctx, population="the paper's nominal plant", description="the paper's nominal plant"
    )
    for r in READINGS:
        if r.nominal_only:
            if not _has(gain_samples, r.rule):
                continue
            claim = evaluate_claim(r.rule, gain_samples, nominal_ctx, n_resamples=n_resamples,
                                   n_seeds=n_seeds)  # fmt: skip
        else:
            claim = evaluate_claim(r.rule, samples, ctx, nominal_samples,
                                   n_resamples=n_resamples, n_seeds=n_seeds)  # fmt: skip
        entry = claim.to_dict() | {"reading": r.id, "title": r.title, "label": POST_HOC,
                                   "why": r.why}  # fmt: skip
        out.setdefault(r.claim, []).append(entry)
    return out


def _has(samples: Mapping[str, Mapping[str, Any]], rule: ClaimRule) -> bool:
    return all(
        x in samples and t.metric in samples[x]
        for t in rule.checks
        for x in (t.setting, t.reference)
        if x is not None
    )
