"""gamma* over a k1 x k2 grid (through the studies engine) and Theorem 4's region on that grid.

The grid runs C1 (the paper's plant and tau_d, matched start) at every (k1, k2) with
``spacerobot.studies.run_study``: the study file, its store, results table, figures and report
are written under ``OUT/studies/gamma_grid/`` (the study file beside it,
``OUT/studies/gamma_grid.toml``). For every grid point the corrected Theorem 4
conditions (19)-(20) are checked with the bounds along the C1 run and two choices of W_M: 1 and
the run's own ridge fit ``||W_i*_LS||_F^2``.

References
----------
Zhang et al. (2015), Theorem 4 and eq. (32); design notes (``docs/design.md``) sections 3 and 4.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from spacerobot.analysis import Bounds, check_gains

__all__ = ["K1_GRID", "K2_GRID", "grid_rows", "grid_study_file", "run_grid"]

#: k1 of the grid: the paper's four values (C2, C5, C1, C3).
K1_GRID = (1.0, 3.0, 10.0, 15.0)
#: k2 of the grid: the paper's 5 and 50, and a step on either side of 50.
K2_GRID = (5.0, 15.0, 50.0, 150.0)


def grid_study_file(
    horizon: float, k1s: Sequence[float] = K1_GRID, k2s: Sequence[float] = K2_GRID
) -> dict[str, Any]:
    """The study file (a dict to write as TOML) of the grid: C1 at every (k1, k2)."""
    return {
        "name": "gamma_grid",
        "base": {
            "name": "C1",
            "t_final": horizon,
            "controller": {"type": "cnn_l2"},
            "true_robot": {"uncertainty": "paper"},
            "disturbance": [{"type": "paper"}],
        },
        "seed": 2015,
        "grid": {"controller.k1": list(k1s), "controller.k2": list(k2s)},
    }


def run_grid(folder: Path, horizon: float) -> pd.DataFrame:
    """Run the grid study into ``folder`` (created; must not hold a study).

    Runs in this process (``workers = 1``, see :func:`spacerobot.reproduce.baselines.tune`).

    Returns
    -------
    pandas.DataFrame
        The engine's results table (``controller.k1``, ``controller.k2``, status, metrics).
    """
    import tomli_w

    from spacerobot.studies import run_study

    folder.parent.mkdir(parents=True, exist_ok=True)
    path = folder.with_suffix(".toml")  # beside its results folder, which the run creates
    path.write_text(tomli_w.dumps(grid_study_file(horizon)))
    return run_study(path, folder, workers=1, progress=False)


def _num(x: Any) -> float | None:
    if x is None:
        return None
    v = float(x)
    return v if math.isfinite(v) else None


def grid_rows(frame: pd.DataFrame, bounds: Bounds, gains: dict[str, float]) -> list[dict[str, Any]]:
    """One row per grid point: gamma* (both outputs) and Theorem 4's corrected gamma_min.

    Parameters
    ----------
    frame : pandas.DataFrame
        :func:`run_grid`'s table.
    bounds : Bounds
        The model bounds (along the C1 run).
    gains : dict
        eta1, eta2, rho1 of the law.

    Returns
    -------
    list of dict
        ``k1``, ``k2``, ``status``, ``gamma_star_ls``, ``gamma_star_ls_z1``, ``rms_z1_5_10``,
        ``W_M1_ls``, ``W_M2_ls``, ``gamma_min_WM1`` (W_M = 1), ``gamma_min_LS`` (W_M from the
        fit; None: infeasible for every gamma) and ``certified_LS`` (the corrected conditions
        hold at the run's gamma*_LS with the fitted W_M).
    """
    kw = {k: gains[k] for k in ("eta1", "eta2", "rho1")}
    rows = []
    for _, r in frame.sort_values(["controller.k1", "controller.k2"]).iterrows():
        k1, k2 = float(r["controller.k1"]), float(r["controller.k2"])
        g = _num(r.get("gamma_star_ls"))
        wm = (_num(r.get("W1_ls_fro2")), _num(r.get("W2_ls_fro2")))
        one = check_gains(k1, k2, bounds=bounds, **kw)
        row = {
            "k1": k1, "k2": k2, "status": str(r["status"]), "gamma_star_ls": g,
            "gamma_star_ls_z1": _num(r.get("gamma_star_ls_z1")),
            "rms_z1_5_10": _num(r.get("rms_z1_5_10")), "W_M1_ls": wm[0], "W_M2_ls": wm[1],
            "gamma_min_WM1": one.gamma_min_corrected, "gamma_min_LS": None, "certified_LS": None,
        }  # fmt: skip
        if wm[0] is not None and wm[1] is not None:
            ls = check_gains(k1, k2, bounds=bounds, W_M1=wm[0], W_M2=wm[1], **kw)
            row["gamma_min_LS"] = ls.gamma_min_corrected
            if g is not None:
                at = check_gains(k1, k2, bounds=bounds, W_M1=wm[0], W_M2=wm[1], gamma=g, **kw)
                row["certified_LS"] = bool(at.feasible_corrected)
        rows.append(row)
    return rows
