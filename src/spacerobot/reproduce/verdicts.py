"""The verdict stage of the reproduction: baselines, the Monte Carlo, the gamma* grid, the claims.

After the paper's cases have run, this stage

1. takes the paper's nominal plant numbers from those cases (cut at the Monte Carlo horizon);
2. tunes each baseline with ``spacerobot tune`` under the CNN law's torque budget on C1 and runs
   the baselines on C1, C1 with the visible disturbance and C1 from rest;
3. runs every setting of the claims, and the baselines, over the Monte Carlo population
   (common random numbers, batched);
4. runs the k1 x k2 grid through the studies engine and checks Theorem 4 on it;
5. decides every claim (:mod:`spacerobot.reproduce.claims`), and the sensitivity of the L2
   claim and of gamma* to the ridge weight mu;
6. writes the Monte Carlo table (``data/montecarlo.parquet`` and ``.csv``) and two figures.

References
----------
Design specification, sections 3, 4 and 6.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from spacerobot.analysis import Bounds, bootstrap_estimate, gamma_star, paired_quantity
from spacerobot.analysis.bootstrap import seed_of
from spacerobot.control.controllers import CNNL2Controller
from spacerobot.disturbances import PaperDisturbance
from spacerobot.reproduce import baselines as bl
from spacerobot.reproduce.cases import case_scenario, gains_of
from spacerobot.reproduce.claims import L2, Claim, Context, evaluate_claims
from spacerobot.reproduce.evaluation import RIPPLE_F_MIN, RIPPLE_T_START
from spacerobot.reproduce.gamma_grid import grid_rows, run_grid
from spacerobot.reproduce.montecarlo import (
    MU_VALUES,
    Population,
    run_metrics,
    run_population,
    samples_of,
)
from spacerobot.reproduce.rules import ClaimRule
from spacerobot.simulation.runner import simulate_batch
from spacerobot.simulation.scenario import Scenario

__all__ = ["FULL_PLAN", "QUICK_PLAN", "Plan", "n_steps", "run_verdicts"]

Array = NDArray[np.float64]
Data = Mapping[str, Array]

#: The Monte Carlo settings of the claims (case ids), at the Monte Carlo horizon.
MC_SETTINGS = (
    "C1", "C2", "C3", "C4", "C5", "C6", "C1_visible", "C1_rest", "C4_rest", "C1_nocnn_rest",
)  # fmt: skip
#: Settings whose basis is logged (gamma* for the L2 claim and the mu sensitivity).
THETA_SETTINGS = ("C1", "C3", "C4")
#: The cases of the baseline comparison, on the paper's plant.
BASELINE_CASES = ("C1", "C1_visible", "C1_rest")
MC_CASE = "MC"


@dataclasses.dataclass(frozen=True)
class Plan:
    """How much the verdict stage computes.

    Attributes
    ----------
    population : Population
    tuning : Tuning
        Differential-evolution settings of the baselines' tuning.
    n_resamples : int
        Bootstrap resamples per estimate.
    """

    population: Population
    tuning: bl.Tuning
    n_resamples: int = 9999


FULL_PLAN = Plan(Population(n=100, n_long=20), bl.Tuning(generations=6))
QUICK_PLAN = Plan(Population(n=30, n_long=6), bl.Tuning(generations=2))


def n_steps() -> int:
    """Progress steps of :func:`run_verdicts`: tuning, baseline runs, Monte Carlo, grid, claims."""
    n_mc = len(MC_SETTINGS) + 1 + len(bl.BASELINES)
    return len(bl.BASELINES) + 1 + n_mc + 1 + 1


# ---- the nominal plant ----------------------------------------------------------------------


def nominal_samples(cases: Mapping[str, Data], horizon: float) -> dict[str, dict[str, Array]]:
    """The nominal plant's metrics per setting (one value each), from the cases cut at horizon."""
    out = {}
    for sid, d in cases.items():
        mus = MU_VALUES if sid in THETA_SETTINGS else ()
        row = run_metrics(d, horizon=horizon, mus=mus)
        out[sid] = {k: np.array([v]) for k, v in row.items()}
    return out


def _label(sid: str, s: Scenario) -> str:
    c = s.controller
    parts = []
    if isinstance(c, CNNL2Controller):
        parts.append(f"k1 = {c.k1:g}, k2 = {c.k2:g}")
        if not c.networks:
            parts.append("no networks")
    if s.disturbance is None:
        parts.append("no tau_d")
    if s.initial_condition.kind == "rest":
        parts.append("from rest")
    return f"{sid} ({', '.join(parts)})"


def _tau_d(s: Scenario) -> str:
    d = s.disturbance
    if isinstance(d, PaperDisturbance):
        return f"a = {d.amplitude:g} N m, n_c = {d.frequency:g} rad/s"
    return "none" if d is None else type(d).__name__


def context(scenarios: Mapping[str, Scenario], pop: Population) -> Context:
    """The conclusions' template fields, read from the case scenarios and the population."""
    values: dict[str, str] = {}
    for sid, s in scenarios.items():
        values[sid] = _label(sid, s)
        values[f"tau_d_{sid}"] = _tau_d(s)
        if isinstance(s.controller, CNNL2Controller):
            values[f"k1_{sid}"] = f"{s.controller.k1:g}"
            values[f"k2_{sid}"] = f"{s.controller.k2:g}"
    values["n_C6_long"] = str(pop.n_long)
    values["ripple_band"] = f"{RIPPLE_F_MIN:g} Hz"
    values["ripple_t0"] = f"{RIPPLE_T_START:g} s"
    return Context(values, f"the {pop.n} Monte Carlo plants", pop.describe())


# ---- the baselines --------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class _BaselineRuns:
    tuned: dict[str, bl.Tuned]
    nominal: dict[str, dict[str, dict[str, float]]]  # controller -> case -> metric -> value
    budget: bl.Budget
    rates: tuple[float, ...]
    cnn_gains: dict[str, float]


def _baseline_scenario(
    case: Scenario, name: str, gains: Mapping[str, float], rates: tuple[float, ...]
) -> Scenario:
    start = None if case.initial_condition.kind == "rest" else rates
    return bl.with_controller(case, bl.controller_of(name, gains), start)


def _tune_all(
    c1: Scenario,
    budget: bl.Budget,
    plan: Plan,
    horizon: float,
    tmp: Path,
    step: Callable[[str], None],
) -> tuple[dict[str, bl.Tuned], tuple[float, ...]]:
    rates = bl.matched_rates(c1)
    tuned = {}
    for b in bl.BASELINES:
        step(f"tuning {b.name} ({plan.tuning.evaluations} runs of {horizon:g} s, spacerobot tune)")
        tuned[b.name] = bl.tune(
            b, budget, rates, horizon, plan.tuning, tmp / "tuning" / b.name, tmp
        )
    return tuned, rates


def _baselines(
    scenarios: Mapping[str, Scenario],
    statuses: Mapping[str, str],
    nominal: Mapping[str, Mapping[str, Array]],
    plan: Plan,
    tmp: Path,
    step: Callable[[str], None],
) -> _BaselineRuns:
    horizon = plan.population.horizon
    c1 = nominal["C1"]
    budget = bl.Budget(float(c1["rms_tau"][0]), float(c1["max_abs_tau"][0]))
    tuned, rates = _tune_all(scenarios["C1"], budget, plan, horizon, tmp, step)
    step("running the tuned baselines on C1, C1_visible and C1_rest")
    keys = [(n, c) for n in tuned for c in BASELINE_CASES]
    items = [
        _baseline_scenario(
            dataclasses.replace(scenarios[c], t_final=horizon, log_theta=False),
            n, tuned[n].gains, rates,
        )
        for n, c in keys
    ]  # fmt: skip
    results = simulate_batch(items)
    table: dict[str, dict[str, dict[str, Any]]] = {bl.CNN_NAME: {}}
    for c in BASELINE_CASES:
        table[bl.CNN_NAME][c] = {k: _opt(nominal[c][k][0]) for k in _BASELINE_METRICS}
        table[bl.CNN_NAME][c]["status"] = statuses[c]
    for (n, c), r in zip(keys, results, strict=True):
        row = run_metrics(r.data, horizon=horizon) if r.ok else {}
        entry: dict[str, Any] = {k: _opt(row.get(k, math.nan)) for k in _BASELINE_METRICS}
        table.setdefault(n, {})[c] = entry | {"status": r.status}
    return _BaselineRuns(tuned, table, budget, rates, gains_of(scenarios["C1"]))


_BASELINE_METRICS = ("rms_z1_5_10", "rms_tau", "max_abs_tau")


def _opt(x: Any) -> float | None:
    v = float(x)
    return v if math.isfinite(v) else None


# ---- the Monte Carlo -----------------------------------------------------------------------


def _mc_scenarios(
    scenarios: Mapping[str, Scenario], pop: Population, base: _BaselineRuns
) -> dict[str, list[Scenario]]:
    nominal_robot = scenarios["C1"].robot
    plants = pop.plants(nominal_robot)
    out: dict[str, list[Scenario]] = {}
    for sid in MC_SETTINGS:
        out[sid] = [
            case_scenario(sid, plant=p, t_final=pop.horizon, log_theta=sid in THETA_SETTINGS)
            for p in plants
        ]
    out["C6_long"] = [
        case_scenario("C6_long", plant=p, t_long=pop.t_long, log_theta=False)
        for p in plants[: pop.n_long]
    ]
    for name, t in base.tuned.items():
        out[f"{MC_CASE}:{name}"] = [
            _baseline_scenario(
                case_scenario("C1", plant=p, t_final=pop.horizon, log_theta=False),
                name, t.gains, base.rates,
            )
            for p in plants
        ]  # fmt: skip
    return out


def _write_mc_table(frames: Mapping[str, pd.DataFrame], pop: Population, folder: Path) -> None:
    seeds = pop.seeds()
    parts = []
    for sid, f in frames.items():
        g = f.copy()
        g.insert(0, "seed", [seeds[j] for j in range(len(g))])
        g.insert(0, "draw", np.arange(len(g)))
        g.insert(0, "setting", sid)
        parts.append(g)
    table = pd.concat(parts, ignore_index=True)
    table.to_parquet(folder / "montecarlo.parquet", index=False, engine="pyarrow")
    table.to_csv(folder / "montecarlo.csv", index=False)


# ---- mu sensitivity ---------------------------------------------------------------------------


def _with_mu(rule: ClaimRule, mu: float) -> ClaimRule:
    if mu == 1e-3:
        return rule
    groups = tuple(
        dataclasses.replace(
            g,
            checks=tuple(dataclasses.replace(t, metric=f"{t.metric}_mu{mu:g}") for t in g.checks),
        )
        for g in rule.groups
    )
    return dataclasses.replace(rule, groups=groups)


def _gamma_c1(d: Data, mu: float, t_start: float) -> dict[str, float | None]:
    rep = gamma_star(
        d["t"], d["z1"], d["z2"], d["tau_d"], d["theta"], d["f1"], d["f2"], d["f1_hat"],
        d["f2_hat"], mu=mu, t_start=t_start,
    )  # fmt: skip
    return {"gamma_star_ls": rep.ls, "gamma_star_ls_z1": rep.ls_z1,
            "W1_ls_fro2": rep.W1_ls_fro2, "W2_ls_fro2": rep.W2_ls_fro2}  # fmt: skip


def mu_sensitivity(
    c1: Data, samples: Mapping[str, Mapping[str, Array]], n_resamples: int
) -> dict[str, Any]:
    """gamma* of the nominal C1 run and the L2 claim's estimates over the population, per mu.

    Returns
    -------
    dict
        ``mu`` (the values), ``main_mu``, ``C1`` (per mu and window: gamma*_LS for both
        outputs and ||W_i*||_F^2), ``C1_spread`` (max / min over mu of each gamma* of C1),
        ``l2`` (per mu: the L2 claim's verdict and its tests' estimates, intervals, outcomes).
    """
    t_end = float(c1["t"][-1])
    rows: list[dict[str, Any]] = [
        {"mu": mu, "t_start": t0, "t_end": t_end, **_gamma_c1(c1, mu, t0)}
        for mu in MU_VALUES
        for t0 in (0.0, 5.0)
    ]
    spread: dict[str, float | None] = {}
    for key in ("gamma_star_ls", "gamma_star_ls_z1"):
        for t0 in (0.0, 5.0):
            vals = [float(r[key]) for r in rows if r["t_start"] == t0 and r[key] is not None]
            spread[f"{key}_from{t0:g}"] = max(vals) / min(vals) if vals else None
    l2 = []
    for mu in MU_VALUES:
        rule = _with_mu(L2, mu)
        est = rule.estimates(samples, n_resamples=n_resamples)
        d = rule.decide(est)
        tests = {t.id: est[t.id].to_dict() | {"outcome": d.checks[t.id]} for t in rule.checks}
        l2.append({"mu": mu, "verdict": d.verdict, "tests": tests})
    return {"mu": list(MU_VALUES), "main_mu": 1e-3, "C1": rows, "C1_spread": spread, "l2": l2}


# ---- the baselines' summary -------------------------------------------------------------------


def _mc_ratio(
    samples: Mapping[str, Mapping[str, Array]], name: str, metric: str, n_resamples: int
) -> dict[str, Any]:
    q = paired_quantity(samples[f"{MC_CASE}:{name}"][metric], samples["C1"][metric], "ratio")
    return bootstrap_estimate(
        q, n_resamples=n_resamples, seed=seed_of(f"baseline.{name}.{metric}")
    ).to_dict()


def _mc_medians(x: Mapping[str, Array]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k in _BASELINE_METRICS:
        v = x[k][np.isfinite(x[k])]
        out[k] = float(np.median(v)) if v.size else None
    bad = int(np.count_nonzero(~np.isfinite(x["rms_z1_5_10"])))
    out["status"] = "success" if bad == 0 else f"{bad} of {x['rms_z1_5_10'].size} runs failed"
    return out


def baseline_summary(
    base: _BaselineRuns, samples: Mapping[str, Mapping[str, Array]], n_resamples: int
) -> dict[str, Any]:
    """``baselines`` of summary.json: per controller its gains and per case its metrics."""
    controllers: dict[str, Any] = {}
    for name, cases in base.nominal.items():
        entry: dict[str, Any] = {
            "label": bl.LABELS[name],
            "short": bl.SHORT[name],
            "cases": dict(cases),
        }
        key = "C1" if name == bl.CNN_NAME else f"{MC_CASE}:{name}"
        entry["cases"][MC_CASE] = _mc_medians(samples[key])
        if name == bl.CNN_NAME:
            entry["gains"], entry["tuning"] = dict(base.cnn_gains), None
        else:
            t = base.tuned[name]
            entry["gains"] = t.gains
            entry["tuning"] = dataclasses.asdict(t) | {"objective": bl.OBJECTIVE}
            entry["cases"][MC_CASE]["ratio_to_cnn_l2"] = _mc_ratio(
                samples, name, "rms_z1_5_10", n_resamples
            )
        c1 = cases["C1"]
        entry["within_budget_C1"] = bool(
            c1["rms_tau"] is not None
            and c1["max_abs_tau"] is not None
            and c1["rms_tau"] <= base.budget.rms_tau * (1 + 1e-9)
            and c1["max_abs_tau"] <= base.budget.max_abs_tau * (1 + 1e-9)
        )
        controllers[name] = entry
    return {
        "objective": bl.OBJECTIVE,
        "budget": dataclasses.asdict(base.budget),
        "start_rates": list(base.rates),
        "cases": [*BASELINE_CASES, MC_CASE],
        "controllers": controllers,
        "winners": _winners(controllers),
    }


def _winners(controllers: Mapping[str, Any]) -> dict[str, str | None]:
    out: dict[str, str | None] = {}
    for case in (*BASELINE_CASES, MC_CASE):
        vals = {
            n: e["cases"][case]["rms_z1_5_10"]
            for n, e in controllers.items()
            if e["cases"][case]["rms_z1_5_10"] is not None
            and math.isfinite(e["cases"][case]["rms_z1_5_10"])
        }
        out[case] = min(vals, key=lambda n: vals[n]) if vals else None
    return out


# ---- the stage --------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class VerdictResult:
    """What the verdict stage adds to the summary, and its figures' inputs."""

    summary: dict[str, Any]
    claims: list[Claim]
    grid: list[dict[str, Any]]


def run_verdicts(
    scenarios: Mapping[str, Scenario],
    data: Mapping[str, Data],
    statuses: Mapping[str, str],
    bounds: Bounds,
    plan: Plan,
    tmp: Path,
    step: Callable[[str], None],
) -> VerdictResult:
    """Run the verdict stage (module docstring) and return its part of ``summary.json``.

    Parameters
    ----------
    scenarios : mapping of case id to Scenario
        The reproduction's cases (the nominal plant).
    data : mapping of case id to logged data
    statuses : mapping of case id to the run's status
    bounds : Bounds
        Theorem 4's model bounds (along the C1 run), for the grid.
    plan : Plan
    tmp : Path
        The output folder being written (``tuning/``, ``studies/`` and ``data/`` go there).
    step : callable(str)
        Progress.

    Returns
    -------
    VerdictResult
        ``summary`` has ``population``, ``claims``, ``baselines``, ``gamma_mu_sensitivity``
        and ``gamma_grid``.
    """
    pop = plan.population
    nominal = nominal_samples(data, pop.horizon)
    base = _baselines(scenarios, statuses, nominal, plan, tmp, step)
    items = _mc_scenarios(scenarios, pop, base)
    frames = run_population(
        items,
        horizon=pop.horizon,
        mus=dict.fromkeys(THETA_SETTINGS, MU_VALUES),
        on_setting=lambda sid, n: step(f"Monte Carlo: {sid} ({n} runs)"),
    )
    _write_mc_table(frames, pop, tmp / "data")
    samples = samples_of(frames) | {"C6_ideal": nominal["C6_ideal"]}
    step("running the k1 x k2 grid of gamma* (spacerobot study)")
    gains = {k: float(getattr(scenarios["C1"].controller, k)) for k in ("eta1", "eta2", "rho1")}
    grid = grid_rows(run_grid(tmp / "studies" / "gamma_grid", pop.horizon), bounds, gains)
    step("deciding the claims (bootstrap intervals) and the mu sensitivity")
    ctx = context(scenarios, pop)
    claims = evaluate_claims(samples, ctx, nominal, n_resamples=plan.n_resamples)
    summary = {
        "population": _population_entry(pop, frames),
        "claims": [c.to_dict() for c in claims],
        "baselines": baseline_summary(base, samples, plan.n_resamples),
        "gamma_mu_sensitivity": mu_sensitivity(data["C1"], samples, plan.n_resamples),
        "gamma_grid": {"horizon": pop.horizon, "bounds": "along the C1 run", "rows": grid},
    }
    return VerdictResult(summary, claims, grid)


def _population_entry(pop: Population, frames: Mapping[str, pd.DataFrame]) -> dict[str, Any]:
    return {
        "description": pop.describe(),
        "n": pop.n,
        "n_long": pop.n_long,
        "delta": pop.delta,
        "seed": pop.seed,
        "horizon": pop.horizon,
        "t_long": pop.t_long,
        "seeds": pop.seeds(),
        "runs": {sid: len(f) for sid, f in frames.items()},
        "failed": {sid: int((f["status"] != "success").sum()) for sid, f in frames.items()},
        "table": "data/montecarlo.parquet",
    }


__all__ += ["MC_SETTINGS", "THETA_SETTINGS", "VerdictResult", "baseline_summary", "context",
            "mu_sensitivity", "nominal_samples"]  # fmt: skip
