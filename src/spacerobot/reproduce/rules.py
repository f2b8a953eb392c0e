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

Stability and margins
---------------------
The interval is a seeded bootstrap, so its end points move a little with the seed. A test is
*stable* when its outcome is the same at each of ``N_SEEDS`` bootstrap seeds (the recorded
one and ``N_SEEDS - 1`` others, :func:`seeds_of`); an unstable test is decided as
inconclusive, whatever the recorded seed gave. A test's *flip points* (:func:`flips`) are the
thresholds at which its outcome would change, and to what: for "less" with interval [lo, hi],
a pass turns inconclusive once the threshold is lowered past hi (and fails past lo); a fail
turns inconclusive once it is raised past lo (and passes past hi).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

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
    "N_SEEDS",
    "OUTCOMES",
    "PASS",
    "VERDICTS",
    "Check",
    "ClaimRule",
    "Decision",
    "Flip",
    "Group",
    "flips",
    "seeds_of",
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

#: Bootstrap seeds a test's outcome must agree over to be stable (the recorded one included).
N_SEEDS = 10
#: Bootstrap resamples per estimate.
N_RESAMPLES = 10_000


def seeds_of(label: str, n_seeds: int = N_SEEDS) -> list[int]:
    """The bootstrap seeds of a test: the recorded ``seed_of(label)`` first, then others."""
    return [seed_of(label, 2015 + k) for k in range(n_seeds)]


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
    min_n : int
        The fewest draws the test is decided on: with fewer it is inconclusive and marked
        as not decided (0: no minimum).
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
    min_n: int = 0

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
        self,
        samples: Samples,
        *,
        seed_label: str = "",
        n_resamples: int = N_RESAMPLES,
        seed: int | None = None,
    ) -> Estimate:
        """The statistic of the paired quantity over the draws, with its 95 % interval.

        Parameters
        ----------
        samples : mapping of setting to (mapping of metric to array of shape (n,))
            The runs of each setting, draw j at position j in every setting.
        seed_label : str
            Labels the bootstrap seed (default: the test id).
        n_resamples : int
        seed : int, optional
            The bootstrap seed itself (default: ``seed_of(seed_label)``).

        Returns
        -------
        Estimate
        """
        return bootstrap_estimate(
            self.quantity_of(samples),
            statistic=self.statistic,
            n_resamples=n_resamples,
            seed=seed_of(seed_label or self.id) if seed is None else seed,
        )

    def quantity_of(self, samples: Samples) -> NDArray[np.float64]:
        """The paired quantity per draw, shape (n,) (NaN where undefined)."""
        x = samples[self.setting][self.metric]
        ref = None if self.reference is None else samples[self.reference][self.metric]
        return paired_quantity(x, ref, self.quantity)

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
    """The outcome of every test and group of a claim, and its verdict.

    Attributes
    ----------
    verdict : str
    checks : dict of test id to outcome
        As decided: an unstable test is inconclusive.
    groups : dict of group id to outcome
    unstable : frozenset of str
        The tests whose outcome changed across the bootstrap seeds.
    too_few : frozenset of str
        The tests with fewer draws than their ``min_n`` (decided as inconclusive).
    """

    verdict: str
    checks: dict[str, str]
    groups: dict[str, str]
    unstable: frozenset[str] = frozenset()
    too_few: frozenset[str] = frozenset()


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

    def estimates(self, samples: Samples, *, n_resamples: int = N_RESAMPLES) -> dict[str, Estimate]:
        """Every test's estimate from per-draw samples (seeded by claim and test id)."""
        return {
            t.id: t.estimate(samples, seed_label=f"{self.id}.{t.id}", n_resamples=n_resamples)
            for t in self.checks
        }

    def seed_outcomes(
        self, samples: Samples, *, n_resamples: int = N_RESAMPLES, n_seeds: int = N_SEEDS
    ) -> dict[str, list[str]]:
        """Every test's outcome at each of its ``n_seeds`` bootstrap seeds (:func:`seeds_of`;
        the first is the recorded one). The resamples run on two threads (numpy's sort and
        generator release the GIL)."""
        from concurrent.futures import ThreadPoolExecutor

        jobs = [(t, s) for t in self.checks for s in seeds_of(f"{self.id}.{t.id}", n_seeds)]

        def one(job: tuple[Check, int]) -> str:
            t, s = job
            return t.outcome(t.estimate(samples, n_resamples=n_resamples, seed=s))

        with ThreadPoolExecutor(max_workers=2) as pool:
            outcomes = list(pool.map(one, jobs))
        out: dict[str, list[str]] = {t.id: [] for t in self.checks}
        for (t, _), o in zip(jobs, outcomes, strict=True):
            out[t.id].append(o)
        return out

    def decide(self, estimates: Mapping[str, Estimate], unstable: Iterable[str] = ()) -> Decision:
        """The outcome of each test and group, and the verdict (a pure function): a test in
        ``unstable``, or with fewer draws than its ``min_n``, is inconclusive."""
        shaky = frozenset(unstable)
        few = frozenset(t.id for t in self.checks if estimates[t.id].n < t.min_n)
        checks = {
            t.id: INCONCLUSIVE if t.id in shaky | few else t.outcome(estimates[t.id])
            for t in self.checks
        }
        groups = {g.id: g.outcome(checks) for g in self.groups}
        return Decision(verdict_of(list(groups.values())), checks, groups, shaky, few)

    def verdict_with(self, outcomes: Mapping[str, str]) -> str:
        """The verdict the rule gives to these test outcomes."""
        return verdict_of([g.outcome(outcomes) for g in self.groups])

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


@dataclasses.dataclass(frozen=True)
class Flip:
    """A threshold at which a test's outcome would change.

    Attributes
    ----------
    threshold : float
        The value the threshold (or, for "within", one edge of the band) would have to pass:
        an end point of the interval.
    direction : {"raise", "lower"}
        Whether the threshold must be raised or lowered past that value.
    edge : {"threshold", "low", "high"}
        Which number moves ("low"/"high": the band's edges of a "within" test).
    outcome : str
        The test's outcome just past the value.
    """

    threshold: float
    direction: str
    edge: str
    outcome: str

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return dataclasses.asdict(self)


def _past(x: float, direction: str) -> float:
    return float(np.nextafter(x, math.inf if direction == "raise" else -math.inf))


def _edge_flips(test: Check, estimate: Estimate, edge: str, now: str) -> list[Flip]:
    """The flips of one number (the threshold, or one edge of a band), nearest first."""
    th = test.threshold
    a, b = th if isinstance(th, tuple) else (float(th), float(th))
    ref = b if edge == "high" else a
    out: list[Flip] = []
    for x in sorted({estimate.low, estimate.high}, key=lambda v: abs(v - ref)):
        for d in ("raise", "lower"):
            if (d == "raise" and x < ref) or (d == "lower" and x > ref):
                continue
            v = _past(x, d)
            moved: float | tuple[float, float]
            if edge == "threshold":
                moved = v
            else:
                moved = (v, b) if edge == "low" else (a, v)
                if moved[0] > moved[1]:
                    continue
            o = dataclasses.replace(test, threshold=moved).outcome(estimate)
            if o != now and all(f.outcome != o for f in out):
                out.append(Flip(float(x), d, edge, o))
    return out


def flips(test: Check, estimate: Estimate) -> list[Flip]:
    """The thresholds at which the test's outcome would change, nearest first.

    The outcome is a function of the interval [lo, hi] and the threshold (module docstring),
    so it can only change where the threshold passes lo or hi. For "less", a pass (hi < t)
    turns inconclusive once t is lowered past hi and fails past lo; a fail (lo >= t) turns
    inconclusive once t is raised past lo and passes past hi. "greater" is the mirror image;
    for "within" each edge of the band moves alone.

    Parameters
    ----------
    test : Check
    estimate : Estimate

    Returns
    -------
    list of Flip
        Ordered by how far the threshold (or edge) would move; empty without an interval.
    """
    if not (math.isfinite(estimate.low) and math.isfinite(estimate.high)):
        return []
    now = test.outcome(estimate)
    edges = ("low", "high") if isinstance(test.threshold, tuple) else ("threshold",)
    th = test.threshold
    found = [f for e in edges for f in _edge_flips(test, estimate, e, now)]
    if not isinstance(th, tuple):
        return found
    ref = {"low": float(th[0]), "high": float(th[1])}
    return sorted(found, key=lambda f: abs(f.threshold - ref[f.edge]))


def fmt_quantity(test: Check, value: float) -> str:
    """A value of a test's quantity in its display unit."""
    if not math.isfinite(value):
        return "n/a"
    return _with_unit(test.scale * value, test.unit)


def finite_or_none(x: float) -> float | None:
    """x, or None when not finite (for JSON)."""
    return float(x) if np.isfinite(x) else None
