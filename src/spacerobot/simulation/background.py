"""Fill numba's disk cache in child processes while this one works.

A cold cache costs tens of seconds of compilation (see ``benchmarks/RESULTS.md``), and
compilation holds one core, so a job that first has other work (the reproduction's paper cases
and figures) can have an engine's kernels compiled meanwhile: :func:`in_background` starts
``python -P -m spacerobot.simulation.background PID KIND FAMILY...`` with this process's
environment (so the same ``NUMBA_CACHE_DIR``); the child asks the engine of ``KIND`` to compile
the kernel families named (``compile_kernels`` of the engine's ``precompile`` module, e.g.
:mod:`spacerobot.planar.precompile`), and the job calls :meth:`Background.wait` before it needs
them. With a warm cache the child only loads the kernels (about a second). A failed or killed
child costs nothing but its time: the kernels then compile on first use, as always.

The children run with ``-P`` (nothing from the current folder shadows a module: a user's
``numba.py`` beside their results is never imported). The children die with their parent
(``PR_SET_PDEATHSIG`` on Linux, and they are terminated when the job ends or fails); they
write nothing but numba's cache files.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import os
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence

from spacerobot._errors import shown
from spacerobot.engines import ENGINES

__all__ = ["Background", "compile_kernels", "in_background"]

_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def compile_kernels(kind: str, families: Sequence[str]) -> None:
    """Compile (or load) the kernel families named of the engine of ``kind``."""
    if kind not in ENGINES:
        raise ValueError(f"kind: unknown {shown(kind)}; choose one of {', '.join(ENGINES)}")
    module = importlib.import_module(f"{ENGINES[kind]}.precompile")
    module.compile_kernels(families)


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
def in_background(kind: str, groups: Sequence[Sequence[str]]) -> Iterator[Background]:
    """Compile kernels of the engine of ``kind`` in child processes for the duration of the
    block.

    Parameters
    ----------
    kind : str
        The engine, "planar" or "spatial".
    groups : sequence of sequences of str
        One child per group, compiling the kernel families it names in turn (the engine's
        ``precompile.FAMILIES``).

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
                    [sys.executable, "-P", "-m", "spacerobot.simulation.background",
                     str(os.getpid()), kind, *group],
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
    compile_kernels(sys.argv[2], sys.argv[3:])
