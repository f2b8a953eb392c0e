"""The empirical L2 gain of the CNN-L2 closed loop: the worst ratio ||z||_2 / ||tau_d||_2.

gamma* (eq. 32) is an energy ratio for the one disturbance signal of a run, with eps from a
fitted residual; the paper's claim is about the worst case over disturbances. This stage runs
C1 (the paper's plant, matched start) at each gain setting with every disturbance of one set,
all of the same energy ``||tau_d||_2`` as the paper's tau_d over the horizon:

* a sinusoid on each joint at each of ``FREQUENCIES`` (12, log-spaced from 0.01 to 10 rad/s);
* a step on each joint from t = 0;
* ``NOISE_SEEDS`` seeded Gaussian noises on both joints, zero-order held for ``NOISE_HOLD``
  (band-limited: the hold's spectrum is 3 dB down at 2.78 / NOISE_HOLD = 9.3 rad/s);

and measures, by :func:`spacerobot.analysis.l2_gain.empirical_l2_gain`, the worst ratio of the
output the disturbance causes (the run minus the same run without tau_d) to the disturbance,
for y = [z1; z2] (lambda = 1, as gamma*) and for y = z1. It is a lower bound of the closed
loop's L2 gain over the horizon at that energy (the loop is nonlinear: another energy may give
another gain). The runs go through ``spacerobot.simulate_batch`` (the planar lockstep kernel).

References
----------
Zhang et al. (2015), eq. (31) and Theorem 4; design notes (``docs/design.md``) section 3.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

import spacerobot as sr
from spacerobot.analysis.l2_gain import Response, empirical_l2_gain
from spacerobot.control.controllers import CNNL2Controller
from spacerobot.disturbances import Disturbance, Noise, PaperDisturbance, Sinusoid, Step, Sum
from spacerobot.reproduce.cases import case_scenario

__all__ = [
    "CLAIM_SETTINGS",
    "FREQUENCIES",
    "NOISE_HOLD",
    "NOISE_SEEDS",
    "disturbance_set",
    "empirical_gains",
    "energy",
    "scaled",
]

Array = NDArray[np.float64]

#: Sinusoid frequencies (rad/s): 12, log-spaced over three decades.
FREQUENCIES = tuple(float(f) for f in np.geomspace(0.01, 10.0, 12))
#: Seeds of the band-limited noises.
NOISE_SEEDS = (1, 2, 3)
#: Hold time of the noise (s).
NOISE_HOLD = 0.3
#: The L2 claim's gain settings: case id -> (k1, k2).
CLAIM_SETTINGS = {"C1": (10.0, 5.0), "C3": (15.0, 5.0), "C4": (10.0, 50.0)}
#: Runs per block of gain settings (bounds the logged data held at once).
BLOCK_SETTINGS = 4


def energy(d: Disturbance | None, t: Array, n_joints: int) -> float:
    """``||tau_d||_2`` over the samples t (trapezoid), N m s^(1/2)."""
    if d is None:
        return 0.0
    w = d.evaluate(t, n_joints)
    return float(math.sqrt(np.trapezoid(np.sum(w**2, axis=1), t)))


def scaled(d: Disturbance, c: float) -> Disturbance:
    """The disturbance times c (its amplitude, magnitude or standard deviation scaled)."""
    if isinstance(d, Sinusoid | PaperDisturbance):
        return dataclasses.replace(d, amplitude=c * d.amplitude)
    if isinstance(d, Step):
        return dataclasses.replace(d, magnitude=c * d.magnitude)
    if isinstance(d, Noise):
        std = d.std
        return dataclasses.replace(
            d, std=c * std if isinstance(std, float) else tuple(c * v for v in std)
        )
    if isinstance(d, Sum):
        return Sum(tuple(scaled(x, c) for x in d.terms))
    raise TypeError(f"disturbance: cannot scale a {type(d).__name__}")


def disturbance_set(target: float, t: Array, n_joints: int) -> tuple[list[Disturbance], list[str]]:
    """The set (module docstring), each scaled to ``||tau_d||_2 = target`` over t.

    Returns
    -------
    disturbances : list of Disturbance
    labels : list of str
        "sinusoid, joint 1, 0.01 rad/s", "step, joint 2", "noise, seed 1 (hold 0.3 s)".
    """
    raw: list[tuple[Disturbance, str]] = [
        (Sinusoid(j, 1.0, f), f"sinusoid, joint {j + 1}, {f:.3g} rad/s")
        for j in range(n_joints)
        for f in FREQUENCIES
    ]
    raw += [(Step(j, 0.0, 1.0), f"step, joint {j + 1}") for j in range(n_joints)]
    raw += [
        (Noise(1.0, sample_time=NOISE_HOLD, seed=s), f"noise, seed {s} (hold {NOISE_HOLD:g} s)")
        for s in NOISE_SEEDS
    ]
    out = [scaled(d, target / energy(d, t, n_joints)) for d, _ in raw]
    return out, [label for _, label in raw]


def _scenario(k1: float, k2: float, d: Disturbance | None, horizon: float) -> Any:
    s = case_scenario("C1", t_final=horizon, log_theta=False)
    if not isinstance(s.controller, CNNL2Controller):
        raise TypeError(f"C1: expected the CNN-L2 law, got {type(s.controller).__name__}")
    ctrl = dataclasses.replace(s.controller, k1=k1, k2=k2)
    return dataclasses.replace(s, controller=ctrl, disturbance=d, name=f"C1_k1_{k1:g}_k2_{k2:g}")


def _response(r: Any, outputs: Sequence[str]) -> Response:
    d = r.data
    return d["t"], np.hstack([d[k] for k in outputs]), d["tau_d"]


def _gains_of_block(
    settings: Sequence[tuple[float, float]],
    ds: Sequence[Disturbance],
    labels: Sequence[str],
    horizon: float,
) -> list[dict[str, Any]]:
    """Run one block of gain settings with every disturbance, and each one's worst ratios."""
    asked: list[Disturbance | None] = [None, *ds]
    runs = sr.simulate_batch([_scenario(k1, k2, d, horizon) for k1, k2 in settings for d in asked])
    out = []
    for i, (k1, k2) in enumerate(settings):
        mine = runs[i * len(asked) : (i + 1) * len(asked)]
        bad = [r for r in mine if not r.ok]
        row: dict[str, Any] = {"k1": k1, "k2": k2, "failed_runs": len(bad)}
        for key, outputs in (("z1z2", ("z1", "z2")), ("z1", ("z1",))):
            if bad:
                row[key] = None
                continue
            sim = _cached([_response(r, outputs) for r in mine])
            g = empirical_l2_gain(sim, list(ds), labels=list(labels))
            row[key] = g.to_dict() | {"worst_disturbance": ds[g.worst].to_dict()}
        out.append(row)
    return out


def _cached(responses: list[Response]) -> Callable[[Sequence[Any]], list[Response]]:
    """A ``simulate`` that hands back responses already run, in order."""

    def simulate(asked: Sequence[Any]) -> list[Response]:
        if len(asked) != len(responses):
            raise ValueError(f"expected {len(responses)} disturbances, got {len(asked)}")
        return list(responses)

    return simulate


def empirical_gains(
    settings: Sequence[tuple[float, float]],
    horizon: float,
    grid_rows: Sequence[Mapping[str, Any]] = (),
) -> dict[str, Any]:
    """``empirical_l2_gain`` of summary.json: the worst-case ratio at each gain setting.

    Parameters
    ----------
    settings : sequence of (k1, k2)
        The gain settings (the L2 claim's, or the whole grid).
    horizon : float
        Length of the runs (s).
    grid_rows : sequence of mapping, optional
        The gamma* grid's rows (:func:`spacerobot.reproduce.gamma_grid.grid_rows`): gamma*_LS
        and Theorem 4's bounds are copied beside each setting found there.

    Returns
    -------
    dict
        ``energy`` (N m s^(1/2)), ``horizon``, ``incremental``, ``outputs``, ``frequencies``,
        ``disturbances`` (labels), ``settings`` (per setting: ``k1``, ``k2``, ``case`` (the
        L2 claim's case id or None), ``z1z2`` and ``z1`` (``gain``, ``worst``,
        ``worst_disturbance``, ``ratios`` ...), ``gamma_star_ls``, ``gamma_star_ls_z1``,
        ``gamma_min_WM1``, ``gamma_min_LS``).
    """
    c1 = case_scenario("C1", t_final=horizon, log_theta=False)
    n = c1.robot.n_joints
    t = np.linspace(0.0, horizon, round(horizon / 0.01) + 1)
    target = energy(c1.disturbance, t, n)
    ds, labels = disturbance_set(target, t, n)
    rows: list[dict[str, Any]] = []
    todo = list(settings)
    for i in range(0, len(todo), BLOCK_SETTINGS):
        rows += _gains_of_block(todo[i : i + BLOCK_SETTINGS], ds, labels, horizon)
    by_gain = {(r["k1"], r["k2"]): r for r in grid_rows}
    cases = {v: k for k, v in CLAIM_SETTINGS.items()}
    for r in rows:
        g = by_gain.get((r["k1"], r["k2"]), {})
        r["case"] = cases.get((r["k1"], r["k2"]))
        for k in ("gamma_star_ls", "gamma_star_ls_z1", "gamma_min_WM1", "gamma_min_LS"):
            r[k] = g.get(k)
    return {
        "energy": target,
        "energy_of": "the paper's tau_d over the horizon",
        "horizon": horizon,
        "incremental": True,
        "outputs": {"z1z2": "y = [z1; z2] (lambda = 1)", "z1": "y = z1"},
        "frequencies": list(FREQUENCIES),
        "disturbances": labels,
        "runs": len(rows) * (len(ds) + 1),
        "settings": rows,
    }
