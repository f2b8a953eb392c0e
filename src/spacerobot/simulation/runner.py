"""One verb to simulate a closed-loop scenario of any robot: :func:`simulate` (and
:func:`simulate_batch`).

The scenario's robot names its engine (:func:`spacerobot.engines.engine_for`): the planar one
for a :class:`~spacerobot.planar.model.PlanarRobot`, the spatial one for a
:class:`~spacerobot.spatial.model.SpatialRobot`. Both return a
:class:`~spacerobot.simulation.result.SimulationResult`; a run that meets a singularity, a NaN,
divergence or an aborting torque limit returns its status with the data up to that point and
never raises.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any

from spacerobot import _validate
from spacerobot._validate import shown
from spacerobot.control.user import PythonController, describe
from spacerobot.engines import Engine, engine_for
from spacerobot.simulation.result import SimulationResult
from spacerobot.simulation.scenario import Scenario

__all__ = ["engine_of", "simulate", "simulate_batch"]


def engine_of(scenario: Scenario) -> Engine:
    """The engine that runs ``scenario`` (:func:`spacerobot.engines.engine_for`); refuses
    anything but a Scenario."""
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario: expected a Scenario, got {shown(scenario)}")
    return engine_for(scenario.robot)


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
    engine = engine_of(scenario)
    if isinstance(scenario.controller, PythonController):
        return _run_python(scenario)
    return engine.simulate(scenario)


def _run_python(scenario: Scenario) -> SimulationResult:
    """A run of a :class:`~spacerobot.control.user.PythonController`: its ``reset``, then its
    ``step`` once per update, through a :class:`~spacerobot.simulation.stepper.Stepper`. An
    exception raised by the user's code ends the run with "controller_error" and the line
    that raised it."""
    from spacerobot.simulation.stepper import Stepper

    controller = scenario.controller
    assert isinstance(controller, PythonController)
    stepper = Stepper(scenario)
    try:
        controller.reset(scenario)
    except Exception as exc:
        stepper.fail(f"reset raised {describe(exc)}")
        return stepper.result()
    step = controller.step
    m = stepper.reset()
    while m is not None:
        try:
            tau = step(m)
        except Exception as exc:
            stepper.fail(f"step raised {describe(exc)}")
            break
        m = stepper.step(tau)
    return stepper.result()


def simulate_batch(
    scenarios: Iterable[Scenario], *, chunk: int | None = None, threads: int | None = None
) -> list[SimulationResult]:
    """Run many scenarios through the compiled engines; the results are identical, bit for
    bit, to :func:`simulate` of each one, in the input order.

    Scenarios of one engine that share their structure (robot size, controller type and
    options, network size, time grid, log layout) run together, ``chunk`` at a time: a planar
    group advances in lockstep, one run per vector lane (:mod:`spacerobot.planar._lockstep`),
    a spatial group one run after the other. The batches run on ``threads`` threads (the
    compiled kernels release the GIL).

    Parameters
    ----------
    scenarios : iterable of Scenario
    chunk : int, optional
        Scenarios per compiled call, at least 1. By default, for a planar group, the lanes of
        this machine's lockstep kernel (16 with AVX2), or fewer so that each thread gets a
        batch, and single runs where such a batch would have fewer than 4 lanes; 1 for a
        spatial group.
    threads : int, optional
        Threads to run the batches on, at least 1; by default numba's thread count
        (``NUMBA_NUM_THREADS``, the number of cores unless set).

    Returns
    -------
    list of SimulationResult
    """
    chunk = None if chunk is None else _validate.integer("chunk", chunk, minimum=1)
    threads = None if threads is None else _validate.integer("threads", threads, minimum=1)
    items = list(scenarios)
    results: list[SimulationResult | None] = [None] * len(items)
    groups: dict[tuple[Any, ...], list[int]] = {}
    engines: dict[str, Engine] = {}
    python: list[int] = []
    for i, s in enumerate(items):
        engine = engine_of(s)
        if isinstance(s.controller, PythonController):
            python.append(i)
            continue
        engines[engine.KIND] = engine
        groups.setdefault((engine.KIND, *engine.structure(s)), []).append(i)
    n_threads = _thread_count(threads)
    jobs: list[tuple[Engine, Sequence[int]]] = []
    for key, idx in groups.items():
        engine = engines[key[0]]
        size = chunk if chunk is not None else _batch_size(engine, len(idx), n_threads)
        jobs.extend((engine, idx[start : start + size]) for start in range(0, len(idx), size))
    jobs.sort(key=lambda job: len(job[1]), reverse=True)  # the longest first: balance

    def run(job: tuple[Engine, Sequence[int]]) -> list[SimulationResult]:
        engine, part = job
        out: list[SimulationResult] = engine.simulate_many([items[i] for i in part])
        return out

    for (_, part), out in zip(jobs, _map_threads(run, jobs, n_threads), strict=True):
        for i, r in zip(part, out, strict=True):
            results[i] = r
    for i in python:  # one after the other, in this thread: they may share one object
        results[i] = _run_python(items[i])
    return [r for r in results if r is not None]


def _thread_count(threads: int | None) -> int:
    """``threads``, by default numba's thread count (read from its configuration without
    starting its threading layer: a process that forks, as the studies engine's pool does,
    must not have started it)."""
    if threads is not None:
        return threads
    import numba

    return max(1, int(numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]


def _batch_size(engine: Engine, group: int, threads: int) -> int:
    """Runs per batch for a group of ``group`` runs of one structure: the engine's lanes, or
    fewer so that every thread gets a batch; 1 where a batch per thread would be too small
    for the engine's batched kernel (``MIN_LANES``), so that the runs spread over the
    threads one by one."""
    size = min(int(engine.lanes()), -(-group // threads))
    return size if size >= engine.MIN_LANES else 1


def _map_threads(fn: Callable[[Any], Any], jobs: Sequence[Any], threads: int) -> list[Any]:
    """``[fn(job) for job in jobs]`` on up to ``threads`` threads."""
    workers = min(len(jobs), threads)
    if workers <= 1:
        return [fn(job) for job in jobs]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(fn, jobs))
