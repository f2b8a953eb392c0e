"""Decision rules fixed before the data: checks on paired Monte Carlo estimates, and verdicts.

A claim of the paper is decided by a :class:`ClaimRule`: one or more :class:`Group` s (the
conditions under which the claim is examined, e.g. "from the matched start" and "from rest"),
each a conjunction of :class:`Check` s. A check names a metric, the settings it compares (paired
draw by draw), the statistic, the comparison and the threshold. Everything here is a pure
function of numbers: :meth:`Check.outcome` of an :class:`~spacerobot.analysis.bootstrap.Estimate`,
:meth:`Group.outcome` of the checks' outcomes, :meth:`ClaimRule.decide` of the estimates.

Outcomes
--------
A test *passes* when its whole 95 % interval lies on the claimed side of the threshold, *fails*
when the whole interval lies on the other side (the threshold itself counts as the other side),
and is *inconclusive* when the interval straddles the threshold (or there is no data).

A group passes when all its checks pass, fails when one fails, else is inconclusive. The verdict:

=================================  ===========================================================
verdict                            when
=================================  ===========================================================
"holds"                            every group passes
"holds only under a condition"     some group passes and some group fails
"inconclusive"                     no group fails and some group is inconclusive
"does not hold"                    some group fails and none passes
=================================  ===========================================================

With a single group the second line cannot occur.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from spacerobot._errors import shown
from spacerobot.analysis.bootstrap import (
    Estimate,
    bootstrap_estimate,
    paired_quantity,
    seed_of,
)

__all__ = [
    "CONDITIONAL",
    "DOES_NOT_HOLD",
    "FAIL",
    "HOLDS",
    "INCONCLUSIVE",
    "OUTCOMES",
    "PASS",
    "VERDICTS",
    "Check",
    "ClaimRule",
    "Decision",
    "Group",
    "verdict_of",
]

HOLDS = "holds"
CONDITIONAL = "holds only under a condition"
DOES_NOT_HOLD = "does not hold"
INCONCLUSIVE = "inconclusive"
VERDICTS = (HOLDS, CONDITIONAL, DOES_NOT_HOLD, INCONCLUSIVE)

PASS, FAIL = "pass", "fail"
#: Outcomes of a test or a group (inconclusive is shared with the verdicts).
OUTCOMES = (PASS, FAIL, INCONCLUSIVE)

_COMPARISONS = ("less", "greater", "within")

Samples = Mapping[str, Mapping[str, ArrayLike]]


@dataclasses.dataclass(frozen=True)
class Check:
    """One comparison of a claim: a metric, the settings compared, the statistic, a threshold.

    Parameters
    ----------
    id : str
        Unique within its claim.
    metric : str
        The per-run metric (a column of the Monte Carlo table).
    setting : str
        The setting whose runs are tested.
    comparison : {"less", "greater", "within"}
        The claimed side of the threshold: statistic < threshold, > threshold, or inside
        ``[low, high]``.
    threshold : float or (float, float)
        A number, or ``(low, high)`` for "within".
    quantity : {"value", "difference", "ratio", "relative_change"}
        What is formed per draw from the setting and the reference (see
        :func:`~spacerobot.analysis.bootstrap.paired_quantity`).
    reference : str, optional
        The reference setting (same draws), for every quantity but "value".
    statistic : {"median", "p90", "mean"}
        The statistic of the per-draw quantity.
    name : str
        A short name of the part of the claim it checks ("minor overshoot").
    description : str
        What the metric is, for the report ("rms |z1| on [5, 10] s").
    unit : str
        Display unit of the quantity ("mm", "%", "s" or "" for a pure number).
    scale : float
        Factor from the quantity to its display unit (1e3 for m -> mm).
    """

    id: str
    metric: str
    setting: str
    comparison: str
    threshold: float | tuple[float, float]
    quantity: str = "value"
    reference: str | None = None
    statistic: str = "median"
    name: str = ""
    description: str = ""
    unit: str = ""
    scale: float = 1.0

    def __post_init__(self) -> None:
        if self.comparison not in _COMPARISONS:
            raise ValueError(f"comparison: unknown {shown(self.comparison)}; choose {_COMPARISONS}")
        if (self.comparison == "within") != isinstance(self.threshold, tuple):
            raise ValueError("threshold: 'within' takes (low, high), the others one number")
        if (self.quantity == "value") != (self.reference is None):
            raise ValueError("reference: needed by every quantity but 'value', and only then")

    def outcome(self, estimate: Estimate) -> str:
        """``PASS``, ``FAIL`` or ``INCONCLUSIVE`` of an estimate (see the module docstring)."""
        lo, hi = estimate.low, estimate.high
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return INCONCLUSIVE
        if isinstance(self.threshold, tuple):
            a, b = self.threshold
            return PASS if a <= lo and hi <= b else (FAIL if hi < a or lo > b else INCONCLUSIVE)
        t = float(self.threshold)
        if self.comparison == "less":
            return PASS if hi < t else (FAIL if lo >= t else INCONCLUSIVE)
        return PASS if lo > t else (FAIL if hi <= t else INCONCLUSIVE)

    def estimate(
        self, samples: Samples, *, seed_label: str = "", n_resamples: int = 9999
    ) -> Estimate:
        """The statistic of the paired quantity over the draws, with its 95 % interval.

        Parameters
        ----------
        samples : mapping of setting to (mapping of metric to array of shape (n,))
            The runs of each setting, draw j at position j in every setting.
        seed_label : str
            Labels the bootstrap seed (default: the test id).
        n_resamples : int

        Returns
        -------
        Estimate
        """
        x = samples[self.setting][self.metric]
        ref = None if self.reference is None else samples[self.reference][self.metric]
        q = paired_quantity(x, ref, self.quantity)
        return bootstrap_estimate(
            q,
            statistic=self.statistic,
            n_resamples=n_resamples,
            seed=seed_of(seed_label or self.id),
        )

    def threshold_text(self) -> str:
        """The threshold in display units: "3 mm", "[-20, 20] %", "0.9"."""
        if isinstance(self.threshold, tuple):
            a, b = (self.scale * v for v in self.threshold)
            return f"[{a:g}, {b:g}]" + (f" {self.unit}" if self.unit else "")
        return _with_unit(self.scale * float(self.threshold), self.unit)

    def formula(self) -> str:
        """The tested statistic in words: "median of C4 / C1 of gamma_star_ls < 0.9"."""
        what = {
            "value": f"{self.metric} of {self.setting}",
            "difference": f"{self.setting} - {self.reference} of {self.metric}",
            "ratio": f"{self.setting} / {self.reference} of {self.metric}",
            "relative_change": f"{self.setting} / {self.reference} - 1 of {self.metric}",
        }[self.quantity]
        op = {"less": "<", "greater": ">", "within": "in"}[self.comparison]
        return f"{self.statistic} over the draws of ({what}) {op} {self.threshold_text()}"

    def to_dict(self) -> dict[str, Any]:
        """The rule of this test as plain data."""
        th = list(self.threshold) if isinstance(self.threshold, tuple) else self.threshold
        return {
            "id": self.id,
            "metric": self.metric,
            "setting": self.setting,
            "reference": self.reference,
            "quantity": self.quantity,
            "statistic": self.statistic,
            "comparison": self.comparison,
            "threshold": th,
            "formula": self.formula(),
            "threshold_text": {"less": "< ", "greater": "> ", "within": "in "}[self.comparison]
            + self.threshold_text(),
        }


def _with_unit(v: float, unit: str) -> str:
    return f"{v:.3g} {unit}" if unit and unit != "%" else (f"{v:.3g} %" if unit else f"{v:.3g}")


@dataclasses.dataclass(frozen=True)
class Group:
    """A condition under which a claim is examined: the conjunction of its checks.

    Parameters
    ----------
    id : str
    condition : str
        The condition in words ("from the matched start, z2(0) = 0").
    checks : tuple of Check
    """

    id: str
    condition: str
    checks: tuple[Check, ...]

    @property
    def label(self) -> str:
        """The condition without its parenthesis ("from the matched start")."""
        return self.condition.split(" (", 1)[0]

    def outcome(self, outcomes: Mapping[str, str]) -> str:
        """``PASS`` if every test passes, ``FAIL`` if one fails, else ``INCONCLUSIVE``."""
        mine = [outcomes[t.id] for t in self.checks]
        if all(o == PASS for o in mine):
            return PASS
        return FAIL if FAIL in mine else INCONCLUSIVE


def verdict_of(group_outcomes: Sequence[str]) -> str:
    """The verdict of a claim from its groups' outcomes (table in the module docstring)."""
    if not group_outcomes:
        raise ValueError("a claim needs at least one group")
    if all(o == PASS for o in group_outcomes):
        return HOLDS
    has_pass, has_fail = PASS in group_outcomes, FAIL in group_outcomes
    if has_pass and has_fail:
        return CONDITIONAL
    return DOES_NOT_HOLD if has_fail else INCONCLUSIVE


@dataclasses.dataclass(frozen=True)
class Decision:
    """The outcome of every test and group of a claim, and its verdict."""

    verdict: str
    checks: dict[str, str]
    groups: dict[str, str]


@dataclasses.dataclass(frozen=True)
class ClaimRule:
    """A claim of the paper and the rule that decides it.

    Parameters
    ----------
    id : str
    text : str
        The claim as the paper makes it.
    groups : tuple of Group
        The conditions examined; test ids are unique across groups.
    headline : str
        The id of the test reported as the claim's ``metric``, ``threshold`` and ``estimate``.
    short : str
        A few words naming the claim in summaries ("a larger k1 converges faster").
    """

    id: str
    text: str
    groups: tuple[Group, ...]
    headline: str
    short: str = ""

    def __post_init__(self) -> None:
        ids = [t.id for t in self.checks]
        if len(ids) != len(set(ids)):
            raise ValueError(f"claim {self.id}: test ids must be unique, got {ids}")
        if self.headline not in ids:
            raise ValueError(f"claim {self.id}: headline {shown(self.headline)} is not a test")

    @property
    def checks(self) -> tuple[Check, ...]:
        """Every test, group by group."""
        return tuple(t for g in self.groups for t in g.checks)

    def check(self, check_id: str) -> Check:
        """The test with this id."""
        return next(t for t in self.checks if t.id == check_id)

    def possible_verdicts(self) -> tuple[str, ...]:
        """The verdicts this rule can give (all four with two or more groups)."""
        return VERDICTS if len(self.groups) > 1 else (HOLDS, DOES_NOT_HOLD, INCONCLUSIVE)

    def estimates(self, samples: Samples, *, n_resamples: int = 9999) -> dict[str, Estimate]:
        """Every test's estimate from per-draw samples (seeded by claim and test id)."""
        return {
            t.id: t.estimate(samples, seed_label=f"{self.id}.{t.id}", n_resamples=n_resamples)
            for t in self.checks
        }

    def decide(self, estimates: Mapping[str, Estimate]) -> Decision:
        """The outcome of each test and group, and the verdict (a pure function)."""
        checks = {t.id: t.outcome(estimates[t.id]) for t in self.checks}
        groups = {g.id: g.outcome(checks) for g in self.groups}
        return Decision(verdict_of(list(groups.values())), checks, groups)

    def rule_text(self) -> str:
        """The whole rule in words."""
        parts = []
        for g in self.groups:
            conj = " and ".join(t.formula() for t in g.checks)
            parts.append(f"{g.condition}: {conj}" if len(self.groups) > 1 else conj)
        head = "; ".join(parts)
        if len(self.groups) == 1:
            return (
                f"{head}. Holds if every part's 95 % interval lies on the claimed side of its "
                "threshold, does not hold if one lies wholly on the other side, inconclusive "
                "otherwise"
            )
        return (
            f"{head}. A condition passes if every part's 95 % interval lies on the claimed "
            "side, fails if one lies wholly on the other side; holds if every condition "
            "passes, holds only under a condition if some pass and some fail, inconclusive if "
            "none fails but one straddles, does not hold if some fail and none passes"
        )


def fmt_quantity(test: Check, value: float) -> str:
    """A value of a test's quantity in its display unit."""
    if not math.isfinite(value):
        return "n/a"
    return _with_unit(test.scale * value, test.unit)


def finite_or_none(x: float) -> float | None:
    """x, or None when not finite (for JSON)."""
    return float(x) if np.isfinite(x) else None
