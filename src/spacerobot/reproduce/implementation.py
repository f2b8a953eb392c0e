"""Robustness to implementation: the paper's law and the tuned baselines on a flight computer.

The paper evaluates its law in continuous time with perfect measurements. This part of the
reproduction runs CNN-L2 (the paper's gains) and the three tuned baselines on case C1 as
sampled-data controllers (:class:`~spacerobot.simulation.sampling.Sampling`), over plants of
the Monte Carlo population (the first ``n`` of its draws: the same masses and inertias), all
from the matched start the baselines are compared from:

* **the control period**: the rms tracking error on [5, 10] s at periods of 1, 2, 5, 10 and
  20 ms, no delay;
* **the delay**: the same at 100 Hz with a delay of 0 to 3 periods;
* **the delay margin**: per plant, the largest delay (a whole number of ms, up to
  :data:`MARGIN_MAX_S`) at which the 100-Hz run still finishes without diverging (status
  "success"), found by bisection (a run that fails at a delay is taken to fail at every longer
  one: the bisection's assumption, stated); the controller's margin is the smallest over the
  plants, beside the median;
* **the tracking claim at 100 Hz with a one-period delay**, decided by the recorded rule of
  the claim (:data:`spacerobot.reproduce.claims.TRACKING`, its thresholds unchanged) on the
  CNN law's runs there: whether the paper's tracking claim survives the flight computer.

Every setting's runs go through :func:`spacerobot.simulate_batch` (the planar lockstep
kernel's sampled lanes: the lanes of a batch may differ in period and delay).

References
----------
Design notes (``docs/design.md``), section 2.9 (sampled-data control).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

import spacerobot as sr
from spacerobot.reproduce import baselines as bl
from spacerobot.reproduce.claims import TRACKING, Context, evaluate_claim
from spacerobot.reproduce.montecarlo import run_metrics

__all__ = [
    "DELAY_PERIODS",
    "MARGIN_MAX_S",
    "MARGIN_PERIOD_S",
    "PERIODS_S",
    "implementation",
]

Array = NDArray[np.float64]

#: The control periods compared, s.
PERIODS_S = (0.001, 0.002, 0.005, 0.01, 0.02)
#: The period of the delay study and of the delay margin, s (100 Hz).
MARGIN_PERIOD_S = 0.01
#: The delays compared at 100 Hz, in periods.
DELAY_PERIODS = (0, 1, 2, 3)
#: The longest delay the margin's bisection looks at, s (then a margin of at least this).
MARGIN_MAX_S = 0.128
#: The setting of the tracking claim on the flight computer: (period, delay), s.
FLIGHT = (0.01, 0.01)
#: The metrics of the tracking claim's rule, per run.
_TRACKING_METRICS = ("rms_z1_5_10", "overshoot_rel", "settling_time_5mm")

Scenarios = Callable[[str], list[sr.Scenario]]


def _sampled(items: Sequence[sr.Scenario], period: float, delay: float) -> list[sr.Scenario]:
    sampling = sr.Sampling(period=period, delay=delay)
    return [dataclasses.replace(s, sampling=sampling) for s in items]


def _rows(results: Sequence[sr.SimulationResult], horizon: float) -> list[dict[str, Any]]:
    """Each run's status and the tracking metrics (NaN for a run that did not finish)."""
    out = []
    for r in results:
        row = run_metrics(r.data, horizon=horizon) if r.ok else {}
        out.append({"status": r.status} | {k: float(row.get(k, np.nan)) for k in _TRACKING_METRICS})
    return out


def _summary(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Median, quartiles (over the plants that finished) and how many finished, of the rms
    error on [5, 10] s."""
    rms = np.array([r["rms_z1_5_10"] for r in rows], dtype=np.float64)
    ok = np.isfinite(rms)
    q = np.quantile(rms[ok], (0.25, 0.5, 0.75)) if ok.any() else (np.nan,) * 3
    return {
        "rms_z1_5_10_median": float(q[1]),
        "rms_z1_5_10_q25": float(q[0]),
        "rms_z1_5_10_q75": float(q[2]),
        "n_success": int(sum(r["status"] == "success" for r in rows)),
        "n": len(rows),
    }


def _margins(items: Sequence[sr.Scenario], dt: float) -> list[int]:
    """Per plant, the largest delay in whole steps (up to MARGIN_MAX_S) at which the 100-Hz
    run finishes (-1: it fails without delay), by bisection: no delay first, then the cap,
    then halving between the longest delay known to pass and the shortest known to fail; the
    plants' runs of each round in one batch."""
    top = round(MARGIN_MAX_S / dt)
    passed = [-1] * len(items)  # the longest delay known to pass (-1: none)
    failed = [top + 1] * len(items)  # the shortest known to fail (top + 1: none)
    probe = [0] * len(items)
    while True:
        todo = [i for i in range(len(items)) if failed[i] - passed[i] > 1 and probe[i] >= 0]
        if not todo:
            return passed
        batch = [
            dataclasses.replace(
                items[i], sampling=sr.Sampling(period=MARGIN_PERIOD_S, delay=probe[i] * dt)
            )
            for i in todo
        ]
        for i, r in zip(todo, sr.simulate_batch(batch), strict=True):
            if r.status == "success":
                passed[i] = probe[i]
            else:
                failed[i] = probe[i]
            if passed[i] < 0:  # fails without delay: no margin
                probe[i] = -1
            elif failed[i] == top + 1:  # all passed so far: the cap next
                probe[i] = top
            else:
                probe[i] = (passed[i] + failed[i]) // 2


def _controller(
    items: Sequence[sr.Scenario], horizon: float, step: Callable[[str], None], label: str
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """One controller's entry: rms against the period and the delay, the delay margin; and
    the rows of its runs at the flight setting."""
    step(f"implementation: {label} against the control period ({len(items)} plants)")
    by_period = []
    for period in PERIODS_S:
        rows = _rows(sr.simulate_batch(_sampled(items, period, 0.0)), horizon)
        by_period.append({"period_s": period} | _summary(rows))
    step(f"implementation: {label} against the delay at 100 Hz, and its delay margin")
    by_delay, flight = [], []
    for k in DELAY_PERIODS:
        delay = k * MARGIN_PERIOD_S
        rows = _rows(sr.simulate_batch(_sampled(items, MARGIN_PERIOD_S, delay)), horizon)
        by_delay.append({"delay_s": delay, "delay_periods": k} | _summary(rows))
        if (MARGIN_PERIOD_S, delay) == FLIGHT:
            flight = rows
    dt = items[0].dt
    margins = _margins(items, dt)
    seconds = [m * dt if m >= 0 else None for m in margins]
    finite = [s for s in seconds if s is not None]
    entry = {
        "rms_vs_period": by_period,
        "rms_vs_delay": by_delay,
        "delay_margin_s": min(finite) if len(finite) == len(seconds) else 0.0,
        "delay_margin_median_s": float(np.median(finite)) if finite else 0.0,
        "delay_margins_s": seconds,
        "margin_capped": any(m == round(MARGIN_MAX_S / dt) for m in margins),
    }
    return entry, flight


def _tracking_at_flight(
    rows: Sequence[Mapping[str, Any]], ctx: Context, n_resamples: int
) -> dict[str, Any]:
    """The tracking claim's recorded rule on the CNN law's runs at the flight setting."""
    samples = {
        "C1": {k: np.array([r[k] for r in rows], dtype=np.float64) for k in _TRACKING_METRICS}
    }
    claim = evaluate_claim(TRACKING, samples, ctx, n_resamples=n_resamples, n_seeds=1)
    d = claim.to_dict()
    return {
        "period_s": FLIGHT[0],
        "delay_s": FLIGHT[1],
        "verdict": d["verdict"],
        "parts": [
            {k: p.get(k) for k in ("id", "name", "estimate", "ci95", "outcome", "threshold")}
            for p in d["parts"]
        ],
        "conclusion": d.get("conclusion"),
        "n": len(rows),
    }


def implementation(
    on_plants: Callable[[str, Mapping[str, float]], list[sr.Scenario]],
    controllers: Mapping[str, Mapping[str, float]],
    horizon: float,
    ctx: Context,
    step: Callable[[str], None],
    *,
    n_resamples: int,
) -> dict[str, Any]:
    """``summary.json["implementation"]``: per controller ``rms_vs_period``, ``rms_vs_delay``
    and ``delay_margin_s`` (see the module docstring), and the tracking claim at 100 Hz with a
    one-period delay (``tracking_at_100hz_one_period_delay``).

    Parameters
    ----------
    on_plants : callable(name, gains) -> list of Scenario
        C1 of a controller on the plants, from the matched start, continuous.
    controllers : mapping of name to gains
        CNN-L2 with the paper's gains and the tuned baselines.
    horizon : float
        Length of the runs, s.
    ctx : Context
        The claims' context (for the tracking claim's conclusion).
    step : callable(str)
        Progress.
    n_resamples : int
        Bootstrap resamples of the tracking claim's estimates.
    """
    out: dict[str, Any] = {"controllers": {}}
    flight: list[dict[str, Any]] = []
    items: list[sr.Scenario] = []
    for name, gains in controllers.items():
        items = on_plants(name, gains)
        entry, rows = _controller(items, horizon, step, bl.SHORT.get(name, name))
        out["controllers"][name] = {"label": bl.LABELS.get(name, name)} | entry
        if name == bl.CNN_NAME:
            flight = rows
    out |= {
        "n_plants": len(items),
        "horizon": horizon,
        "periods_s": list(PERIODS_S),
        "delay_periods": list(DELAY_PERIODS),
        "margin_period_s": MARGIN_PERIOD_S,
        "margin_max_s": MARGIN_MAX_S,
        "tracking_at_100hz_one_period_delay": _tracking_at_flight(flight, ctx, n_resamples),
    }
    return out
