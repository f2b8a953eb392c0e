"""The Monte Carlo population of the verdicts: random plants, common random numbers, batched runs.

Every claim is decided over the same ``n`` plants: draw j scales each mass and inertia of the
nominal robot by independent U(1 - delta, 1 + delta) factors, seeded by
``SeedSequence(seed).spawn(n)[j]`` exactly as ``spacerobot study`` seeds its draws (with
``true_robot.uncertainty = "random"``), and draw j is the same plant in every setting, so each
comparison is paired. The runs go through
:func:`~spacerobot.simulate_batch` a block at a time, and each result is
reduced at once to one row of metrics (:func:`run_metrics`), so memory stays bounded.

Glossary
--------
horizon     : length of the Monte Carlo runs (s); metrics over [5, 10] s need 10 s.
|z1(0)|     : the initial position error norm (m).
overshoot   : the peak of |z1| after the transient (from the first time |z1| <= 10 % of
              |z1(0)|), at least 10 % of |z1(0)|; ``overshoot_rel`` = overshoot / |z1(0)|.
n_overshoots: local maxima of |z1| above ``OVERSHOOT_LEVEL`` |z1(0)| after the transient.
decay_ratio : rms |z1| over the last 10 s / rms |z1| on [5, 10] s (runs of at least 20 s).

References
----------
Design notes (``docs/design.md``), sections 2.7 (the "random" preset) and 6.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from spacerobot.analysis import count_overshoots, first_crossing, gamma_star, tracking_metrics
from spacerobot.reproduce.claims import OVERSHOOT_LEVEL
from spacerobot.reproduce.evaluation import growth, ripple, window_rms
from spacerobot.simulation.result import SimulationResult
from spacerobot.simulation.runner import simulate_batch
from spacerobot.simulation.scenario import Scenario
from spacerobot.uncertainty import true_robot

if TYPE_CHECKING:
    from spacerobot import PlanarRobot

__all__ = [
    "MU_VALUES",
    "Population",
    "run_metrics",
    "run_population",
    "truncate",
]

Array = NDArray[np.float64]

#: Ridge weights of the gamma* sensitivity (design notes section 3: 1e-3 is the default).
MU_VALUES = (1e-4, 1e-3, 1e-2, 1e-1)
#: Scenarios per batched call (bounds the logged data held at once).
BLOCK = 32


@dataclasses.dataclass(frozen=True)
class Population:
    """The Monte Carlo population of plants.

    Attributes
    ----------
    n : int
        Plants (draws).
    n_long : int
        The first ``n_long`` plants also run the long horizon (asymptotic claim); 0: none.
    delta : float
        Relative half-width of the mass and inertia factors.
    seed : int
        Root of ``numpy.random.SeedSequence(seed).spawn(n)``.
    horizon : float
        Length of the runs, s.
    t_long : float
        Length of the long runs, s.
    """

    n: int
    n_long: int
    delta: float = 0.3
    seed: int = 2015
    horizon: float = 10.0
    t_long: float = 60.0

    def __post_init__(self) -> None:
        if not 0 <= self.n_long <= self.n:
            raise ValueError(f"n_long: must lie in 0..n = {self.n}, got {self.n_long}")

    def seeds(self) -> list[int]:
        """The plant seeds, as ``spacerobot study`` derives a run's seed from its draw."""
        children = np.random.SeedSequence(self.seed).spawn(self.n)
        return [int(c.generate_state(1, dtype=np.uint32)[0]) for c in children]

    def plants(self, nominal: PlanarRobot) -> list[PlanarRobot]:
        """The true robots, draw by draw (the "random" preset of design notes section 2.7)."""
        return [true_robot(nominal, "random", delta=self.delta, seed=s) for s in self.seeds()]

    def training_seeds(self, n_train: int) -> list[int]:
        """Seeds of a training set disjoint from the population: draws ``n .. n + n_train - 1``
        of the same seed sequence (``spacerobot study`` with ``n + n_train`` replicates)."""
        children = np.random.SeedSequence(self.seed).spawn(self.n + n_train)[self.n :]
        return [int(c.generate_state(1, dtype=np.uint32)[0]) for c in children]

    def training_plants(self, nominal: PlanarRobot, n_train: int) -> list[PlanarRobot]:
        """The training set's true robots (see :meth:`training_seeds`)."""
        return [
            true_robot(nominal, "random", delta=self.delta, seed=s)
            for s in self.training_seeds(n_train)
        ]

    def describe(self) -> str:
        """One phrase for the report."""
        lo, hi = 1 - self.delta, 1 + self.delta
        return (
            f"{self.n} random plants (every mass and inertia x U({lo:g}, {hi:g}), seeds from "
            f"SeedSequence({self.seed})), {self.horizon:g}-s runs"
        )


def truncate(data: Mapping[str, Array], t_end: float) -> dict[str, Array]:
    """The logged samples with ``t <= t_end`` (a run cut at t_end, as a shorter run gives)."""
    m = data["t"] <= t_end + 1e-9
    return {k: v[m] for k, v in data.items()}


def _gammas(d: Mapping[str, Array], mus: Sequence[float]) -> dict[str, float]:
    out: dict[str, float] = {}
    for mu in mus:
        rep = gamma_star(
            d["t"], d["z1"], d["z2"], d["tau_d"], d["theta"], d["f1"], d["f2"],
            d["f1_hat"], d["f2_hat"], mu=mu,
        )  # fmt: skip
        tag = "" if mu == 1e-3 else f"_mu{mu:g}"
        out[f"gamma_star_ls{tag}"] = _f(rep.ls)
        out[f"gamma_star_ls_z1{tag}"] = _f(rep.ls_z1)
        if mu == 1e-3:
            out["W1_ls_fro2"], out["W2_ls_fro2"] = rep.W1_ls_fro2, rep.W2_ls_fro2
    return out


def _f(x: float | None) -> float:
    return math.nan if x is None else float(x)


def run_metrics(
    data: Mapping[str, Array], *, horizon: float, mus: Sequence[float] = ()
) -> dict[str, float]:
    """The per-run metrics of the verdicts (module glossary), from one run's logged data.

    Parameters
    ----------
    data : mapping of str to ndarray
        ``SimulationResult.data`` of a successful run.
    horizon : float
        Metrics other than ``decay_ratio`` use the samples up to this time (s).
    mus : sequence of float
        Ridge weights of gamma*_LS (needs the logged basis ``theta``); 1e-3 gives
        ``gamma_star_ls`` and ``gamma_star_ls_z1``, others ``gamma_star_ls_mu<mu>`` ...

    Returns
    -------
    dict of str to float
        NaN where undefined; ``settling_time_5mm`` is the horizon when the run never settled.
    """
    full, d = data, truncate(data, horizon)
    t, z1 = d["t"], d["z1"]
    e = np.linalg.norm(z1, axis=1)
    tm = tracking_metrics(t, z1, d["tau"])
    t_conv = tm["convergence_time_10pct"]
    row = {k: _f(tm[k]) for k in ("rms_z1_5_10", "convergence_time_10pct", "overshoot",
                                   "rms_tau", "max_abs_tau", "iae_z1", "max_abs_z1_after_5")}  # fmt: skip
    settled = tm["settling_time_5mm"]
    row["settled"] = float(settled is not None)
    row["settling_time_5mm"] = float(t[-1]) if settled is None else float(settled)
    row["overshoot_rel"] = row["overshoot"] / float(e[0])
    row["n_overshoots"] = (
        math.nan
        if t_conv is None
        else float(count_overshoots(t, e, OVERSHOOT_LEVEL * e[0], t_conv))
    )
    row["time_to_1e"] = _f(first_crossing(t, e, e[0] / math.e))
    growths = [growth(t, d[k]) for k in ("W1_fro", "W2_fro")]
    known = [g for g in growths if g is not None]
    row["weight_growth"] = max(known) if known else math.nan
    row["ripple_z1dot_rms"] = _f(ripple(t, d["xdot"] - d["xd_dot"])[0])
    if "theta" in d and mus:
        row |= _gammas(d, mus)
    tf = float(full["t"][-1])
    ef = np.linalg.norm(full["z1"], axis=1)
    late = window_rms(full["t"], ef, tf - 10.0, tf) if tf >= 20.0 - 1e-9 else None
    row["decay_ratio"] = math.nan if late is None else late / row["rms_z1_5_10"]
    return row


def _row(result: SimulationResult, horizon: float, mus: Sequence[float]) -> dict[str, Any]:
    out: dict[str, Any] = {"status": result.status}
    if result.ok:
        out |= run_metrics(result.data, horizon=horizon, mus=mus)
    return out


def run_population(
    scenarios: Mapping[str, Sequence[Scenario]],
    *,
    horizon: float,
    mus: Mapping[str, Sequence[float]] | None = None,
    on_setting: Callable[[str, int], None] | None = None,
) -> dict[str, pd.DataFrame]:
    """Simulate every setting's runs in batches and reduce each run to its metrics.

    Parameters
    ----------
    scenarios : mapping of setting id to sequence of Scenario
        Draw j at position j.
    horizon : float
        Metrics window end (s), see :func:`run_metrics`.
    mus : mapping of setting id to ridge weights, optional
        The settings whose gamma* is wanted (their scenarios must log ``theta``).
    on_setting : callable(setting, n_runs), optional
        Called before each setting runs (progress).

    Returns
    -------
    dict of setting id to pandas.DataFrame
        One row per draw (index = draw), a ``status`` column and the metrics (NaN for a failed
        run).
    """
    out = {}
    for sid, items in scenarios.items():
        if on_setting is not None:
            on_setting(sid, len(items))
        want = (mus or {}).get(sid, ())
        rows: list[dict[str, Any]] = []
        for start in range(0, len(items), BLOCK):
            block = list(items[start : start + BLOCK])
            rows += [_row(r, horizon, want) for r in simulate_batch(block)]
        out[sid] = pd.DataFrame.from_records(rows)
    return out


def samples_of(frames: Mapping[str, pd.DataFrame]) -> dict[str, dict[str, Array]]:
    """Per setting, each metric column as a float array (draw j at position j)."""
    return {
        sid: {c: f[c].to_numpy(dtype=float) for c in f.columns if c != "status"}
        for sid, f in frames.items()
    }


__all__ += ["BLOCK", "samples_of"]
