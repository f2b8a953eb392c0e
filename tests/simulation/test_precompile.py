"""The background compile of the lockstep kernels (``spacerobot.simulation.precompile``):
its child processes never outlive the block, each compiles the families it is given, and a
child exits at once when its parent is not the process that started it."""

from __future__ import annotations

import subprocess
import sys

import pytest

from spacerobot.simulation import precompile


def test_the_children_are_stopped_and_reaped_on_leaving_the_block() -> None:
    with precompile.in_background() as kernels:
        processes = list(kernels.processes)
        assert len(processes) == len(precompile.GROUPS)
        assert all(p.poll() is None for p in processes)
    assert all(p.returncode is not None for p in processes)  # terminated or finished, reaped
    assert kernels.wait(0.0) is all(p.returncode == 0 for p in processes)


def test_the_groups_cover_every_family_once() -> None:
    named = [f for group in precompile.GROUPS for f in group]
    assert sorted(named) == sorted(precompile.FAMILIES)


def test_a_child_compiles_its_families_and_exits_0() -> None:
    with precompile.in_background([["baseline"]]) as kernels:
        assert kernels.wait(300.0)
    with precompile.in_background([]) as none:
        assert none.processes == [] and not none.wait(0.0)  # nothing started: not compiled


def test_an_unknown_family_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown kernel families \\['fast'\\]"):
        precompile.compile_kernels(["fast"])


def test_a_child_whose_parent_is_gone_exits_at_once() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "spacerobot.simulation.precompile", "1"],
        capture_output=True, timeout=120, check=False,
    )  # fmt: skip
    assert done.returncode == 1 and done.stderr == b""
