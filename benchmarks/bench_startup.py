"""Start-up time of the command line against a bare interpreter, and of a first simulation.

Run ``python benchmarks/bench_startup.py`` (options: ``--help``). Prints the machine, then the
median wall time of ``--repeats`` fresh processes each, interleaved (so load changes hit all
alike):

* ``python -c pass`` (the bare interpreter, the baseline);
* ``python -c "import spacerobot"``;
* ``spacerobot --version``, ``spacerobot --help``, ``spacerobot list``, ``spacerobot schema``
  and ``spacerobot validate examples/paper_C1.toml`` (no numba, no kernels);
* a new process on a warm numba cache: import and a first 20-s C1 run.

Targets (issues): ``--version`` at most 0.15 s over the bare interpreter; the new-process C1
at most 1 s. The differences to the bare interpreter are what the targets are about.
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


def _once(args: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, *args], check=True, capture_output=True)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15, help="processes per command")
    args = parser.parse_args()
    print(common.machine(("spacerobot", spacerobot.__version__), load=True))
    _once(COMMANDS["new process: import + first C1 (warm cache)"])  # warm the numba cache
    times: dict[str, list[float]] = {k: [] for k in COMMANDS}
    for _ in range(args.repeats):
        for name, argv in COMMANDS.items():
            times[name].append(_once(argv))
    bare = statistics.median(times["python -c pass (bare)"])
    print(f"{'command':46s} {'median':>9s} {'over bare':>10s}")
    for name, values in times.items():
        med = statistics.median(values)
        print(f"{name:46s} {med:8.3f}s {med - bare:+9.3f}s")
    version = statistics.median(times["spacerobot --version"]) - bare
    first = statistics.median(times["new process: import + first C1 (warm cache)"])
    print(f"target --version <= 0.15 s over bare: {version:.3f} s "
          f"({'met' if version <= 0.15 else 'missed'})")  # fmt: skip
    print(f"target new process + first C1 <= 1 s: {first:.3f} s "
          f"({'met' if first <= 1.0 else 'missed'})")  # fmt: skip


if __name__ == "__main__":
    main()
