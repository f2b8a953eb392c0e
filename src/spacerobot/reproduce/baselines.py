"""Baselines at a fair budget over the plant population, CNN-L2 included.

Every controller (plain backstepping, task-space PD, computed torque and the CNN-L2 law itself)
is tuned by one procedure (:func:`tune`): seeded differential evolution over its two gains (log
scale), each candidate run on C1 on a *training set* of random plants (seeds disjoint from the
Monte Carlo's), minimising the median over those plants of ``rms_z1_5_10``, subject to the
torque budget: the 95th percentile over the training plants of rms tau and of max |tau| no
larger than the CNN law's with the paper's gains on the same plants. Every controller starts C1
from the same state (the CNN law's matched joint rates), so the comparison changes only the
controller. The evaluations of each tuning are written to ``OUT/tuning/<controller>.csv`` and
its outcome to ``OUT/tuning/<controller>.json``. The controllers are then compared on the
held-out Monte Carlo plants (:mod:`spacerobot.reproduce.verdicts`).

References
----------
Design notes (``docs/design.md``), section 6; Zhang et al. (2015), section 4 (C1).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from spacerobot import dynamics
from spacerobot._errors import shown
from spacerobot.control.controllers import CNNL2Controller, ComputedTorque, Controller, TaskSpacePD
from spacerobot.simulation.scenario import InitialCondition, Scenario

__all__ = [
    "BASELINES",
    "CNN_NAME",
    "CNN_TUNED",
    "TUNED",
    "Baseline",
    "Budget",
    "Tuned",
    "Tuning",
    "budget_of",
    "controller_of",
    "matched_rates",
    "p95",
    "tune",
    "with_controller",
]

#: The paper's law with the paper's gains, as named in the tables.
CNN_NAME = "cnn_l2"
#: The paper's law with its k1, k2 tuned by the same procedure as the baselines.
CNN_TUNED = "cnn_l2_tuned"
#: The tuned metric (the claims' steady tracking error).
OBJECTIVE = "rms_z1_5_10"


@dataclasses.dataclass(frozen=True)
class Baseline:
    """A baseline controller and the search box of its gains (log scale).

    Attributes
    ----------
    name : str
        The controller type of scenario files ("backstepping", "pd", "computed_torque").
    label : str
        For the report.
    parameters : mapping of gain to (low, high)
        The searched interval of each gain.
    """

    name: str
    label: str
    parameters: Mapping[str, tuple[float, float]]


#: The search boxes: backstepping k1, k2 in 1/s; PD stiffness in N/m and damping in N s/m;
#: computed torque kp = omega_n^2 and kd = 2 zeta omega_n for omega_n up to 50 rad/s.
BASELINES = (
    Baseline("backstepping", "plain backstepping (W_hat = 0)", {"k1": (1.0, 100.0), "k2": (0.1, 100.0)}),
    Baseline("pd", "task-space PD", {"kp": (10.0, 1e4), "kd": (1.0, 1e3)}),
    Baseline("computed_torque", "computed torque (nominal model)", {"kp": (1.0, 2500.0), "kd": (0.5, 100.0)}),
)  # fmt: skip
#: The CNN-L2 law's own search box (the backstepping gains' box; the other gains stay the
#: paper's).
CNN_SEARCH = Baseline(
    CNN_TUNED, "CNN-L2, k1 and k2 tuned", {"k1": (1.0, 100.0), "k2": (0.1, 100.0)}
)
#: Every controller the procedure tunes, in report order.
TUNED = (CNN_SEARCH, *BASELINES)

LABELS = {CNN_NAME: "CNN-L2 (the paper's law, the paper's gains)"} | {
    b.name: b.label for b in TUNED
}
#: Short names for summaries.
SHORT = {CNN_NAME: "CNN-L2", CNN_TUNED: "CNN-L2 (tuned)", "backstepping": "plain backstepping",
         "pd": "task-space PD", "computed_torque": "computed torque"}  # fmt: skip
#: A candidate's score when it breaks the budget or a run fails is its objective plus this
#: times the relative excess (the penalty of ``spacerobot tune``).
PENALTY = 1e6


@dataclasses.dataclass(frozen=True)
class Tuning:
    """Settings of the tuning procedure (differential evolution over the training plants).

    Attributes
    ----------
    generations, population : int
        ``population`` candidates per gain and generation (a power of two with two gains keeps
        the Sobol start balanced).
    n_train : int
        Training plants: draws ``n .. n + n_train - 1`` of the Monte Carlo's seed sequence
        (the population's n plants are draws ``0 .. n - 1``), so the two sets are disjoint.
    seed : int
    """

    generations: int
    population: int = 4
    n_train: int = 20
    seed: int = 0

    @property
    def evaluations(self) -> int:
        """Candidates per controller with two gains (each runs on every training plant)."""
        return 2 * self.population * (self.generations + 1)


@dataclasses.dataclass(frozen=True)
class Budget:
    """The torque budget: the 95th percentiles over the training plants of the CNN law's rms
    tau and max |tau| on C1 with the paper's gains (N m)."""

    rms_tau: float
    max_abs_tau: float


def p95(x: Sequence[float] | np.ndarray) -> float:
    """The 95th percentile as an order statistic (numpy's "inverted_cdf"); NaN if any is."""
    a = np.asarray(x, dtype=np.float64)
    if a.size == 0 or not np.all(np.isfinite(a)):
        return math.nan
    return float(np.quantile(a, 0.95, method="inverted_cdf"))


def budget_of(rows: Sequence[Mapping[str, float]]) -> Budget:
    """The budget from the CNN law's runs on the training plants (their metric rows)."""
    return Budget(p95([r["rms_tau"] for r in rows]), p95([r["max_abs_tau"] for r in rows]))


@dataclasses.dataclass(frozen=True)
class Tuned:
    """A baseline's tuned gains and the tuning's outcome.

    Attributes
    ----------
    name : str
    gains : dict of str to float
    feasible : bool
        Whether some candidate met the budget on the training plants (else the controller's
        defaults are kept).
    value : float
        The best objective: the median over the training plants of rms |z1| on [5, 10] s (m);
        NaN when infeasible.
    p95_rms_tau, p95_max_abs_tau : float
        The best candidate's 95th percentiles over the training plants (N m); NaN when
        infeasible.
    evaluations : int
        Candidates the tuning tried.
    runs : int
        Simulations it made (candidates x training plants).
    files : list of str
        Its files, relative to the output folder.
    """

    name: str
    gains: dict[str, float]
    feasible: bool
    value: float
    p95_rms_tau: float
    p95_max_abs_tau: float
    evaluations: int
    runs: int
    files: list[str]


def matched_rates(s: Scenario) -> tuple[float, ...]:
    """The joint rates of the matched start of a scenario (design notes section 5.3), W_hat = 0, nominal model.

    ``qdot_m(0) = J0^+ (-k1 z1(0) + xdot_d(0))`` with the scenario controller's k1.
    """
    q0 = np.array(s.initial_condition.q0)
    ref0 = s.reference.evaluate(np.zeros(1))[0]
    J0 = dynamics.generalized_jacobian(s.robot, q0)
    z1 = dynamics.end_effector(s.robot, q0) - ref0[0]
    v = -s.controller.matched_k1() * z1 + ref0[1]
    return tuple(float(x) for x in np.linalg.lstsq(J0, v, rcond=None)[0])


def controller_of(name: str, gains: Mapping[str, float]) -> Controller:
    """The controller of a baseline (or the CNN law) with the given gains."""
    if name in (CNN_NAME, CNN_TUNED, "backstepping"):
        values: dict[str, Any] = {k: float(v) for k, v in gains.items()}
        nets = name != "backstepping"
        return dataclasses.replace(CNNL2Controller(networks=nets), **values)
    if name == "pd":
        return TaskSpacePD(**gains)
    if name == "computed_torque":
        return ComputedTorque(**gains)
    raise ValueError(f"baseline: unknown {shown(name)}")


def with_controller(
    s: Scenario, controller: Controller, rates: tuple[float, ...] | None
) -> Scenario:
    """The scenario with another controller, started from the given joint rates (or as is
    when None, e.g. from rest); no basis logged without networks."""
    ic = s.initial_condition
    if rates is not None:
        ic = InitialCondition(kind="explicit", q0=ic.q0, qd_m0=rates)
    nets = isinstance(controller, CNNL2Controller) and controller.networks
    return dataclasses.replace(
        s, controller=controller, initial_condition=ic, log_theta=s.log_theta and nets
    )


#: The metrics a tuning run is reduced to.
RUN_METRICS = ("rms_z1_5_10", "rms_tau", "max_abs_tau")


def run_rows(results: Sequence[Any], horizon: float) -> list[dict[str, float]]:
    """Each result's ``RUN_METRICS`` (NaN for a failed run), from its first ``horizon`` s."""
    from spacerobot.analysis.metrics import tracking_metrics

    out = []
    for r in results:
        if not r.ok:
            out.append(dict.fromkeys(RUN_METRICS, math.nan))
            continue
        d = r.data
        m = d["t"] <= horizon + 1e-9
        tm = tracking_metrics(d["t"][m], d["z1"][m], d["tau"][m])
        out.append({k: _nan(tm[k]) for k in RUN_METRICS})
    return out


def _nan(x: float | None) -> float:
    return math.nan if x is None else float(x)


def _score(rows: Sequence[Mapping[str, float]], budget: Budget) -> dict[str, Any]:
    """A candidate's objective, 95th percentiles, feasibility and score over the plants."""
    err = [r["rms_z1_5_10"] for r in rows]
    value = float(np.median(err)) if all(math.isfinite(e) for e in err) else math.nan
    p_rms, p_max = p95([r["rms_tau"] for r in rows]), p95([r["max_abs_tau"] for r in rows])
    feasible = math.isfinite(value) and p_rms <= budget.rms_tau and p_max <= budget.max_abs_tau
    if not math.isfinite(value):
        score = PENALTY * 10
    else:
        excess = sum(
            max(0.0, v - lim) / lim if math.isfinite(v) else 10.0
            for v, lim in ((p_rms, budget.rms_tau), (p_max, budget.max_abs_tau))
        )
        score = value + PENALTY * excess
    return {"median_rms_z1_5_10": value, "p95_rms_tau": p_rms, "p95_max_abs_tau": p_max,
            "feasible": bool(feasible), "score": float(score)}  # fmt: skip


def _in_box(baseline: Baseline) -> list[float]:
    """The controller's default gains (log), clipped into the box: the search's first member."""
    defaults = controller_of(baseline.name, {}).to_dict()
    return [
        math.log(min(max(float(defaults[k]), lo), hi))
        for k, (lo, hi) in baseline.parameters.items()
    ]


def tune(
    baseline: Baseline,
    scenarios_of: Callable[[Mapping[str, float]], list[Any]],
    budget: Budget,
    tuning: Tuning,
    folder: Path,
    root: Path,
    *,
    horizon: float,
    simulate: Callable[[list[Any]], list[Any]],
) -> Tuned:
    """Tune one controller on the training plants (module docstring).

    Parameters
    ----------
    baseline : Baseline
        The controller and its search box.
    scenarios_of : callable(gains) -> list of Scenario
        The training runs of a candidate (one per training plant).
    budget : Budget
    tuning : Tuning
    folder : Path
        Where ``<name>.csv`` (every evaluation) and ``<name>.json`` (the outcome) go.
    root : Path
        The output folder (the files are named relative to it).
    horizon : float
        Metrics window end (s).
    simulate : callable(list of Scenario) -> list of SimulationResult
        Runs a generation's candidates in one batch (``spacerobot.simulate_batch``).

    Returns
    -------
    Tuned
        The feasible candidate with the lowest objective; the controller's defaults
        (``feasible = False``) when no candidate met the budget.
    """
    from scipy.optimize import differential_evolution

    keys = list(baseline.parameters)
    records: list[dict[str, Any]] = []

    def evaluate(pop: np.ndarray) -> np.ndarray:
        cands = [{k: float(math.exp(x)) for k, x in zip(keys, pop[:, j], strict=True)}
                 for j in range(pop.shape[1])]  # fmt: skip
        items = [scenarios_of(g) for g in cands]
        flat = simulate([s for group in items for s in group])
        rows = run_rows(flat, horizon)
        scores = []
        at = 0
        for g, group in zip(cands, items, strict=True):
            sc = _score(rows[at : at + len(group)], budget)
            at += len(group)
            records.append(g | sc)
            scores.append(sc["score"])
        return np.array(scores)

    bounds = [(math.log(lo), math.log(hi)) for lo, hi in baseline.parameters.values()]
    differential_evolution(
        evaluate, bounds, seed=tuning.seed, maxiter=tuning.generations, popsize=tuning.population,
        polish=False, vectorized=True, updating="deferred", tol=0.0, init="sobol",
        x0=np.array(_in_box(baseline)),
    )  # fmt: skip
    return _outcome(baseline, records, tuning, folder, root)


def _outcome(
    baseline: Baseline,
    records: list[dict[str, Any]],
    tuning: Tuning,
    folder: Path,
    root: Path,
) -> Tuned:
    folder.mkdir(parents=True, exist_ok=True)
    csv = folder / f"{baseline.name}.csv"
    pd.DataFrame.from_records(records).to_csv(csv, index=False)
    feasible = [r for r in records if r["feasible"]]
    files = [str(csv.relative_to(root)), str((folder / f"{baseline.name}.json").relative_to(root))]
    runs = len(records) * tuning.n_train
    if feasible:
        best = min(feasible, key=lambda r: r["median_rms_z1_5_10"])
        gains = {k: float(best[k]) for k in baseline.parameters}
        out = Tuned(baseline.name, gains, True, best["median_rms_z1_5_10"], best["p95_rms_tau"],
                    best["p95_max_abs_tau"], len(records), runs, files)  # fmt: skip
    else:
        defaults = controller_of(baseline.name, {}).to_dict()
        gains = {k: float(defaults[k]) for k in baseline.parameters}
        out = Tuned(baseline.name, gains, False, math.nan, math.nan, math.nan, len(records),
                    runs, files)  # fmt: skip
    info = dataclasses.asdict(out) | {
        "procedure": "differential evolution (scipy, Sobol start, seeded) over log gains",
        "box": {k: list(v) for k, v in baseline.parameters.items()},
        "objective": f"median over the training plants of {OBJECTIVE}",
        "constraint": "p95 over the training plants of rms_tau and of max_abs_tau <= the budget",
        "settings": dataclasses.asdict(tuning),
    }
    (folder / f"{baseline.name}.json").write_text(json.dumps(_plain(info), indent=2) + "\n")
    return out


def _plain(x: Any) -> Any:
    """JSON values: NaN to None, recursively."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x
