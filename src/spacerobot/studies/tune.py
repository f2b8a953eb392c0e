"""Gain tuning: minimise a metric under constraints, on the studies engine and store.

The optimiser is scipy's differential evolution (seeded, deferred updating, vectorised): each
generation's candidates are evaluated in parallel by the same executors as a study (local cores
or Dask), and every evaluation is committed to the SQLite store under an id derived from its
parameters. A restarted tuning run replays the same seeded search and finds its finished
evaluations in the store, so it carries on without repeating work.

A tuning file:

.. code-block:: toml

    name = "tune_k1_k2"
    base = "paper_C1.toml"
    objective = "iae_z1"               # any metric name; minimised
    seed = 0
    generations = 8
    population = 6                     # candidates per parameter and generation
    [overrides]
    t_final = 10.0
    [parameters]
    "controller.k1" = { low = 1.0, high = 30.0, log = true }
    "controller.k2" = { low = 1.0, high = 60.0, log = true }
    [constraints]
    max_abs_tau = 30.0                 # N m: metric max_abs_tau <= 30
    theorem4 = "corrected"             # (19) and the corrected (20) feasible ("none", "printed")
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import pandas as pd
import pydantic
from pydantic import BaseModel, ConfigDict, Field, Strict, StrictBool

from spacerobot._errors import shown
from spacerobot._terminal import printable
from spacerobot._toml import read_toml
from spacerobot.config.errors import InputError
from spacerobot.config.errors import one_line as _one_line
from spacerobot.folders import adopt, open_workspace
from spacerobot.studies.spec import (
    Number,
    RunSpec,
    StudySpec,
    _base_dict,
    check_scenario_dict,
    scenario_dict_of,
)

__all__ = ["MAX_EVALUATIONS", "MAX_PARAMETERS", "TuneSpec", "load_tune", "metric_names", "run_tune"]

PENALTY = 1e6
#: The most tuned fields, and the most evaluations (population x fields x (generations + 1)).
MAX_PARAMETERS = 64
MAX_EVALUATIONS = 1_000_000

#: An angle in degrees, within one turn either way.
Degrees = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-360.0, le=360.0)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Parameter(_Model):
    """A tuned scenario field and its search interval."""

    low: Number = Field(description="Lower bound.")
    high: Number = Field(description="Upper bound.")
    log: StrictBool = Field(False, description="Search on a log scale (needs low > 0).")

    @pydantic.model_validator(mode="after")
    def _check(self) -> Parameter:
        if not self.low < self.high:
            raise ValueError("needs low < high")
        if self.log and self.low <= 0:
            raise ValueError("log = true needs low > 0")
        return self

    def midpoint(self) -> float:
        """The middle of the interval (geometric with ``log``)."""
        if self.log:
            return float(math.exp(0.5 * (math.log(self.low) + math.log(self.high))))
        return 0.5 * self.low + 0.5 * self.high


class Constraints(_Model):
    """Constraints: metric upper bounds and Theorem 4 feasibility of the gains."""

    model_config = ConfigDict(extra="allow", frozen=True)
    theorem4: Literal["none", "printed", "corrected"] = Field(
        "none", description="Require Theorem 4's (19) and (20) to be feasible."
    )
    q2_range_deg: tuple[Degrees, Degrees] = Field(
        (70.0, 146.0), description="Region of q2 for Theorem 4's bounds, degrees."
    )

    @pydantic.model_validator(mode="after")
    def _check(self) -> Constraints:
        lo, hi = self.q2_range_deg
        if not lo < hi:
            raise ValueError(f"q2_range_deg: needs low < high in degrees, got [{lo:g}, {hi:g}]")
        return self

    def metric_bounds(self) -> dict[str, float]:
        out = {}
        for key, value in (self.model_extra or {}).items():
            if (
                not isinstance(value, int | float)
                or isinstance(value, bool)
                or not math.isfinite(value)
            ):
                raise InputError(
                    f"constraints.{key}: needs a finite upper bound on that metric, got {shown(value)}"
                )
            out[key] = float(value)
        return out


class TuneSpec(_Model):
    """A gain-tuning problem."""

    name: str = Field("tune", description="A label.")
    base: str | dict[str, Any] = Field(
        "C1", description="Scenario file, paper case or inline table."
    )
    objective: str = Field("iae_z1", description="Metric to minimise.")
    seed: Annotated[int, Strict(), Field(ge=0, le=2**32 - 1)] = Field(
        0, description="Seed of the optimiser."
    )
    generations: Annotated[int, Strict(), Field(ge=1, le=1000)] = Field(
        8, description="Differential-evolution generations."
    )
    population: Annotated[int, Strict(), Field(ge=2, le=100)] = Field(
        6, description="Candidates per parameter and generation."
    )
    overrides: dict[str, Any] = Field(
        default_factory=dict, description="Fixed changes to the base scenario."
    )
    parameters: dict[str, Parameter] = Field(description="Tuned fields and their bounds.")
    constraints: Constraints = Field(default_factory=Constraints, description="Constraints.")

    def evaluations(self) -> int:
        """The most evaluations the search makes: population x fields x (generations + 1)."""
        return self.population * len(self.parameters) * (self.generations + 1)


def load_tune(path: str | Path) -> tuple[TuneSpec, dict[str, Any]]:
    """Read a tuning file; returns the spec and the base scenario dictionary.

    Every field is checked before anything runs: the search size, the objective and the
    constrained metrics (names the simulator produces), and the tuned fields (the scenario at
    the middle and at each end of every interval must be valid).

    Raises
    ------
    InputError
        One line naming the file and the field.
    """
    p = Path(path)
    raw = read_toml(p, "tuning")
    try:
        spec = TuneSpec.model_validate(raw)
        _check_size(spec)
        base = _base_dict(StudySpec(base=spec.base, overrides=spec.overrides), p.parent)
        _check_metrics(spec, metric_names(base))
        _check_parameters(spec, base)
    except pydantic.ValidationError as exc:
        raise InputError(f"{p}: {_one_line(exc, TuneSpec)}") from None
    except InputError as exc:
        raise InputError(f"{p}: {exc}") from None
    return spec, base


def metric_names(base: dict[str, Any]) -> tuple[str, ...]:
    """The metrics a run of this base scenario produces (planar or ``kind = "spatial"``)."""
    from spacerobot.simulation.result import metric_names as names

    return tuple(n for n in names(base.get("kind", "planar")) if n != "status")


def _check_size(spec: TuneSpec) -> None:
    n = len(spec.parameters)
    if n == 0:
        raise InputError("parameters: list at least one field to tune")
    if n > MAX_PARAMETERS:
        raise InputError(f"parameters: {n} fields is too many (at most {MAX_PARAMETERS})")
    if spec.evaluations() > MAX_EVALUATIONS:
        raise InputError(
            f"generations: population {spec.population} x {n} fields x (generations "
            f"{spec.generations} + 1) = {spec.evaluations():,} evaluations is too many (at most "
            f"{MAX_EVALUATIONS:,}); lower generations or population"
        )


def _check_metrics(spec: TuneSpec, names: tuple[str, ...]) -> None:
    """Refuse an objective or a constraint that names no metric of the simulator."""
    if spec.objective not in names:
        raise _unknown_metric("objective", spec.objective, names, ())
    for key in spec.constraints.model_extra or {}:
        if key not in names:
            raise _unknown_metric(f"constraints.{key}", key, names, tuple(Constraints.model_fields))
    spec.constraints.metric_bounds()


def _unknown_metric(
    field: str, name: str, names: tuple[str, ...], others: tuple[str, ...]
) -> InputError:
    match = difflib.get_close_matches(name, [*names, *others], n=1, cutoff=0.6)
    hint = f"did you mean {shown(match[0])}? " if match else ""
    return InputError(
        f"{field}: unknown metric {shown(name)}; {hint}the metrics are {', '.join(names)}"
    )


def _check_parameters(spec: TuneSpec, base: dict[str, Any]) -> None:
    """The scenario at the middle of every interval, and at each end, must be valid."""
    middle = {key: par.midpoint() for key, par in spec.parameters.items()}
    points = [("at the middle of every interval", middle)]
    for key, par in spec.parameters.items():
        points += [(f"{key}.{end} = {shown(getattr(par, end))}", {**middle, key: getattr(par, end)})
                   for end in ("low", "high")]  # fmt: skip
    for label, params in points:
        d = scenario_dict_of(base, _run_of(params, 0, spec.seed), where="parameters")
        try:
            check_scenario_dict(d)
        except InputError as exc:
            raise InputError(f"parameters ({label}): {exc}") from None


def _decode(spec: TuneSpec, u: np.ndarray) -> dict[str, float]:
    out = {}
    for (key, par), x in zip(spec.parameters.items(), u, strict=True):
        out[key] = float(math.exp(x)) if par.log else float(x)
    return out


def _run_of(params: dict[str, float], index: int, seed: int) -> RunSpec:
    digest = hashlib.sha256(json.dumps(params, sort_keys=True).encode()).hexdigest()[:12]
    return RunSpec(run_id=f"t{digest}", index=index, params=params, seed=seed)


def _theorem4_ok(
    spec: TuneSpec, params: dict[str, float], base: dict[str, Any], bounds: Any
) -> bool:
    from spacerobot.analysis import check_gains

    if spec.constraints.theorem4 == "none":
        return True
    ctrl = {**base.get("controller", {})}
    for key, value in params.items():
        if key.startswith("controller."):
            ctrl[key.split(".", 1)[1]] = value
    rep = check_gains(
        float(ctrl.get("k1", 10.0)), float(ctrl.get("k2", 5.0)), eta1=float(ctrl.get("eta1", 0.5)),
        eta2=float(ctrl.get("eta2", 0.7)), rho1=float(ctrl.get("rho1", 2.2)), bounds=bounds,
    )  # fmt: skip
    ok = (
        rep.feasible_corrected if spec.constraints.theorem4 == "corrected" else rep.feasible_printed
    )
    return bool(ok)


def _score(spec: TuneSpec, row: dict[str, Any]) -> float:
    m = row["metrics"]
    value = m.get(spec.objective)
    if row["status"] != "success" or value is None or not math.isfinite(value):
        return PENALTY
    excess = 0.0
    for key, limit in spec.constraints.metric_bounds().items():
        v = m.get(key)
        excess += PENALTY if v is None else max(0.0, v - limit) / max(abs(limit), 1e-12)
    return float(value) + (PENALTY * excess if excess > 0 else 0.0)


def _feasible(spec: TuneSpec, row: dict[str, Any]) -> bool:
    """Whether an evaluation succeeded, has its objective and meets every metric bound."""
    m = row["metrics"]
    value = m.get(spec.objective)
    if row["status"] != "success" or value is None or not math.isfinite(value):
        return False
    bounds = spec.constraints.metric_bounds().items()
    return all(m.get(k) is not None and m[k] <= limit for k, limit in bounds)


def run_tune(
    path: str | Path,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    force: bool = False,
) -> dict[str, Any]:
    """Tune gains; writes ``results.parquet``/``results.csv`` (every evaluation), ``best.json``
    and ``store.sqlite`` into ``out``; returns the best evaluation. ``out`` must be new, empty or
    an earlier tuning run's folder (``force`` replaces anything else, and starts afresh).

    Parameters
    ----------
    path : path
        The tuning TOML file.
    out : path
        The results folder (locked against other runs while this one works in it).
    workers : int, optional
        Local worker processes (default: all cores), capped at the candidates of a generation
        and at ``WORKERS_PER_CORE`` x the cores; 1 evaluates in this process.
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a Dask scheduler.
    resume : bool
        Carry on a tuning run whose store exists (required when it does).
    progress : bool
        Show a progress line on stderr.
    force : bool
        Start afresh in ``out`` even if it holds other files or an earlier tuning run.

    Raises
    ------
    InputError
        For a bad tuning file, a folder in use by another run, or a store that cannot be
        carried on (one line each; nothing is then written).
    """
    from spacerobot.studies._files import folder_lock, write_atomic
    from spacerobot.studies.engine import _executor, _open_store, _write_tables

    spec, base = load_tune(path)
    if scheduler is not None:  # reach the cluster before anything is written
        _executor(1, scheduler)[1]()
    out = open_workspace(out, command="tune", run=spec.name, force=force, resume=resume)
    fingerprint = hashlib.sha256(
        json.dumps(
            {"tune": spec.model_dump(mode="json"), "base": base}, sort_keys=True, default=str
        ).encode()
    ).hexdigest()[:16]
    with folder_lock(out):
        store = _open_store(out, fingerprint, resume, "a tuning run")
        adopt(out, command="tune", run=spec.name)
        try:
            frame, cache = _search(spec, base, store, workers, scheduler, progress)
        finally:
            store.close()
        rows = cache_rows(frame, cache)
        frame["objective"] = [_score(spec, r) for r in rows]
        frame["feasible"] = [_feasible(spec, r) for r in rows]
        _write_tables(out, frame)
        best = _best(spec, frame, metric_names(base))
        text = json.dumps(best, indent=2) + "\n"
        write_atomic(out / "best.json", lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return best


def _search(
    spec: TuneSpec,
    base: dict[str, Any],
    store: Any,
    workers: int | None,
    scheduler: str | None,
    progress: bool,
) -> tuple[pd.DataFrame, dict[str, dict[str, Any]]]:
    """Run the seeded differential evolution; returns the results table and every evaluation."""
    from scipy.optimize import differential_evolution

    from spacerobot.studies.engine import (
        _chunks,
        _executor,
        _pump,
        _warm_up,
        chunk_size,
        results_frame,
        run_chunk,
        worker_count,
    )

    bounds_t4 = _theorem4_bounds(spec)
    cache = {r["run_id"]: r for r in store.rows()}
    n_workers = worker_count(workers, spec.population * len(spec.parameters))
    executor: Any = None
    close: Callable[[], None] = lambda: None
    counter = [len(cache)]

    def evaluate(pop: np.ndarray) -> np.ndarray:
        nonlocal executor, close
        cands = [_decode(spec, pop[:, j]) for j in range(pop.shape[1])]
        scores = np.full(len(cands), PENALTY)
        todo: list[RunSpec] = []
        for params in cands:
            if not _theorem4_ok(spec, params, base, bounds_t4):
                continue
            run = _run_of(params, counter[0] + len(todo), spec.seed)
            if run.run_id not in cache and all(r.run_id != run.run_id for r in todo):
                todo.append(run)
        if todo:
            if executor is None and (n_workers > 1 or scheduler):
                _warm_up(base, todo[0])
                executor, close = _executor(n_workers, scheduler)
            rows: list[dict[str, Any]] = []

            def commit(chunk: list[dict[str, Any]]) -> None:
                store.add(chunk)
                rows.extend(chunk)

            size = chunk_size(base, todo, n_workers, scheduler)
            chunks = list(_chunks(todo, size))
            if executor is None:
                for c in chunks:
                    commit(run_chunk(base, c, threads=None))
            else:
                _pump(executor, base, chunks, 2 * n_workers, commit)
            counter[0] += len(todo)
            cache.update({r["run_id"]: r for r in rows})
        for j, params in enumerate(cands):
            rid = _run_of(params, 0, spec.seed).run_id
            if rid in cache:
                scores[j] = _score(spec, cache[rid])
        if progress:
            best = min((_score(spec, r) for r in cache.values()), default=math.inf)
            print(f"\r{printable(spec.name)}: {len(cache)} evaluations, best {best:.6g}", end="",
                  file=sys.stderr)  # fmt: skip
        return scores

    bounds = [
        (math.log(p.low), math.log(p.high)) if p.log else (p.low, p.high)
        for p in spec.parameters.values()
    ]
    try:
        differential_evolution(
            evaluate, bounds, seed=spec.seed, maxiter=spec.generations, popsize=spec.population,
            polish=False, vectorized=True, updating="deferred", tol=0.0, init="sobol",
        )  # fmt: skip
        frame = results_frame(store)
    finally:
        close()
        if progress:
            print(file=sys.stderr)
    return frame, cache


def _theorem4_bounds(spec: TuneSpec) -> Any:
    """Theorem 4's model bounds over the constraint's q2 region (None without that constraint)."""
    if spec.constraints.theorem4 == "none":
        return None
    from spacerobot import paper2015
    from spacerobot.analysis import model_bounds

    lo, hi = spec.constraints.q2_range_deg
    return model_bounds(paper2015(), q2_range=(math.radians(lo), math.radians(hi)))


def _best(spec: TuneSpec, frame: pd.DataFrame, names: tuple[str, ...]) -> dict[str, Any]:
    """``best.json``: the feasible evaluation of least objective, or why there is none.

    A penalised score can stay below PENALTY (a small relative excess), so feasibility is the
    bounds themselves (the ``feasible`` column)."""
    ok = frame[frame["feasible"]] if len(frame) else frame
    if ok.empty:
        return {"feasible": False, "objective": spec.objective, "message": "no feasible evaluation"}
    row = ok.loc[ok["objective"].idxmin()]
    return {
        "feasible": True, "objective": spec.objective, "value": float(row[spec.objective]),
        "params": {k: float(row[k]) for k in spec.parameters}, "run_id": str(row["run_id"]),
        "metrics": {k: _plain(row[k]) for k in names if k in row.index},
    }  # fmt: skip


def cache_rows(frame: pd.DataFrame, cache: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """The stored rows in the order of the results table."""
    if not len(frame):
        return []
    return [cache[rid] for rid in frame["run_id"]]


def _plain(v: Any) -> Any:
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v
