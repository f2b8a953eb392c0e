"""Fill numba's disk cache with the lockstep kernels in child processes, while this one works.

A cold cache costs about a minute of compilation for the planar engine's three lockstep
kernels (one per controller family: the CNN L2 law with the exact dqbar/dt, with the command
filter, and the baselines; see ``benchmarks/RESULTS.md``). Compilation holds one core, so a
job that first has other work (the reproduction's paper cases and figures) can compile them
meanwhile: :func:`in_background` starts ``python -m spacerobot.simulation.precompile`` with
this process's environment (so the same ``NUMBA_CACHE_DIR``), and the job calls
:meth:`Background.wait` before it needs the kernels. One child compiles all three: two
children (the exact family; the other two) cost 37 s more CPU in all, since each compiles the
functions the families share, and made the cold reproduction slower on two cores (112 s
against 101 s). With a warm cache the child only loads the kernels (about a second). A failed
or killed child costs nothing but its time: the kernels then compile on first use, as always.

The children run with ``-P`` (nothing from the current folder shadows a module: a user's
``numba.py`` beside their results is never imported). The children die with their parent (``PR_SET_PDEATHSIG`` on Linux, and they are terminated
when the job ends or fails); they write nothing but numba's cache files.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence

__all__ = ["FAMILIES", "GROUPS", "Background", "compile_kernels", "in_background"]

_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


FAMILIES = ("exact", "filter", "baseline")
GROUPS = (FAMILIES,)  # one child for all: a second would compile the shared parts again


def compile_kernels(families: Sequence[str] = FAMILIES) -> None:
    """Compile (or load) planar lockstep kernels: a two-step batch of each family named.

    Parameters
    ----------
    families : sequence of str
        Among :data:`FAMILIES`: the CNN L2 law with the exact dqbar/dt, with the command filter,
        and the baselines (task-space PD stands for them: they share one kernel).
    """
    from spacerobot.control.controllers import CNNL2Controller, TaskSpacePD
    from spacerobot.planar.engine import MIN_LANES
    from spacerobot.scenarios import paper_scenario
    from spacerobot.simulation.runner import simulate_batch

    unknown = sorted(set(families) - set(FAMILIES))
    if unknown:
        raise ValueError(f"unknown kernel families {unknown}; choose among {list(FAMILIES)}")
    base = paper_scenario("C1")
    s = dataclasses.replace(base, t_final=2 * base.dt, log_every=1)
    controllers = {
        "exact": s.controller,
        "filter": CNNL2Controller(derivative="filter"),
        "baseline": TaskSpacePD(),
    }
    for family in families:
        simulate_batch([dataclasses.replace(s, controller=controllers[family])] * MIN_LANES,
                       threads=1)  # fmt: skip


def _die_with(parent: int) -> None:  # pragma: no cover - runs in the child
    """Exit at once if ``parent`` is gone; on Linux, be killed when it dies from now on."""
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:
        sys.exit(1)


@dataclasses.dataclass
class Background:
    """The child processes of :func:`in_background` (those that could start)."""

    processes: list[subprocess.Popen[bytes]]

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the children (at most ``timeout`` s in all); True if all finished compiling."""
        deadline = None if timeout is None else time.monotonic() + timeout
        ok = bool(self.processes)
        for process in self.processes:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            try:
                ok = process.wait(left) == 0 and ok
            except subprocess.TimeoutExpired:
                ok = False
        return ok

    def stop(self) -> None:
        """Terminate the children that still run, and reap them."""
        running = [p for p in self.processes if p.poll() is None]
        for process in running:
            process.terminate()
        for process in running:
            try:
                process.wait(5.0)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


@contextlib.contextmanager
def in_background(groups: Sequence[Sequence[str]] = GROUPS) -> Iterator[Background]:
    """Compile the lockstep kernels in child processes for the duration of the block.

    Parameters
    ----------
    groups : sequence of sequences of str
        One child per group, compiling the families of :data:`FAMILIES` it names in turn.

    Yields
    ------
    Background
        Call ``wait()`` before the kernels are needed; on leaving the block the children that
        still run are terminated.
    """
    handle = Background([])
    try:
        for group in groups:
            try:
                handle.processes.append(subprocess.Popen(
                    [sys.executable, "-P", "-m", "spacerobot.simulation.precompile",
                     str(os.getpid()), *group],
                    stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL, env=os.environ.copy(),
                ))  # fmt: skip
            except OSError:
                pass
        yield handle
    finally:
        handle.stop()


if __name__ == "__main__":  # pragma: no cover - the child of in_background
    _die_with(int(sys.argv[1]))
    compile_kernels(sys.argv[2:] or FAMILIES)
