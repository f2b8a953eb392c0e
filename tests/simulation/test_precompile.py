"""The background compile of the lockstep kernels (``spacerobot.simulation.precompile``):
its child process never outlives the block, and exits at once when its parent is not the
process that started it."""

from __future__ import annotations

import subprocess
import sys

from spacerobot.simulation import precompile


def test_the_child_is_stopped_and_reaped_on_leaving_the_block() -> None:
    with precompile.in_background() as kernels:
        process = kernels.process
        assert process is not None and process.poll() is None
    assert process.returncode is not None  # terminated (or finished) and reaped
    assert kernels.wait(0.0) is (process.returncode == 0)


def test_a_child_whose_parent_is_gone_exits_at_once() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "spacerobot.simulation.precompile", "1"],
        capture_output=True, timeout=120, check=False,
    )  # fmt: skip
    assert done.returncode == 1 and done.stderr == b""
