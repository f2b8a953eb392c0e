"""Tests of the one :class:`Scenario` for both robot kinds: its checks and its defaults.

The checks happen when the scenario is made, before anything is allocated: the memory the run
will need (the log and the stage tables), the fields of the other kind of robot, the start.
Faults work on both kinds: the spatial engine applies ``eta tau + b`` as the planar one does.
"""

from __future__ import annotations

import dataclasses
import tracemalloc

import numpy as np
import pytest

import spacerobot as sr
from spacerobot.planar.model import PAPER_Q0
from spacerobot.simulation.scenario import MAX_RUN_BYTES

replace = dataclasses.replace


def test_memory_is_checked_before_allocating():
    """A run whose log needs tens of GiB (4e6 steps, every weight logged at every step) is
    refused when the scenario is made, naming log_every, with next to no memory used."""
    base = sr.paper_scenario("C1", t_final=1.0)
    tracemalloc.start()
    with pytest.raises(ValueError, match=r"log_every: the run would need \d+\.\d GiB"):
        replace(base, t_final=4000.0, log_every=1, log_weights=True)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 10 * 1024**2
    fine = replace(base, t_final=4000.0, log_every=1000)  # the same run, logged less often
    assert fine.n_steps == 4_000_000


def test_memory_limit_is_the_stated_one():
    """Below the stated limit is accepted, above refused: 8 bytes x (log rows x width + stage
    rows x table width). C1 logs 106 columns (51 + Theta's 55) and tabulates 14 per stage row:
    3e6 steps logged at every step need 3.0 GiB < 4 GiB; with every weight (+ 220 columns) 7.9 GiB."""
    from spacerobot.planar import layout

    s = sr.paper_scenario("C1", t_final=1.0)
    assert layout.log_layout(2, 55, True, False)[2] == 106
    assert layout.log_layout(2, 55, True, True)[2] == 106 + 220
    assert MAX_RUN_BYTES == 4 * 1024**3
    replace(s, t_final=3000.0, log_every=1)
    with pytest.raises(ValueError, match=r"log_every: the run would need 7\.9 GiB"):
        replace(s, t_final=3000.0, log_every=1, log_weights=True)


def test_planar_defaults_are_resolved():
    s = sr.paper_scenario("C1")
    assert s.kind == "planar" and s.initial_condition.q0 == PAPER_Q0 and s.task_dim == 2
    robot = sr.planar_robot(40, 6, 0.5, [3, 2, 2], [0.2, 0.1, 0.1], [0.5] * 3, [0.5] * 3)
    with pytest.raises(ValueError, match=r"initial_condition\.q0: required for a 3-joint robot"):
        sr.Scenario(robot=robot, true_robot=robot, controller=sr.CNNL2Controller(),
                    reference=sr.Circle(centre=(0.0, 0.0)))  # fmt: skip


def test_spatial_defaults_are_resolved():
    """The spatial start is the base at the origin with the joints at home; a quaternion is
    renormalised, a zero one refused."""
    s = sr.circle_scenario("satellite_7dof", t_final=0.1)
    assert s.kind == "spatial" and s.task_dim == 3
    q0 = np.array(s.initial_condition.q0)
    assert np.array_equal(q0[7:], sr.ROBOT_PRESETS["satellite_7dof"].home)
    odd = q0.copy()
    odd[3:7] = [0.0, 0.0, 0.0, 2.0]
    again = replace(s, initial_condition=sr.InitialCondition(q0=tuple(odd)))
    assert again.initial_condition.q0[3:7] == (0.0, 0.0, 0.0, 1.0)
    odd[3:7] = 0.0
    with pytest.raises(ValueError, match=r"initial_condition\.q0: the base quaternion .* zero"):
        replace(s, initial_condition=sr.InitialCondition(q0=tuple(odd)))


@pytest.mark.parametrize(
    ("changes", "field"),
    [({"frame": "tool"}, "frame"), ({"task": "pose"}, "task"), ({"home": (0.0, 1.0)}, "home")],
)
def test_planar_refuses_spatial_fields(changes, field):
    with pytest.raises(ValueError, match=f"{field}: applies to spatial robots only"):
        replace(sr.paper_scenario("C1", t_final=0.1), **changes)


def test_kinds_cannot_mix():
    planar = sr.paper_scenario("C1", t_final=0.1)
    spatial = sr.circle_scenario("satellite_7dof", t_final=0.1)
    with pytest.raises(ValueError, match="true_robot: must be the same kind"):
        replace(planar, true_robot=spatial.robot)
    with pytest.raises(ValueError, match="reference: a spatial robot needs a 3-D reference"):
        replace(spatial, reference=planar.reference)
    with pytest.raises(ValueError, match="reference: a planar robot needs a planar reference"):
        replace(planar, reference=spatial.reference)
    with pytest.raises(ValueError, match="log_weights: applies to planar robots only"):
        replace(spatial, log_weights=True)


@pytest.mark.parametrize(("field", "value"), [("t_final", True), ("dt", None), ("log_every", 2.0)])
def test_booleans_and_none_are_not_numbers(field, value):
    with pytest.raises(ValueError, match=field):
        replace(sr.paper_scenario("C1", t_final=0.1), **{field: value})


def test_spatial_actuator_fault():
    """ActuatorFault(joint 3, from 0.5 s, effectiveness 0.5, bias 0.1) on the 7-joint arm:
    tau_m = 0.5 tau + 0.1 on joint 3 from 0.5 s (exact), tau_m = tau elsewhere and before; the
    run is bit-identical to the healthy one up to the fault and differs after."""
    healthy = sr.circle_scenario("satellite_7dof", t_final=1.0, log_every=1)
    fault = sr.ActuatorFault(joint=3, start=0.5, effectiveness=0.5, bias=0.1)
    faulty = sr.simulate(replace(healthy, faults=(fault,)))
    ok = sr.simulate(healthy)
    t, tau, tau_m = faulty.t, faulty.data["tau"], faulty.data["tau_m"]
    on = t >= 0.5
    assert np.array_equal(tau_m[on, 3], 0.5 * tau[on, 3] + 0.1)
    assert np.array_equal(tau_m[~on, 3], tau[~on, 3])
    assert np.array_equal(np.delete(tau_m, 3, axis=1), np.delete(tau, 3, axis=1))
    before = t < 0.5
    assert np.array_equal(faulty.data["q"][before], ok.data["q"][before])
    assert not np.array_equal(faulty.data["q"][on], ok.data["q"][on])
    assert np.array_equal(ok.data["tau_m"], ok.data["tau"])


def _rotation_z(angle: float) -> tuple[float, ...]:
    c, s = np.cos(angle), np.sin(angle)
    return (c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)


@pytest.mark.parametrize(
    ("matrix", "words"),
    [
        ((2.0, 0, 0, 0, 1, 0, 0, 0, 1), "not a rotation: its rows are not orthonormal"),
        ((1.0, 0.1, 0, 0, 1, 0, 0, 0, 1), "not a rotation: its rows are not orthonormal"),
        ((0.0,) * 9, "not a rotation: its rows are not orthonormal"),
        ((1.0, 0, 0, 0, 1, 0, 0, 0, -1), "a reflection (det -1), not a rotation"),
    ],
    ids=["scaled", "sheared", "zero", "reflection"],
)
def test_a_desired_attitude_that_is_no_rotation_is_refused(matrix, words):
    """Issue 19: R_d = diag(2, 1, 1) passed; the run stopped at t = 0 as a "singularity"."""
    base = sr.circle_scenario("satellite_7dof", t_final=0.1, task="pose")
    with pytest.raises(ValueError, match=r"^desired_attitude: ") as info:
        replace(base, desired_attitude=matrix)
    assert words in str(info.value) and "\n" not in str(info.value)


def test_a_desired_attitude_within_rounding_of_a_rotation_is_taken():
    """A rotation written to 9 digits is accepted (|R R^T - I| <= 1e-6), as is the exact one;
    one written to 3 digits is not."""
    base = sr.circle_scenario("satellite_7dof", t_final=0.1, task="pose")
    exact = _rotation_z(0.3)
    assert replace(base, desired_attitude=exact).desired_attitude == exact
    nine = tuple(round(v, 9) for v in exact)
    assert replace(base, desired_attitude=nine).desired_attitude == nine
    with pytest.raises(ValueError, match="desired_attitude: not a rotation"):
        replace(base, desired_attitude=tuple(round(v, 3) for v in exact))


def test_a_desired_attitude_needs_the_pose_task():
    base = sr.circle_scenario("satellite_7dof", t_final=0.1)
    with pytest.raises(ValueError, match=r"desired_attitude: applies to the pose task only"):
        replace(base, desired_attitude=_rotation_z(0.3))
