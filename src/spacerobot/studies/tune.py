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

import hashlib
import json
import math
import os
import sys
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import pandas as pd
import pydantic
from pydantic import BaseModel, ConfigDict, Field

from spacerobot.config import InputError, _one_line
from spacerobot.studies.spec import RunSpec, StudySpec, _base_dict

__all__ = ["TuneSpec", "load_tune", "run_tune"]

PENALTY = 1e6


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Parameter(_Model):
    """A tuned scenario field and its search interval."""

    low: float = Field(description="Lower bound.")
    high: float = Field(description="Upper bound.")
    log: bool = Field(False, description="Search on a log scale (needs low > 0).")

    @pydantic.model_validator(mode="after")
    def _check(self) -> Parameter:
        if not self.low < self.high:
            raise ValueError("needs low < high")
        if self.log and self.low <= 0:
            raise ValueError("log = true needs low > 0")
        return self


class Constraints(_Model):
    """Constraints: metric upper bounds and Theorem 4 feasibility of the gains."""

    model_config = ConfigDict(extra="allow", frozen=True)
    theorem4: Literal["none", "printed", "corrected"] = Field(
        "none", description="Require Theorem 4's (19) and (20) to be feasible."
    )
    q2_range_deg: tuple[float, float] = Field(
        (70.0, 146.0), description="Region of q2 for Theorem 4's bounds, degrees."
    )

    def metric_bounds(self) -> dict[str, float]:
        out = {}
        for key, value in (self.model_extra or {}).items():
            if (
                not isinstance(value, int | float)
                or isinstance(value, bool)
                or not math.isfinite(value)
            ):
                raise InputError(
                    f"constraints.{key}: needs a finite upper bound on that metric, got {value!r}"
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
    seed: Annotated[int, Field(ge=0)] = Field(0, description="Seed of the optimiser.")
    generations: Annotated[int, Field(ge=1, le=1000)] = Field(
        8, description="Differential-evolution generations."
    )
    population: Annotated[int, Field(ge=2, le=100)] = Field(
        6, description="Candidates per parameter and generation."
    )
    overrides: dict[str, Any] = Field(
        default_factory=dict, description="Fixed changes to the base scenario."
    )
    parameters: dict[str, Parameter] = Field(description="Tuned fields and their bounds.")
    constraints: Constraints = Field(default_factory=Constraints, description="Constraints.")


def load_tune(path: str | Path) -> tuple[TuneSpec, dict[str, Any]]:
    """Read a tuning file; returns the spec and the base scenario dictionary."""
    p = Path(path)
    try:
        raw = tomllib.loads(p.read_text(encoding="utf-8"))
        spec = TuneSpec.model_validate(raw)
        if not spec.parameters:
            raise InputError("parameters: list at least one field to tune")
        spec.constraints.metric_bounds()
        base = _base_dict(StudySpec(base=spec.base, overrides=spec.overrides), p.parent)
    except FileNotFoundError:
        raise InputError(f"{p}: no such file; check the path") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{p}: malformed TOML: {exc}") from None
    except pydantic.ValidationError as exc:
        raise InputError(f"{p}: {_one_line(exc)}") from None
    except InputError as exc:
        raise InputError(f"{p}: {exc}") from None
    return spec, base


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
) -> dict[str, Any]:
    """Tune gains; writes ``results.parquet``/``results.csv`` (every evaluation), ``best.json``
    and ``store.sqlite`` into ``out``; returns the best evaluation."""
    from scipy.optimize import differential_evolution

    from spacerobot.analysis import model_bounds
    from spacerobot.robot import paper2015
    from spacerobot.studies.engine import _executor, _pump, _warm_up, _write_tables, results_frame
    from spacerobot.studies.store import ResultStore

    spec, base = load_tune(path)
    if spec.objective not in _METRICS:
        raise InputError(
            f"objective: unknown metric {spec.objective!r}; choose one of {', '.join(_METRICS)}"
        )
    out = Path(out)
    db = out / "store.sqlite"
    if db.exists() and not resume:
        raise InputError(
            f"--out: {out} already holds a tuning run; pass --resume to carry on, or choose another folder"
        )
    fingerprint = hashlib.sha256(
        json.dumps(
            {"tune": spec.model_dump(mode="json"), "base": base}, sort_keys=True, default=str
        ).encode()
    ).hexdigest()[:16]
    try:
        store = ResultStore(db, fingerprint)
    except ValueError as exc:
        raise InputError(f"--out: {exc}") from None
    lo, hi = spec.constraints.q2_range_deg
    bounds_t4 = model_bounds(paper2015(), q2_range=(math.radians(lo), math.radians(hi)))
    cache = {r["run_id"]: r for r in store.rows()}
    n_workers = workers or os.cpu_count() or 1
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

            chunks = [[r.model_dump()] for r in todo]
            if executor is None:
                from spacerobot.studies.engine import run_chunk

                for c in chunks:
                    commit(run_chunk(base, c))
            else:
                _pump(executor, base, chunks, 2 * n_workers, commit)
            counter[0] += len(todo)
            cache.update({r["run_id"]: r for r in rows})
        for j, params in enumerate(cands):
            rid = _run_of(params, 0, spec.seed).run_id
            if rid in cache:
                scores[j] = _score(spec, cache[rid])
        if progress:
            print(
                f"\r{spec.name}: {len(cache)} evaluations, best {min((_score(spec, r) for r in cache.values()), default=math.inf):.6g}",
                end="",
                file=sys.stderr,
            )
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
        store.close()
        if progress:
            print(file=sys.stderr)
    rows = cache_rows(frame, cache)
    frame["objective"] = [_score(spec, r) for r in rows]
    frame["feasible"] = [_feasible(spec, r) for r in rows]
    _write_tables(out, frame)
    # a penalised score can stay below PENALTY (a small relative excess): feasibility is the
    # bounds themselves
    ok = frame[frame["feasible"]]
    if ok.empty:
        best: dict[str, Any] = {
            "feasible": False,
            "objective": spec.objective,
            "message": "no feasible evaluation",
        }
    else:
        row = ok.loc[ok["objective"].idxmin()]
        best = {
            "feasible": True, "objective": spec.objective, "value": float(row[spec.objective]),
            "params": {k: float(row[k]) for k in spec.parameters}, "run_id": str(row["run_id"]),
            "metrics": {k: _plain(row[k]) for k in _METRICS if k in row.index},
        }  # fmt: skip
    tmp = out / ".best.json.tmp"
    tmp.write_text(json.dumps(best, indent=2) + "\n")
    os.replace(tmp, out / "best.json")
    return best


def cache_rows(frame: pd.DataFrame, cache: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """The stored rows in the order of the results table."""
    return [cache[rid] for rid in frame["run_id"]]


def _plain(v: Any) -> Any:
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


_METRICS = (
    "rms_z1_5_10", "max_abs_z1_after_5", "settling_time_5mm", "convergence_time_10pct", "iae_z1",
    "overshoot", "rms_tau", "max_abs_tau", "max_W1_fro", "max_W2_fro", "gamma_star_ls",
    "gamma_star_resid", "gamma_star_taud", "momentum_drift", "com_drift",
)  # fmt: skip
