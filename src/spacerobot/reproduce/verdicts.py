"""The verdict stage of the reproduction: baselines, the Monte Carlo, the gamma* grid, the claims.

After the paper's cases have run, this stage

1. takes the paper's nominal plant numbers from those cases (cut at the Monte Carlo horizon);
2. sets the torque budget from the CNN law (the paper's gains) on a training set of plants,
   tunes every controller, CNN-L2 included, by one procedure on those plants
   (:mod:`spacerobot.reproduce.baselines`) and runs them on C1, C1 with the visible
   disturbance and C1 from rest;
3. runs every setting of the claims, and every controller from the matched start and from
   rest, over the Monte Carlo population (common random numbers, batched; plants disjoint from
   the training set);
4. runs the k1 x k2 grid through the studies engine and checks Theorem 4 on it;
5. measures the empirical L2 gain (:mod:`spacerobot.reproduce.empirical_gain`);
6. decides every claim (:mod:`spacerobot.reproduce.claims`, over several bootstrap seeds), its
   alternative readings (:mod:`spacerobot.reproduce.readings`), and the sensitivity of the L2
   claim and of gamma* to the ridge weight mu;
7. writes the Monte Carlo table (``data/montecarlo.parquet`` and ``.csv``); the figures are
   drawn from the returned summary and distributions (:mod:`spacerobot.reproduce.figures`).

References
----------
Design notes (``docs/design.md``), sections 3, 4 and 6.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping, Sequence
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
from spacerobot.reproduce.empirical_gain import CLAIM_SETTINGS, empirical_gains
from spacerobot.reproduce.evaluation import RIPPLE_F_MIN, RIPPLE_T_START
from spacerobot.reproduce.gamma_grid import K1_GRID, K2_GRID, grid_rows, run_grid
from spacerobot.reproduce.montecarlo import (
    MU_VALUES,
    Population,
    run_metrics,
    run_population,
    samples_of,
)
from spacerobot.reproduce.readings import evaluate_readings
from spacerobot.reproduce.rules import N_RESAMPLES, N_SEEDS, ClaimRule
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
#: The held-out plants from rest.
MC_REST = "MC_rest"
#: Per controller, the held-out settings from the matched start and from rest (the paper's
#: gains: the claims' own C1 and C1_rest).
START_SETTINGS = {"matched": (MC_CASE, "C1"), "rest": (MC_REST, "C1_rest")}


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
    n_seeds : int
        Bootstrap seeds over which a part's outcome must agree to be stable.
    l2_grid : bool
        The empirical L2 gain over the whole k1 x k2 grid (else for the L2 claim's gain
        settings only).
    implementation_plants : int
        The Monte Carlo plants (its first draws) of the implementation part (sampled-data
        control: the control period, the delay, the delay margin); 0 leaves it out.
    """

    population: Population
    tuning: bl.Tuning
    n_resamples: int = N_RESAMPLES
    n_seeds: int = N_SEEDS
    l2_grid: bool = True
    implementation_plants: int = 16


#: The full run: 100 plants, 30 of them also over the long horizon; 20 training plants.
FULL_PLAN = Plan(Population(n=100, n_long=30), bl.Tuning(generations=1, n_train=20))
#: The quick run: 30 plants, no long runs (the asymptotic claim is not decided), 5 training
#: plants and the tuning's first generation only, the empirical L2 gain at the L2 claim's
#: gain settings only.
QUICK_PLAN = Plan(
    Population(n=30, n_long=0), bl.Tuning(generations=0, n_train=5), l2_grid=False,
    implementation_plants=8,
)  # fmt: skip


def n_steps(plan: Plan) -> int:
    """Progress steps of :func:`run_verdicts`: budget, tuning, baseline runs, Monte Carlo,
    grid, empirical L2 gain, claims."""
    n_mc = len(MC_SETTINGS) + int(plan.population.n_long > 0) + 2 * len(bl.TUNED)
    n_imp = 2 * (1 + len(bl.BASELINES)) if plan.implementation_plants > 0 else 0
    return 1 + len(bl.TUNED) + 1 + n_mc + 1 + 1 + 1 + n_imp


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
    nominal: dict[str, dict[str, dict[str, Any]]]  # controller -> case -> metric -> value
    budget: bl.Budget
    rates: tuple[float, ...]
    cnn_gains: dict[str, float]
    train_seeds: list[int]


def _baseline_scenario(
    case: Scenario, name: str, gains: Mapping[str, float], rates: tuple[float, ...]
) -> Scenario:
    start = None if case.initial_condition.kind == "rest" else rates
    return bl.with_controller(case, bl.controller_of(name, gains), start)


def _on_plants(
    plants: Sequence[Any], name: str, gains: Mapping[str, float], rates: tuple[float, ...],
    horizon: float, case: str = "C1",
) -> list[Scenario]:  # fmt: skip
    """C1 (or ``case``) on each plant with the controller, from the common start."""
    return [
        _baseline_scenario(
            case_scenario(case, plant=p, t_final=horizon, log_theta=False), name, gains, rates
        )
        for p in plants
    ]


def _tune_all(
    scenarios: Mapping[str, Scenario],
    plan: Plan,
    tmp: Path,
    step: Callable[[str], None],
) -> tuple[dict[str, bl.Tuned], bl.Budget, tuple[float, ...], list[int]]:
    """The budget on the training plants, then every controller tuned there."""
    pop, tuning, horizon = plan.population, plan.tuning, plan.population.horizon
    rates = bl.matched_rates(scenarios["C1"])
    train = pop.training_plants(scenarios["C1"].robot, tuning.n_train)
    step(f"the torque budget: CNN-L2 (paper's gains) on {tuning.n_train} training plants")
    # the paper's gains from the common start, exactly as the candidates run
    cnn = _on_plants(train, bl.CNN_NAME, gains_of(scenarios["C1"]), rates, horizon)
    budget = bl.budget_of(bl.run_rows(simulate_batch(cnn), horizon))
    tuned = {}
    for b in bl.TUNED:
        step(
            f"tuning {b.name} ({tuning.evaluations} candidates x {tuning.n_train} training plants)"
        )
        tuned[b.name] = bl.tune(
            b,
            functools.partial(_on_plants, train, b.name, rates=rates, horizon=horizon),
            budget, tuning, tmp / "tuning", tmp, horizon=horizon, simulate=simulate_batch,
        )  # fmt: skip
    return tuned, budget, rates, pop.training_seeds(tuning.n_train)


def _baselines(
    scenarios: Mapping[str, Scenario],
    statuses: Mapping[str, str],
    nominal: Mapping[str, Mapping[str, Array]],
    plan: Plan,
    tmp: Path,
    step: Callable[[str], None],
) -> _BaselineRuns:
    horizon = plan.population.horizon
    tuned, budget, rates, seeds = _tune_all(scenarios, plan, tmp, step)
    step("running the tuned controllers on C1, C1_visible and C1_rest")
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
    return _BaselineRuns(tuned, table, budget, rates, gains_of(scenarios["C1"]), seeds)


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
    if pop.n_long:
        out["C6_long"] = [
            case_scenario("C6_long", plant=p, t_long=pop.t_long, log_theta=False)
            for p in plants[: pop.n_long]
        ]
    for name, t in base.tuned.items():
        out[f"{MC_CASE}:{name}"] = _on_plants(plants, name, t.gains, base.rates, pop.horizon)
        out[f"{MC_REST}:{name}"] = _on_plants(
            plants, name, t.gains, base.rates, pop.horizon, case="C1_rest"
        )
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
    c1: Data,
    samples: Mapping[str, Mapping[str, Array]],
    n_resamples: int,
    n_seeds: int = N_SEEDS,
) -> dict[str, Any]:
    """gamma* of the nominal C1 run and the L2 claim's estimates over the population, per mu.

    Returns
    -------
    dict
        ``mu`` (the values), ``main_mu``, ``C1`` (per mu and window: gamma*_LS for both
        outputs and ||W_i*||_F^2), ``C1_spread`` (max / min over mu of each gamma* of C1),
        ``l2`` (per mu: the L2 claim's verdict and its tests' estimates, intervals, outcomes
        and stability over ``n_seeds`` bootstrap seeds, decided as the claims are).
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
        seeds = rule.seed_outcomes(samples, n_resamples=n_resamples, n_seeds=n_seeds)
        d = rule.decide(est, unstable=[k for k, v in seeds.items() if len(set(v)) > 1])
        tests = {
            t.id: est[t.id].to_dict()
            | {"outcome": d.checks[t.id], "stable": t.id not in d.unstable}
            for t in rule.checks
        }
        l2.append({"mu": mu, "verdict": d.verdict, "tests": tests})
    return {"mu": list(MU_VALUES), "main_mu": 1e-3, "C1": rows, "C1_spread": spread, "l2": l2}


# ---- the baselines' summary -------------------------------------------------------------------


def _mc_ratio(
    samples: Mapping[str, Mapping[str, Array]], setting: str, ref: str, metric: str,
    n_resamples: int,
) -> dict[str, Any]:  # fmt: skip
    q = paired_quantity(samples[setting][metric], samples[ref][metric], "ratio")
    return bootstrap_estimate(
        q, n_resamples=n_resamples, seed=seed_of(f"baseline.{setting}.{metric}")
    ).to_dict()


def _mc_medians(x: Mapping[str, Array]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k in _BASELINE_METRICS:
        v = x[k][np.isfinite(x[k])]
        out[k] = float(np.median(v)) if v.size else None
    bad = int(np.count_nonzero(~np.isfinite(x["rms_z1_5_10"])))
    out["status"] = "success" if bad == 0 else f"{bad} of {x['rms_z1_5_10'].size} runs failed"
    return out


def _setting(name: str, start: str) -> str:
    """The Monte Carlo setting of a controller from a start ("matched" or "rest")."""
    tag, paper = START_SETTINGS[start]
    return paper if name == bl.CNN_NAME else f"{tag}:{name}"


def _held_out(samples: Mapping[str, Mapping[str, Array]], name: str, start: str) -> dict[str, Any]:
    """The 95th percentiles of rms tau and max |tau| over the held-out plants, against the
    CNN law's with the paper's gains on the same plants and start."""
    mine, ref = samples[_setting(name, start)], samples[_setting(bl.CNN_NAME, start)]
    out: dict[str, Any] = {}
    within = True
    for k in ("rms_tau", "max_abs_tau"):
        v, r = bl.p95(mine[k]), bl.p95(ref[k])
        out[f"p95_{k}"], out[f"cnn_l2_p95_{k}"] = _opt(v), _opt(r)
        within = within and math.isfinite(v) and math.isfinite(r) and v <= r * (1 + 1e-9)
    return out | {"within": bool(within)}


def _controller_entry(
    base: _BaselineRuns, name: str, samples: Mapping[str, Mapping[str, Array]], n_resamples: int
) -> dict[str, Any]:
    entry: dict[str, Any] = {"label": bl.LABELS[name], "short": bl.SHORT[name],
                             "cases": dict(base.nominal[name])}  # fmt: skip
    for start, case in (("matched", MC_CASE), ("rest", MC_REST)):
        entry["cases"][case] = _mc_medians(samples[_setting(name, start)])
        if name != bl.CNN_NAME:
            entry["cases"][case]["ratio_to_cnn_l2"] = _mc_ratio(
                samples, _setting(name, start), _setting(bl.CNN_NAME, start), "rms_z1_5_10",
                n_resamples,
            )  # fmt: skip
    if name == bl.CNN_NAME:
        entry["gains"], entry["tuning"] = dict(base.cnn_gains), None
    else:
        t = base.tuned[name]
        entry["gains"] = t.gains
        entry["tuning"] = dataclasses.asdict(t) | {"objective": bl.OBJECTIVE}
    entry["held_out"] = {s: _held_out(samples, name, s) for s in START_SETTINGS}
    entry["budget_held"] = entry["held_out"]["matched"]["within"]
    c1 = base.nominal[name]["C1"]
    entry["within_budget_C1"] = bool(
        c1["rms_tau"] is not None
        and c1["max_abs_tau"] is not None
        and c1["rms_tau"] <= base.nominal[bl.CNN_NAME]["C1"]["rms_tau"] * (1 + 1e-9)
        and c1["max_abs_tau"] <= base.nominal[bl.CNN_NAME]["C1"]["max_abs_tau"] * (1 + 1e-9)
    )
    return entry


def baseline_summary(
    base: _BaselineRuns,
    samples: Mapping[str, Mapping[str, Array]],
    pop: Population,
    n_resamples: int,
) -> dict[str, Any]:
    """``baselines`` of summary.json: the training and held-out plants, the budget, and per
    controller its gains, tuning, metrics per case and whether the budget held."""
    controllers = {
        name: _controller_entry(base, name, samples, n_resamples)
        for name in (bl.CNN_NAME, *base.tuned)
    }
    held = pop.seeds()
    return {
        "objective": bl.OBJECTIVE,
        "budget": dataclasses.asdict(base.budget),
        "budget_rule": "p95 over the training plants of rms_tau and of max_abs_tau of CNN-L2 "
        "with the paper's gains on C1 (matched start)",
        "training": {"n": len(base.train_seeds), "seeds": base.train_seeds},
        "held_out": {"n": len(held), "seeds": held},
        "disjoint": not set(base.train_seeds) & set(held),
        "start_rates": list(base.rates),
        "cases": [*BASELINE_CASES, MC_CASE, MC_REST],
        "controllers": controllers,
        "winners": _winners(controllers),
    }


def _winners(controllers: Mapping[str, Any]) -> dict[str, str | None]:
    out: dict[str, str | None] = {}
    for case in (*BASELINE_CASES, MC_CASE, MC_REST):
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
    """What the verdict stage adds to the summary, and its figures' inputs.

    Attributes
    ----------
    summary : dict
    claims : list of Claim
    grid : list of dict
    distributions : dict of claim id to (dict of part id to Distribution)
        Each part's per-plant quantity, for the claim panels.
    """

    summary: dict[str, Any]
    claims: list[Claim]
    grid: list[dict[str, Any]]
    distributions: dict[str, dict[str, Distribution]] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass(frozen=True)
class Distribution:
    """A part's paired quantity per Monte Carlo plant, and on the nominal plant.

    Attributes
    ----------
    values : ndarray, shape (n,)
        In the part's display unit (NaN: undefined for that plant).
    nominal : float
        The nominal plant's value, display unit (NaN: none).
    scale : float
        Display unit per unit of the quantity (the estimate and interval in summary.json are
        in the quantity's own unit).
    unit : str
        The display unit ("" for a pure number).
    """

    values: Array
    nominal: float
    scale: float = 1.0
    unit: str = ""


def distributions(
    claims: Sequence[Claim],
    samples: Mapping[str, Mapping[str, Array]],
    nominal: Mapping[str, Mapping[str, Array]],
) -> dict[str, dict[str, Distribution]]:
    """Each claim's parts' quantities per plant, scaled to display units."""
    out: dict[str, dict[str, Distribution]] = {}
    for c in claims:
        parts = {}
        for t in c.rule.checks:
            nom = t.quantity_of(nominal) if t.setting in nominal else np.array([math.nan])
            parts[t.id] = Distribution(
                t.scale * t.quantity_of(samples), t.scale * float(nom[0]), t.scale, t.unit
            )
        out[c.id] = parts
    return out


def _gain_samples(gains: Mapping[str, Any]) -> dict[str, dict[str, Array]]:
    """The empirical L2 gains of the L2 claim's settings, as one-value samples."""
    out: dict[str, dict[str, Array]] = {}
    for r in gains["settings"]:
        if r["case"] is None or r["z1z2"] is None:
            continue
        out[r["case"]] = {
            "empirical_l2_gain": np.array([r["z1z2"]["gain"]]),
            "empirical_l2_gain_z1": np.array([r["z1"]["gain"]]),
        }
    return out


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
        ``summary`` has ``population``, ``claims`` (each with its ``alternative_readings``
        where it has some), ``baselines``, ``gamma_mu_sensitivity``, ``gamma_grid``,
        ``empirical_l2_gain`` and ``bootstrap``.
    """
    pop = plan.population
    clock = _Clock()
    nominal = nominal_samples(data, pop.horizon)
    base = _baselines(scenarios, statuses, nominal, plan, tmp, step)
    clock.lap("budget, tuning and nominal runs of every controller")
    items = _mc_scenarios(scenarios, pop, base)
    frames = run_population(
        items,
        horizon=pop.horizon,
        mus=dict.fromkeys(THETA_SETTINGS, MU_VALUES),
        on_setting=lambda sid, n: step(f"Monte Carlo: {sid} ({n} runs)"),
    )
    _write_mc_table(frames, pop, tmp / "data")
    clock.lap("Monte Carlo")
    samples = samples_of(frames) | {"C6_ideal": nominal["C6_ideal"]}
    samples.setdefault("C6_long", {"decay_ratio": np.array([])})  # no long runs (quick mode)
    step("running the k1 x k2 grid of gamma* (spacerobot study)")
    gains = {k: float(getattr(scenarios["C1"].controller, k)) for k in ("eta1", "eta2", "rho1")}
    grid = grid_rows(run_grid(tmp / "studies" / "gamma_grid", pop.horizon), bounds, gains)
    clock.lap("gamma* grid")
    settings = (
        [(k1, k2) for k1 in K1_GRID for k2 in K2_GRID]
        if plan.l2_grid
        else list(CLAIM_SETTINGS.values())
    )
    step(f"the empirical L2 gain at {len(settings)} gain settings")
    l2 = empirical_gains(settings, pop.horizon, grid) | {"grid": plan.l2_grid}
    clock.lap("empirical L2 gain")
    step("deciding the claims (bootstrap intervals over the seeds) and the mu sensitivity")
    ctx = context(scenarios, pop)
    nb = plan.n_resamples, plan.n_seeds
    claims = evaluate_claims(samples, ctx, nominal, n_resamples=nb[0], n_seeds=nb[1])
    readings = evaluate_readings(
        samples, ctx, nominal, _gain_samples(l2), n_resamples=nb[0], n_seeds=nb[1]
    )
    entries = [c.to_dict() for c in claims]
    for e in entries:
        if e["id"] in readings:
            e["alternative_readings"] = readings[e["id"]]
    clock.lap("claims and alternative readings (bootstrap over the seeds)")
    imp = _implementation(scenarios, pop, base, plan, ctx, step)
    clock.lap("implementation (control period, delay, delay margin)")
    summary = {
        "population": _population_entry(pop, frames),
        "claims": entries,
        "baselines": baseline_summary(base, samples, pop, plan.n_resamples),
        "gamma_mu_sensitivity": mu_sensitivity(data["C1"], samples, *nb),
        "gamma_grid": {"horizon": pop.horizon, "bounds": "along the C1 run", "rows": grid},
        "empirical_l2_gain": l2,
        "bootstrap": _bootstrap_entry(plan),
    }
    if imp is not None:
        summary["implementation"] = imp
    clock.lap("baselines' summary and mu sensitivity")
    summary["stage_times_s"] = clock.laps
    return VerdictResult(summary, claims, grid, distributions(claims, samples, nominal))


def _implementation(
    scenarios: Mapping[str, Scenario], pop: Population, base: _BaselineRuns, plan: Plan,
    ctx: Context, step: Callable[[str], None],
) -> dict[str, Any] | None:  # fmt: skip
    """The implementation part (:mod:`spacerobot.reproduce.implementation`): CNN-L2 with the
    paper's gains and the tuned baselines on the first plants of the population."""
    from spacerobot.reproduce.implementation import implementation

    if plan.implementation_plants <= 0:
        return None
    plants = pop.plants(scenarios["C1"].robot)[: plan.implementation_plants]
    gains = {bl.CNN_NAME: base.cnn_gains} | {b.name: base.tuned[b.name].gains for b in bl.BASELINES}

    def on_plants(name: str, g: Mapping[str, float]) -> list[Scenario]:
        return _on_plants(plants, name, g, base.rates, pop.horizon)

    return implementation(on_plants, gains, pop.horizon, ctx, step, n_resamples=plan.n_resamples)


class _Clock:
    """Wall time of each part of the stage (s), for ``summary.json``'s run info."""

    def __init__(self) -> None:
        import time

        self._now = time.perf_counter
        self._t = self._now()
        self.laps: dict[str, float] = {}

    def lap(self, name: str) -> None:
        t = self._now()
        self.laps[name] = t - self._t
        self._t = t


def _bootstrap_entry(plan: Plan) -> dict[str, Any]:
    return {
        "n_resamples": plan.n_resamples,
        "n_seeds": plan.n_seeds,
        "seeds": f"seed_of('<claim>.<part>', 2015 + k), k = 0 (recorded) .. {plan.n_seeds - 1}",
        "unstable_rule": "a part whose outcome differs between the seeds is decided as "
        "inconclusive",
    }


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


__all__ += ["MC_SETTINGS", "THETA_SETTINGS", "Distribution", "VerdictResult", "baseline_summary",
            "context", "distributions", "mu_sensitivity", "nominal_samples"]  # fmt: skip
