"""What the benchmarks share: the machine they ran on and interleaved median rates.

The scripts in this folder import it as ``_common`` (``python benchmarks/bench_x.py`` puts this
folder first on ``sys.path``).
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable

import numba
import numpy as np


def cpu_model() -> str:
    """The CPU model name from /proc/cpuinfo (or the platform's processor string)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def machine(*versions: tuple[str, str], load: bool = False) -> str:
    """One line naming the machine and the software versions.

    Python, numpy and numba are always named; ``versions`` adds ``(name, version)`` pairs after
    them. ``load`` adds the 1-minute load average after the core count.
    """
    cores = f"{os.cpu_count()} cores"
    if load:
        average = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
        cores += f" (load {average:.1f})"
    software = [
        f"Python {platform.python_version()}",
        f"numpy {np.__version__}",
        f"numba {numba.__version__}",
        *(f"{name} {version}" for name, version in versions),
    ]
    return f"{platform.platform()}; {cpu_model()}; {cores}; {', '.join(software)}"


def median_rates(
    runs: dict[str, tuple[Callable[[], object], int]], repeats: int
) -> dict[str, float]:
    """Evaluations per second of each ``run()`` (count evaluations), median over repeats.

    Every run is called once to warm up (numba compilation, caches); the timed repeats then
    interleave the runs, so a change of machine load affects all of them alike.
    """
    for run, _ in runs.values():
        run()
    times: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(repeats):
        for name, (run, _) in runs.items():
            start = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - start)
    return {name: runs[name][1] / statistics.median(times[name]) for name in runs}
