"""A one-line progress display on stderr: step i/N, the current task and the elapsed time.

On a terminal the line is redrawn in place; otherwise (a log file, a pipe) each step is one line.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """Step counter that prints ``[ i/N] task (elapsed)``.

    Parameters
    ----------
    total : int
        N, the number of steps.
    enabled : bool
        False prints nothing.
    stream : text stream, optional
        Default ``sys.stderr``.
    """

    def __init__(self, total: int, *, enabled: bool = True, stream: TextIO | None = None) -> None:
        self.total = total
        self.enabled = enabled
        self.stream = sys.stderr if stream is None else stream
        self.done = 0
        self.start = time.perf_counter()
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._width = 0

    @property
    def elapsed(self) -> float:
        """Seconds since the display was created."""
        return time.perf_counter() - self.start

    def step(self, task: str) -> None:
        """Announce the next step (counts it as started)."""
        self.done = min(self.done + 1, self.total)
        self._write(
            f"[{self.done:>{len(str(self.total))}}/{self.total}] {task} ({self.elapsed:.1f} s)"
        )

    def finish(self, message: str) -> None:
        """Print a final line."""
        self._write(f"{message} ({self.elapsed:.1f} s)", final=True)

    def _write(self, line: str, *, final: bool = False) -> None:
        if not self.enabled:
            return
        if self._tty:
            pad = " " * max(0, self._width - len(line))
            self.stream.write("\r" + line + pad + ("\n" if final else ""))
            self._width = 0 if final else len(line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()
