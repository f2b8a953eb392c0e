"""Start-up time of the command line against a bare interpreter, and of a first simulation.

Run ``python benchmarks/bench_startup.py`` (options: ``--help``). Prints the machine, then the
median wall time of ``--repeats`` fresh processes each, interleaved (so load changes hit all
alike):

* ``python -c pass`` (the bare interpreter, the baseline);
* ``python -c "import spacerobot"``;
* ``spacerobot --version``, ``spacerobot --help``, ``spacerobot list``, ``spacerobot schema``
  and ``spacerobot validate examples/paper_C1.toml`` (no numba, no kernels);
* a new process on a warm numba cache: import and a first 20-s C1 run;
* the warm command a user types, ``spacerobot simulate examples/paper_C1.toml --out D`` (it
  writes CSV and Parquet into a fresh folder each time);
* the cold first runs (``--cold``, one each, the numba cache in a fresh ``NUMBA_CACHE_DIR``,
  as after ``pip install .``): ``spacerobot simulate examples/paper_C1.toml`` and
  ``examples/spatial_sat7.toml``, each into a fresh ``--out``;
* the warm C1 simulation itself, in process (median of ``--repeats`` after a warm-up), here and,
  with ``--baseline PYTHON`` (an interpreter with an earlier spacerobot installed), there, in
  the same run.

Targets (issue 19): ``--version`` at most 0.15 s over the bare interpreter; the warm CLI C1 at
most 1.0 s; the cold C1 at most 10 s and the cold sat7 at most 20 s; the warm C1 simulation no
slower than before. The differences to the bare interpreter are what the first is about.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

import _common as common
import spacerobot

ROOT = Path(__file__).resolve().parents[1]
CLI = "from spacerobot.cli import main; import sys; sys.exit(main(sys.argv[1:]))"
C1 = (
    "import spacerobot as sr, time; t = time.perf_counter(); "
    "r = sr.simulate(sr.paper_scenario('C1')); assert r.ok"
)
COMMANDS: dict[str, list[str]] = {
    "python -c pass (bare)": ["-c", "pass"],
    "import spacerobot": ["-c", "import spacerobot"],
    "spacerobot --version": ["-c", CLI, "--version"],
    "spacerobot --help": ["-c", CLI, "--help"],
    "spacerobot list": ["-c", CLI, "list"],
    "spacerobot schema": ["-c", CLI, "schema"],
    "spacerobot validate paper_C1.toml": ["-c", CLI, "validate", str(ROOT / "examples" / "paper_C1.toml")],
    "new process: import + first C1 (warm cache)": ["-c", C1],
}  # fmt: skip


SIMULATE_C1 = (
    "import spacerobot as sr, time, statistics, sys; s = sr.paper_scenario('C1'); sr.simulate(s); "
    "ts = []\nfor _ in range(int(sys.argv[1])):\n    t = time.perf_counter(); sr.simulate(s); "
    "ts.append(time.perf_counter() - t)\nprint(statistics.median(ts))"
)


def _once(args: list[str], env: dict[str, str] | None = None, python: str | None = None) -> float:
    t0 = time.perf_counter()
    subprocess.run([python or sys.executable, *args], check=True, capture_output=True, env=env)
    return time.perf_counter() - t0


def _cli_simulate(example: str, out: Path) -> list[str]:
    return ["-c", CLI, "simulate", str(ROOT / "examples" / example), "--out", str(out)]


def _cold(example: str, folder: Path) -> float:
    """One run of the CLI on a fresh numba cache (a new NUMBA_CACHE_DIR)."""
    import os

    cache = folder / f"cache-{example}"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    return _once(_cli_simulate(example, folder / f"cold-{example}"), env=env)


def _warm_simulate(python: str, repeats: int) -> float:
    """Median in-process time of sr.simulate(C1) with ``python``'s spacerobot (warm cache)."""
    out = subprocess.run([python, "-c", SIMULATE_C1, str(repeats)], check=True,
                         capture_output=True, text=True)  # fmt: skip
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15, help="processes per command")
    parser.add_argument("--cold", action="store_true", help="also the cold first runs (slow)")
    parser.add_argument("--baseline", help="an interpreter with the spacerobot to compare")
    args = parser.parse_args()
    import tempfile

    print(common.machine(("spacerobot", spacerobot.__version__), load=True))
    tmp = Path(tempfile.mkdtemp(prefix="bench_startup-"))
    cold: dict[str, float] = {}
    if args.cold:  # first, before anything warms a cache these runs could read
        for example in ("paper_C1.toml", "spatial_sat7.toml"):
            cold[example] = _cold(example, tmp)
    _once(COMMANDS["new process: import + first C1 (warm cache)"])  # warm the numba cache
    commands = {**COMMANDS, "spacerobot simulate paper_C1.toml --out D (warm)": []}
    times: dict[str, list[float]] = {k: [] for k in commands}
    for r in range(args.repeats):
        for name, argv in COMMANDS.items():
            times[name].append(_once(argv))
        name = "spacerobot simulate paper_C1.toml --out D (warm)"
        times[name].append(_once(_cli_simulate("paper_C1.toml", tmp / f"warm-{r}")))
    bare = statistics.median(times["python -c pass (bare)"])
    print(f"{'command':46s} {'median':>9s} {'over bare':>10s}")
    for name, values in times.items():
        med = statistics.median(values)
        print(f"{name:46s} {med:8.3f}s {med - bare:+9.3f}s")
    version = statistics.median(times["spacerobot --version"]) - bare
    first = statistics.median(times["new process: import + first C1 (warm cache)"])
    print(f"target --version <= 0.15 s over bare: {version:.3f} s "
          f"({'met' if version <= 0.15 else 'missed'})")  # fmt: skip
    cli = statistics.median(times["spacerobot simulate paper_C1.toml --out D (warm)"])
    print(f"new process + first C1 (warm cache): {first:.3f} s")
    print(f"target warm CLI C1 --out D <= 1.0 s: {cli:.3f} s ({'met' if cli <= 1.0 else 'missed'})")
    for example, limit in (("paper_C1.toml", 10.0), ("spatial_sat7.toml", 20.0)):
        if example in cold:
            t = cold[example]
            print(f"target cold first run of {example} <= {limit:g} s: {t:.1f} s "
                  f"({'met' if t <= limit else 'missed'})")  # fmt: skip
    here = _warm_simulate(sys.executable, args.repeats)
    line = f"warm C1 sr.simulate in process (median of {args.repeats}): {here:.3f} s"
    if args.baseline:
        there = _warm_simulate(args.baseline, args.repeats)
        line += f"; baseline {there:.3f} s; ratio {here / there:.2f} (<= 1: no slower)"
    print(line)


if __name__ == "__main__":
    main()
