"""The planar engine's kernel families, for compiling them ahead of use.

A cold cache costs about a minute of compilation for the planar engine's three lockstep
kernels (one per controller family: the CNN L2 law with the exact dqbar/dt, with the command
filter, and the baselines; see ``benchmarks/RESULTS.md``). :func:`compile_kernels` compiles
(or loads) the families named; :func:`spacerobot.simulation.background.in_background` runs it
in a child process while a job does other work. One child compiles all three (:data:`GROUPS`):
two children (the exact family; the other two) cost 37 s more CPU in all, since each compiles
the functions the families share, and made the cold reproduction slower on two cores (112 s
against 101 s).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

__all__ = ["FAMILIES", "GROUPS", "compile_kernels"]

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
