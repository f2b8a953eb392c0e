"""Fill numba's disk cache with the lockstep kernels in a child process, while this one works.

A cold cache costs about a minute of compilation for the planar engine's three lockstep
kernels (one per controller family: the CNN L2 law with the exact dqbar/dt, with the command
filter, and the baselines; see ``benchmarks/RESULTS.md``). Compilation holds one core, so a
job that first has other work (the reproduction's paper cases and figures) can compile them on
the other core meanwhile: :func:`in_background` starts ``python -m
spacerobot.simulation.precompile`` with this process's environment (so the same
``NUMBA_CACHE_DIR``), and the job calls :meth:`Background.wait` before it needs the kernels.
With a warm cache the child only loads them (about a second). A failed or killed child costs
nothing but its time: the kernels then compile on first use, as always.

The child dies with its parent (``PR_SET_PDEATHSIG`` on Linux, and it is terminated when the
job ends or fails); it writes nothing but numba's cache files.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import subprocess
import sys
from collections.abc import Iterator

__all__ = ["Background", "compile_kernels", "in_background"]

_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def compile_kernels() -> None:
    """Compile (or load) the planar lockstep kernels: a two-step batch of each family."""
    from spacerobot.control.controllers import CNNL2Controller, TaskSpacePD
    from spacerobot.planar.engine import MIN_LANES
    from spacerobot.scenarios import paper_scenario
    from spacerobot.simulation.runner import simulate_batch

    base = paper_scenario("C1")
    s = dataclasses.replace(base, t_final=2 * base.dt, log_every=1)
    for controller in (s.controller, CNNL2Controller(derivative="filter"), TaskSpacePD()):
        simulate_batch([dataclasses.replace(s, controller=controller)] * MIN_LANES, threads=1)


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
    """The child process of :func:`in_background` (None where it could not start)."""

    process: subprocess.Popen[bytes] | None

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the child (at most ``timeout`` s); True if it finished compiling."""
        if self.process is None:
            return False
        try:
            return self.process.wait(timeout) == 0
        except subprocess.TimeoutExpired:
            return False

    def stop(self) -> None:
        """Terminate the child if it still runs, and reap it."""
        if self.process is None or self.process.poll() is not None:
            return
        self.process.terminate()
        try:
            self.process.wait(5.0)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


@contextlib.contextmanager
def in_background() -> Iterator[Background]:
    """Compile the lockstep kernels in a child process for the duration of the block.

    Yields
    ------
    Background
        Call ``wait()`` before the kernels are needed; on leaving the block a child that
        still runs is terminated.
    """
    try:
        process: subprocess.Popen[bytes] | None = subprocess.Popen(
            [sys.executable, "-m", "spacerobot.simulation.precompile", str(os.getpid())],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=os.environ.copy(),
        )
    except OSError:
        process = None
    handle = Background(process)
    try:
        yield handle
    finally:
        handle.stop()


if __name__ == "__main__":  # pragma: no cover - the child of in_background
    _die_with(int(sys.argv[1]))
    compile_kernels()
