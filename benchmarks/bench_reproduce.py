"""Wall time of ``spacerobot reproduce``: full from a cold numba cache, and quick warm.

Run ``python benchmarks/bench_reproduce.py`` (``--only full`` or ``--only quick``). Each run is a
fresh ``python -m spacerobot.cli reproduce`` process into a temporary folder (removed after):

* full, cold: ``NUMBA_CACHE_DIR`` is a new empty folder, so every kernel compiles;
* quick, warm: the same cache folder, now filled (a second process, as a user's next run).

Prints the machine (with its load average before and after each run), the wall time of each
process and the stages ``summary.json`` records: the paper's cases (their first run compiles),
the verdict stage (tuning, Monte Carlo, grid, claims) and the whole job, and the verdict
stage's parts (the budget and tuning of every controller on the training plants, the Monte
Carlo, the gamma* grid, the empirical L2 gain, the claims over the bootstrap seeds, the claim
panels and figures), so the cost of each section is on record.

Targets (issue 12): full (N >= 100 plants) <= 120 s cold, quick (N >= 30) <= 30 s warm.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import machine


def _once(mode: str, cache: Path, out: Path) -> dict[str, float]:
    env = os.environ | {"NUMBA_CACHE_DIR": str(cache)}
    cmd = [sys.executable, "-m", "spacerobot.cli", "reproduce", "--out", str(out)]
    if mode == "quick":
        cmd.append("--quick")
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    run = json.loads((out / "summary.json").read_text())["run"]
    return {
        "wall_s": wall,
        "job_s": run["wall_time_s"],
        "cases_s": run["simulation_time_s"],
        "verdicts_s": run["verdict_time_s"],
        "load_before": load0,
        "load_after": os.getloadavg()[0],
        "plants": json.loads((out / "summary.json").read_text())["population"]["n"],
        "parts": run.get("verdict_stage_times_s", {})
        | {"claim panels and verdict figures": run.get("verdict_figures_time_s", float("nan"))},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=("full", "quick"), help="run one of the two")
    args = parser.parse_args()
    print(machine(load=True))
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "numba-cache"
        cache.mkdir()
        modes = [args.only] if args.only else ["full", "quick"]
        if modes == ["quick"]:  # warm the cache first
            _once("quick", cache, Path(tmp) / "warm")
        for mode in modes:
            r = _once(mode, cache, Path(tmp) / mode)
            state = "cold cache" if mode == "full" else "warm cache"
            print(
                f"{mode} ({state}, {r['plants']} plants): {r['wall_s']:.1f} s wall "
                f"(job {r['job_s']:.1f} s: cases {r['cases_s']:.1f} s, verdict stage "
                f"{r['verdicts_s']:.1f} s); load {r['load_before']:.1f} -> {r['load_after']:.1f}"
            )
            for part, sec in r["parts"].items():
                print(f"    {part}: {sec:.1f} s")


if __name__ == "__main__":
    main()
