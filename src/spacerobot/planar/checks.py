"""What the planar engine checks in a scenario, and the defaults it fills in.

:func:`check` refuses what a planar run cannot do (a reference of the wrong dimension, a
spatial-only field, a start of the wrong length, a log that would not fit in memory);
:func:`start` gives the initial configuration with the paper's default. Both run when a
:class:`~spacerobot.simulation.scenario.Scenario` is made, and compile nothing.

References
----------
Design notes (``docs/design.md``), sections 2.8 (integration) and 5.3 (initial conditions).
"""

from __future__ import annotations

from typing import Any

from spacerobot._errors import shown
from spacerobot.planar import layout
from spacerobot.planar.model import PAPER_Q0

__all__ = ["check", "start"]

#: Scenario fields that only spatial robots have (None, or "position" for ``task``).
_SPATIAL_ONLY = ("frame", "task_joints", "home", "desired_attitude")


def check(scenario: Any) -> None:
    """Refuse what a planar run of scenario ``s`` cannot do; ValueError naming the field."""
    s = scenario
    from spacerobot.simulation.scenario import check_memory

    n = s.robot.n_joints
    if s.true_robot.n_joints != n:
        raise ValueError(f"true_robot: has {s.true_robot.n_joints} joints, robot has {n}")
    if n < 2:
        raise ValueError("robot: end-effector tracking in the plane needs at least 2 joints")
    layout.check_controller(s.controller)
    if s.reference.dim != 2:
        raise ValueError(
            f"reference: a planar robot needs a planar reference, got {shown(s.reference.name)}"
        )
    for field in _SPATIAL_ONLY:
        if getattr(s, field) is not None:
            raise ValueError(f"{field}: applies to spatial robots only; leave it out")
    if s.task != "position":
        raise ValueError("task: applies to spatial robots only; leave it out")
    q0 = s.initial_condition.q0
    if q0 is None:
        if n != 2:
            raise ValueError(
                f"initial_condition.q0: required for a {n}-joint robot ({3 + n} values "
                f"[x0, y0, theta0, q1..q{n}])"
            )
    elif len(q0) != 3 + n:
        raise ValueError(
            f"initial_condition.q0: needs {3 + n} values [x0, y0, theta0, q1..q{n}], got {len(q0)}"
        )
    L = layout.network_size(s.controller, n)
    width = layout.log_layout(n, L, s.log_theta and L > 0, s.log_weights and L > 0)[2]
    check_memory(s, width, 4 * 2 + 3 * n)


def start(scenario: Any) -> tuple[tuple[float, ...], str | None]:
    """The initial configuration ``[x0, y0, theta0, q1..qn]`` of scenario ``s``: its own,
    else the paper's (:data:`PAPER_Q0`); and no note (the default is the paper's)."""
    s = scenario
    q0 = s.initial_condition.q0
    return (PAPER_Q0 if q0 is None else q0), None
