"""Baselines at a fair budget: plain backstepping, task-space PD and computed torque, tuned.

Each baseline's gains are chosen by the tuning engine (:func:`spacerobot.studies.tune.run_tune`,
what ``spacerobot tune`` runs: seeded differential evolution) to minimise the tracking metric
the claims use, ``rms_z1_5_10`` on C1, under the CNN-L2 law's own torque budget on C1: rms tau
and max |tau| no larger than the CNN law's. Every controller starts C1 from the same state (the
CNN law's matched joint rates), so the comparison changes only the controller. The tuning files
and their evaluations are written under ``OUT/tuning/<baseline>/`` (the tuning file beside it,
``OUT/tuning/<baseline>.toml``).

References
----------
Design specification, section 6; Zhang et al. (2015), section 4 (C1).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from spacerobot import dynamics
from spacerobot._errors import shown
from spacerobot.control.controllers import CNNL2Controller, ComputedTorque, Controller, TaskSpacePD
from spacerobot.simulation.scenario import InitialCondition, Scenario

__all__ = [
    "BASELINES",
    "CNN_NAME",
    "Baseline",
    "Budget",
    "Tuned",
    "Tuning",
    "controller_of",
    "matched_rates",
    "tune",
    "with_controller",
]

#: The paper's law, as named in the tables.
CNN_NAME = "cnn_l2"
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

LABELS = {CNN_NAME: "CNN-L2 (the paper's law)"} | {b.name: b.label for b in BASELINES}
#: Short names for summaries.
SHORT = {CNN_NAME: "CNN-L2", "backstepping": "plain backstepping", "pd": "task-space PD",
         "computed_torque": "computed torque"}  # fmt: skip


@dataclasses.dataclass(frozen=True)
class Tuning:
    """Differential-evolution settings of ``spacerobot tune``.

    Attributes
    ----------
    generations, population : int
        ``population`` candidates per gain and generation (a power of two with two gains keeps
        the Sobol start balanced).
    seed : int
    """

    generations: int
    population: int = 8
    seed: int = 0

    @property
    def evaluations(self) -> int:
        """Runs per baseline with two gains."""
        return 2 * self.population * (self.generations + 1)


@dataclasses.dataclass(frozen=True)
class Budget:
    """The torque budget: the CNN law's rms tau and max |tau| on C1 (N m)."""

    rms_tau: float
    max_abs_tau: float


@dataclasses.dataclass(frozen=True)
class Tuned:
    """A baseline's tuned gains and the tuning's outcome.

    Attributes
    ----------
    name : str
    gains : dict of str to float
    feasible : bool
        Whether some evaluation met the budget (else the defaults are kept).
    value : float
        The best objective (m); NaN when infeasible.
    evaluations : int
        Runs the tuning made.
    folder : str
        Where its files are, relative to the output folder.
    """

    name: str
    gains: dict[str, float]
    feasible: bool
    value: float
    evaluations: int
    folder: str


def matched_rates(s: Scenario) -> tuple[float, ...]:
    """The joint rates of the matched start of a scenario (spec 5.3), W_hat = 0, nominal model.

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
    if name in (CNN_NAME, "backstepping"):
        values: dict[str, Any] = {k: float(v) for k, v in gains.items()}
        return dataclasses.replace(CNNL2Controller(networks=name == CNN_NAME), **values)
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


def tune_file(
    baseline: Baseline, budget: Budget, rates: tuple[float, ...], horizon: float, tuning: Tuning
) -> dict[str, Any]:
    """The ``spacerobot tune`` file of a baseline (a dict to write as TOML).

    C1 (the paper's plant and tau_d) with the baseline controller, started from ``rates``,
    ``horizon`` seconds; objective ``rms_z1_5_10``; constraints rms_tau and max_abs_tau.
    """
    base = {
        "name": f"C1_{baseline.name}",
        "t_final": horizon,
        "disturbance": [{"type": "paper"}],
        "true_robot": {"uncertainty": "paper"},
        "controller": {"type": baseline.name},
        "initial_condition": {"kind": "explicit", "qd_m0": list(rates)},
        "outputs": {"log_theta": False},
    }
    return {
        "name": f"tune_{baseline.name}",
        "base": base,
        "objective": OBJECTIVE,
        "seed": tuning.seed,
        "generations": tuning.generations,
        "population": tuning.population,
        "parameters": {
            f"controller.{k}": {"low": lo, "high": hi, "log": True}
            for k, (lo, hi) in baseline.parameters.items()
        },
        "constraints": {"rms_tau": budget.rms_tau, "max_abs_tau": budget.max_abs_tau},
    }


def tune(
    baseline: Baseline,
    budget: Budget,
    rates: tuple[float, ...],
    horizon: float,
    tuning: Tuning,
    folder: Path,
    root: Path,
) -> Tuned:
    """Tune one baseline with ``spacerobot tune`` in ``folder`` (created; must not exist).

    Runs in this process (``workers = 1``): each generation's candidates go through
    ``simulate_batch`` in lockstep batches on numba's threads (no fork, no pickling, no
    second load of the kernels).

    Returns
    -------
    Tuned
        The best feasible gains; the controller's defaults (``feasible = False``) when no
        evaluation met the budget.
    """
    import tomli_w

    from spacerobot.studies.tune import run_tune

    folder.parent.mkdir(parents=True, exist_ok=True)
    path = folder.with_suffix(".toml")  # beside its results folder, which the run creates
    path.write_text(tomli_w.dumps(tune_file(baseline, budget, rates, horizon, tuning)))
    best = run_tune(path, folder, workers=1, progress=False)
    rel = str(folder.relative_to(root))
    m = best.get("metrics", {})
    within = bool(best.get("feasible")) and all(
        m.get(k) is not None and m[k] <= v for k, v in dataclasses.asdict(budget).items()
    )
    if not within:
        defaults = controller_of(baseline.name, {}).to_dict()
        gains = {k: float(defaults[k]) for k in baseline.parameters}
        return Tuned(baseline.name, gains, False, math.nan, tuning.evaluations, rel)
    gains = {k.split(".", 1)[1]: float(v) for k, v in best["params"].items()}
    return Tuned(baseline.name, gains, True, float(best["value"]), tuning.evaluations, rel)
