"""An interrupted or killed reproduction leaves no process behind and no folder: the child that
compiles the lockstep kernels (:mod:`spacerobot.simulation.background`) goes with the job.

A new numba cache folder holds the child in its minute of compilation, so it is still running
when the job is stopped (two seconds in, while the job compiles its own first kernel).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow


def _children(parent: int) -> list[int]:
    """Pids of live precompile children started by ``parent`` (their argv names it)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if b"spacerobot.simulation.background" in argv and str(parent).encode() in argv:
            if state != "Z":
                found.append(int(entry.name))
    return found


def _start(tmp_path: Path) -> subprocess.Popen[bytes]:
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    env = os.environ | {"NUMBA_CACHE_DIR": str(cache)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "spacerobot.cli", "reproduce", "--quick", "--no-progress",
         "--out", str(tmp_path / "out")],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    deadline = time.monotonic() + 60
    while not _children(proc.pid):
        assert proc.poll() is None and time.monotonic() < deadline, "no precompile child"
        time.sleep(0.05)
    time.sleep(2.0)
    assert _children(proc.pid), "the child finished before the test could stop the job"
    return proc


def _gone(parent: int, within: float = 10.0) -> bool:
    deadline = time.monotonic() + within
    while _children(parent):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_ctrl_c_stops_the_compiling_child_and_writes_nothing(tmp_path: Path) -> None:
    proc = _start(tmp_path)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert (proc.returncode, stderr) == (130, b"spacerobot: interrupted\n")
    assert _gone(proc.pid)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["numba-cache"]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc, PDEATHSIG")
def test_kill_9_of_the_job_takes_the_compiling_child_with_it(tmp_path: Path) -> None:
    proc = _start(tmp_path)
    proc.kill()
    proc.communicate(timeout=60)
    assert _gone(proc.pid)
