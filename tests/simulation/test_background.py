"""The background compile of kernels (``spacerobot.simulation.background``, the planar
families of ``spacerobot.planar.precompile``): its child processes never outlive the block,
each compiles the families it is given, and a child exits at once when its parent is not the
process that started it."""

from __future__ import annotations

import subprocess
import sys

import pytest

from spacerobot.planar import precompile
from spacerobot.simulation import background


def test_the_children_are_stopped_and_reaped_on_leaving_the_block() -> None:
    with background.in_background("planar", precompile.GROUPS) as kernels:
        processes = list(kernels.processes)
        assert len(processes) == len(precompile.GROUPS)
        assert all(p.poll() is None for p in processes)
    assert all(p.returncode is not None for p in processes)  # terminated or finished, reaped
    assert kernels.wait(0.0) is all(p.returncode == 0 for p in processes)


def test_the_groups_cover_every_family_once() -> None:
    named = [f for group in precompile.GROUPS for f in group]
    assert sorted(named) == sorted(precompile.FAMILIES)


def test_a_child_compiles_its_families_and_exits_0() -> None:
    with background.in_background("planar", [["baseline"]]) as kernels:
        assert kernels.wait(300.0)
    with background.in_background("planar", []) as none:
        assert none.processes == [] and not none.wait(0.0)  # nothing started: not compiled


def test_an_unknown_family_or_kind_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown kernel families \\['fast'\\]"):
        background.compile_kernels("planar", ["fast"])
    with pytest.raises(ValueError, match="kind: unknown 'conical'"):
        background.compile_kernels("conical", ["exact"])


def test_a_child_whose_parent_is_gone_exits_at_once() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "spacerobot.simulation.background", "1", "planar"],
        capture_output=True, timeout=120, check=False,
    )  # fmt: skip
    assert done.returncode == 1 and done.stderr == b""
