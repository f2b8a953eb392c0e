"""One verb to simulate a closed-loop scenario of any robot: :func:`simulate` (and
:func:`simulate_batch`).

The type of the scenario's robot picks the engine, once per run: :mod:`spacerobot.planar.engine`
for a :class:`~spacerobot.planar.model.PlanarRobot`, :mod:`spacerobot.spatial.engine` for a
:class:`~spacerobot.spatial.model.SpatialRobot`. Both return a
:class:`~spacerobot.simulation.result.SimulationResult`; a run that meets a singularity, a NaN,
divergence or an aborting torque limit returns its status with the data up to that point and
never raises.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable, Sequence
from types import ModuleType
from typing import Any

from spacerobot.planar.model import PlanarRobot
from spacerobot.simulation.result import SimulationResult
from spacerobot.simulation.scenario import Scenario

__all__ = ["engine_of", "simulate", "simulate_batch"]


def engine_of(scenario: Scenario) -> ModuleType:
    """The engine module that runs ``scenario`` (imported on first use)."""
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario: expected a Scenario, got {scenario!r}")
    name = "planar" if isinstance(scenario.robot, PlanarRobot) else "spatial"
    return importlib.import_module(f"spacerobot.{name}.engine")


def simulate(scenario: Scenario) -> SimulationResult:
    """Run one closed-loop scenario with fixed-step RK4 (compiled).

    Parameters
    ----------
    scenario : Scenario
        Of a planar or a spatial robot.

    Returns
    -------
    SimulationResult
        Never raises for runtime faults: singularities, NaNs, divergence and an aborting torque
        limit come back as a status with the data up to that point.
    """
    result: SimulationResult = engine_of(scenario).simulate(scenario)
    return result


def simulate_batch(scenarios: Iterable[Scenario], *, chunk: int = 16) -> list[SimulationResult]:
    """Run many scenarios, batched into the compiled engines on all threads numba allows.

    Scenarios of one engine that share their structure (robot size, controller states, time
    grid, log layout) run together, ``chunk`` at a time (bounding memory); the results are
    identical to :func:`simulate` of each one, in the input order.

    Parameters
    ----------
    scenarios : iterable of Scenario
    chunk : int
        Scenarios per compiled call.

    Returns
    -------
    list of SimulationResult
    """
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ValueError(f"chunk: expected a positive integer, got {chunk!r}")
    items = list(scenarios)
    results: list[SimulationResult | None] = [None] * len(items)
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, s in enumerate(items):
        engine = engine_of(s)
        groups.setdefault((engine.__name__, *engine.structure(s)), []).append(i)
    for key, idx in groups.items():
        engine = importlib.import_module(key[0])
        for start in range(0, len(idx), chunk):
            part: Sequence[int] = idx[start : start + chunk]
            for i, r in zip(part, engine.simulate_many([items[i] for i in part]), strict=True):
                results[i] = r
    return [r for r in results if r is not None]
