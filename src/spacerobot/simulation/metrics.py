"""Metrics of a finished closed-loop run: tracking, effort, weights, invariants and gamma*.

The simulator calls :func:`scenario_metrics` on every result, so studies get the same names as
the reproduction (``rms_z1_5_10``, ``settling_time_5mm``, ``convergence_time_10pct``,
``gamma_star_ls``, ``momentum_drift``, ...).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from spacerobot import dynamics
from spacerobot.analysis.gamma import gamma_star
from spacerobot.analysis.metrics import METRIC_KEYS, tracking_metrics

if TYPE_CHECKING:
    from spacerobot.simulation.closed_loop import SimulationResult

__all__ = ["scenario_metrics"]

_GAMMA_KEYS = ("gamma_star_ls", "gamma_star_resid", "gamma_star_taud", "gamma_star_ls_z1")


def scenario_metrics(result: SimulationResult) -> dict[str, Any]:
    """All metrics of a run (None where undefined, e.g. a window the run never reached).

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    dict
        :func:`~spacerobot.analysis.metrics.tracking_metrics` keys, plus ``gamma_star_ls``,
        ``gamma_star_resid``, ``gamma_star_taud`` (lambda = 1, mu = 1e-3, over the whole run),
        ``gamma_star_ls_z1`` (the ls variant with y = z1 alone), ``gamma_mu``, ``final_time``
        and ``status``.
    """
    d = result.data
    s = result.scenario
    if d["t"].size < 2:
        undefined: dict[str, Any] = dict.fromkeys(METRIC_KEYS)
        undefined.update(dict.fromkeys(_GAMMA_KEYS))
        undefined["final_time"] = float(d["t"][-1]) if d["t"].size else 0.0
        undefined["status"] = result.status
        return undefined
    P, L = dynamics.momentum(s.true_robot, d["q"], d["qd"])
    metrics: dict[str, Any] = tracking_metrics(
        d["t"], d["z1"], d["tau"],
        W1_fro=d["W1_fro"], W2_fro=d["W2_fro"],
        linear_momentum=P, angular_momentum=L,
        com=dynamics.center_of_mass(s.true_robot, d["q"]),
    )  # fmt: skip
    metrics.update(_gamma(result))
    metrics["final_time"] = float(d["t"][-1])
    metrics["status"] = result.status
    return metrics


def _gamma(result: SimulationResult) -> dict[str, Any]:
    d = result.data
    if "theta" not in d or not np.all(np.isfinite(d["theta"])):
        return dict.fromkeys(_GAMMA_KEYS)
    rep = gamma_star(
        d["t"], d["z1"], d["z2"], d["tau_d"], d["theta"], d["f1"], d["f2"],
        d["f1_hat"], d["f2_hat"],
    )  # fmt: skip
    return {
        "gamma_star_ls": rep.ls,
        "gamma_star_resid": rep.resid,
        "gamma_star_taud": rep.taud,
        "gamma_star_ls_z1": rep.ls_z1,
        "gamma_mu": rep.mu,
        "W1_ls_fro2": rep.W1_ls_fro2,
        "W2_ls_fro2": rep.W2_ls_fro2,
    }
