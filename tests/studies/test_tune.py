"""Tuning: the best evaluation meets the constraints, or the result says none did."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import tomli_w

from spacerobot.studies.tune import run_tune


def _tune(tmp_path: Path, bounds: dict[str, float]) -> tuple[dict, pd.DataFrame]:
    spec = {
        "name": "tiny", "base": {"name": "C1", "t_final": 0.2, "controller": {"type": "pd"}},
        "objective": "iae_z1", "seed": 1, "generations": 1, "population": 2,
        "parameters": {"controller.kp": {"low": 50.0, "high": 500.0, "log": True},
                       "controller.kd": {"low": 5.0, "high": 50.0, "log": True}},
        "constraints": bounds,
    }  # fmt: skip
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / "tune.toml"
    path.write_text(tomli_w.dumps(spec))
    best = run_tune(path, tmp_path / "out", workers=1, progress=False)
    assert json.loads((tmp_path / "out" / "best.json").read_text()) == best
    return best, pd.read_parquet(tmp_path / "out" / "results.parquet")


def test_best_meets_the_bound(tmp_path: Path) -> None:
    best, frame = _tune(tmp_path, {"max_abs_tau": 1e3})
    assert best["feasible"] and best["metrics"]["max_abs_tau"] <= 1e3
    assert frame["feasible"].all()
    assert best["value"] == frame["iae_z1"].min()


def test_a_bound_no_run_meets_is_infeasible(tmp_path: Path) -> None:
    """Every run exceeds the bound by a third (every run lasts 0.2 s): the penalised score
    stays below the penalty constant, but no evaluation is feasible."""
    best, frame = _tune(tmp_path, {"final_time": 0.15})
    assert not frame["feasible"].any() and (frame["objective"] < 1e6).all()
    assert best == {"feasible": False, "objective": "iae_z1", "message": "no feasible evaluation"}
