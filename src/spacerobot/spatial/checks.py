"""What the spatial engine checks in a scenario, and the defaults it fills in.

:func:`check` refuses what a spatial run cannot do (a true plant of another tree, an unknown
task or frame, task joints out of range, a home or desired attitude of the wrong length (or an
attitude that is no rotation), a
zero base quaternion, a log that would not fit in memory); :func:`start` gives the initial
configuration: the scenario's own (its base quaternion renormalised), else the base at the
origin with the joints at ``home``, else at zero, else bent where zero is singular for the
task (:func:`spacerobot.spatial.closed_form.start_configuration`). Both run when a
:class:`~spacerobot.simulation.scenario.Scenario` is made, and compile nothing.

References
----------
Design notes (``docs/design.md``), section 5.3 (initial conditions).
"""

from __future__ import annotations

import math
from typing import Any

from spacerobot import _validate
from spacerobot._arrays import MIN_QUATERNION_NORM
from spacerobot.spatial import layout

__all__ = ["check", "start"]


def check(scenario: Any) -> None:
    """Refuse what a spatial run of scenario ``s`` cannot do; ValueError naming the field."""
    s = scenario
    from spacerobot.simulation.scenario import TASKS, check_memory

    n = s.robot.n_joints
    if (
        s.true_robot.n_joints != n
        or s.true_robot.parents != s.robot.parents
        or s.true_robot.mimic != s.robot.mimic
    ):
        raise ValueError("true_robot: must have the nominal robot's tree (and its mimic joints)")
    layout.check_controller(s.controller)
    s.robot.frame_id(s.frame)
    if s.task not in TASKS:
        raise ValueError(f"task: unknown {_validate.shown(s.task)}; choose one of {tuple(TASKS)}")
    if s.reference.dim != 3:
        raise ValueError(
            f"reference: a spatial robot needs a 3-D reference, got {_validate.shown(s.reference.name)}"
        )
    if s.task_joints is not None:
        _validate.set_field(s, "task_joints", _task_joints(s, n))
    _fixed_lengths(s, n)
    q0 = s.initial_condition.q0
    if q0 is not None:
        if len(q0) != s.robot.nq:
            raise ValueError(f"initial_condition.q0: needs {s.robot.nq} values, got {len(q0)}")
        norm = math.sqrt(sum(v * v for v in q0[3:7]))
        if not norm >= MIN_QUATERNION_NORM:
            raise ValueError(
                f"initial_condition.q0: the base quaternion q0[3:7] is zero (norm {norm:.3g}); "
                "give a unit quaternion (x, y, z, w), e.g. [0, 0, 0, 1]"
            )
    if s.log_weights:
        raise ValueError("log_weights: applies to planar robots only; leave it out")
    check_memory(s, layout.log_width(n, s.task_dim), 4 * 3 + 3 * n)


def _task_joints(s: Any, n: int) -> tuple[int, ...]:
    """The scenario's task joints as distinct indices in 0..n-1, enough for its task."""
    try:
        tj = tuple(_validate.index("task_joints", j) for j in s.task_joints)
    except TypeError:
        raise ValueError(
            f"task_joints: expected joint indices, got {_validate.shown(s.task_joints)}"
        ) from None
    if not tj or len(set(tj)) != len(tj) or not all(0 <= j < n for j in tj):
        raise ValueError(f"task_joints: expected distinct joint indices in 0..{n - 1}")
    if len(tj) < s.task_dim:
        raise ValueError(f"task_joints: the {s.task} task needs at least {s.task_dim} joints")
    return tj


def _fixed_lengths(s: Any, n: int) -> None:
    """``home`` (n) and ``desired_attitude`` (9) as tuples of finite floats of their length;
    the desired attitude a rotation, for the pose task."""
    from spacerobot.simulation.scenario import numbers

    for field, size in (("home", n), ("desired_attitude", 9)):
        value = getattr(s, field)
        if value is not None:
            tup = numbers(field, value)
            if len(tup) != size:
                raise ValueError(f"{field}: expected {size} finite numbers, got {len(tup)}")
            _validate.set_field(s, field, tup)
    if s.desired_attitude is not None and s.task != "pose":
        raise ValueError('desired_attitude: applies to the pose task only; set task = "pose"')
    if s.desired_attitude is not None:
        _validate.rotation("desired_attitude", s.desired_attitude)


def start(scenario: Any) -> tuple[tuple[float, ...], str | None]:
    """The initial configuration ``[p0, quat0, q_m]`` of scenario ``s`` and, where the joints
    were bent away from a singular zero, one line saying so (else None)."""
    s = scenario
    q0 = s.initial_condition.q0
    if q0 is None:
        from spacerobot.spatial.closed_form import start_configuration

        return start_configuration(
            s.robot, s.home, frame=s.frame, task_joints=s.task_joints,
            threshold=s.singularity_threshold,
        )  # fmt: skip
    import numpy as np

    arr = np.array(q0)
    arr[3:7] /= np.linalg.norm(arr[3:7])
    return tuple(float(v) for v in arr), None
