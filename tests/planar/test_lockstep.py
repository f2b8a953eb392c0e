"""The lockstep closed loop (``spacerobot.planar._lockstep``) equals the single-run kernel.

Provenance: the single-run kernel (``simulate``) is the reference; the lockstep kernel makes the
same floating-point operations in the same order on each lane, so the required tolerance is
zero: data, final state, status, message and metrics equal bit for bit (NaN where NaN). The
batches mix what may differ lane by lane (gains, true plants, mount angles, disturbances,
faults, initial conditions, steps, limits, thresholds) and runs that stop: a singularity
mid-run, an aborting torque limit mid-run, divergence after the first step and a singular
start. Horizons are short (300 steps) to keep the test time modest.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from spacerobot.control.controllers import CNNL2Controller, ComputedTorque, TaskSpacePD
from spacerobot.control.inputs import InputMap
from spacerobot.disturbances import ActuatorFault, Noise, Sinusoid, Step
from spacerobot.planar import _lockstep, engine
from spacerobot.planar.engine import MIN_LANES
from spacerobot.scenarios import paper_scenario
from spacerobot.simulation.result import SimulationResult
from spacerobot.simulation.runner import simulate, simulate_batch
from spacerobot.simulation.scenario import InitialCondition, Scenario
from spacerobot.uncertainty import true_robot

replace = dataclasses.replace
B = 16  # lanes of the mixed batch (one batch whatever this machine's B)


def assert_same(a: SimulationResult, b: SimulationResult) -> None:
    """Bit-identical data, final state, status, message and metrics (NaN equal to NaN)."""
    assert (a.status, a.message) == (b.status, b.message)
    assert a.data.keys() == b.data.keys()
    for key in a.data:
        assert a.data[key].shape == b.data[key].shape, key
        assert np.array_equal(a.data[key], b.data[key], equal_nan=True), key
    assert np.array_equal(a.final_state, b.final_state, equal_nan=True)
    assert a.metrics.keys() == b.metrics.keys()
    for key, value in a.metrics.items():
        other = b.metrics[key]
        if isinstance(value, float) and isinstance(other, float):
            assert value == other or (math.isnan(value) and math.isnan(other)), key
        else:
            assert value == other, key


def _base() -> Scenario:
    return replace(paper_scenario("C1"), t_final=0.3, log_every=5)


def _mixed() -> list[Scenario]:
    """B scenarios of one structure (n = 2, CNN L2 option A, 300 steps, one log layout)."""
    s = _base()
    nominal = s.robot
    q0 = InitialCondition().q0
    far = replace(s.reference, radius=0.6, omega=-1.0)  # |det J_G0| falls from 0.43 to 0.22
    return [
        s,
        replace(s, controller=CNNL2Controller(k1=15.0, k2=8.0, eta1=0.2, rho1=1.0)),
        replace(s, true_robot=true_robot(nominal, "random", delta=0.3, seed=1)),
        replace(s, true_robot=true_robot(nominal, "random", delta=0.3, seed=2)),
        replace(s, true_robot=replace(true_robot(nominal, "pert30"), mount_angle=0.05)),
        replace(s, disturbance=Step(joint=1, time=0.1, magnitude=2.0)),
        replace(s, disturbance=Sinusoid(joint=0, amplitude=1.5, frequency=3.0, phase=0.2)),
        replace(s, disturbance=Noise(std=0.5, seed=3)),
        replace(s, disturbance=None, dt=2e-3, t_final=0.6),  # other step, same step count
        replace(s, faults=(ActuatorFault(joint=1, start=0.1, effectiveness=0.7, bias=0.3),)),
        replace(s, initial_condition=InitialCondition(kind="rest")),
        replace(s, initial_condition=InitialCondition("explicit", q0, qd_m0=(0.2, -0.1))),
        replace(s, reference=far, singularity_threshold=0.3),  # singularity mid-run
        replace(s, torque_limit=10.0, torque_limit_mode="abort"),  # stops at 0.077 s
        replace(s, torque_limit=8.0),  # saturates
        replace(s, initial_condition=InitialCondition(kind="rest"), divergence_limit=0.1),
    ]


@pytest.fixture(scope="module", name="mixed")
def mixed_fixture() -> tuple[list[Scenario], list[SimulationResult]]:
    scenarios = _mixed()
    return scenarios, [simulate(s) for s in scenarios]


def test_mixed_batch_equals_single_runs(mixed, monkeypatch) -> None:
    scenarios, singles = mixed
    assert len(scenarios) == B and len({engine.structure(s) for s in scenarios}) == 1
    calls = []
    run = _lockstep.run
    monkeypatch.setattr(_lockstep, "run", lambda *a: calls.append(a[9].shape) or run(*a))
    batch = simulate_batch(scenarios, chunk=B)
    assert calls == [(singles[0].final_state.size, B)]  # one lockstep call of B lanes
    statuses = [r.status for r in singles]
    assert statuses.count("success") == B - 3
    assert {"singularity", "torque_limit", "diverged"} <= set(statuses)
    stop = {r.status: r.data["t"][-1] for r in singles if r.status != "success"}
    assert 0.0 < stop["singularity"] < 0.3 and 0.0 < stop["torque_limit"] < 0.3
    for a, b in zip(batch, singles, strict=True):
        assert_same(a, b)


def test_a_run_does_not_depend_on_its_batch_lane_or_B(mixed) -> None:
    scenarios, singles = mixed
    expected = dict(zip(map(id, scenarios), singles, strict=True))
    target, stopping = scenarios[2], scenarios[12]  # a random plant; a singularity mid-run
    for batch in (
        [target, *scenarios[3:8]],  # lane 0 of 6
        [*scenarios[3:8], target],  # the last lane of 6
        [stopping] * 3 + [target] + [stopping] * 12,  # lane 3 of 16, among stopping runs
        [target] * MIN_LANES,  # the fewest lanes
    ):
        for s, result in zip(batch, simulate_batch(batch, chunk=len(batch)), strict=True):
            assert_same(result, expected[id(s)])


def test_a_batch_shorter_than_B_and_chunks_of_it(mixed) -> None:
    scenarios, singles = mixed
    for chunk in (5, 7):
        batch = simulate_batch(scenarios, chunk=chunk)  # batches of 5 (or 7) and a shorter one
        for a, b in zip(batch, singles, strict=True):
            assert_same(a, b)


def test_a_singular_start_stops_at_once(mixed) -> None:
    s = replace(_base(), singularity_threshold=0.5)  # |det J_G0| = 0.433 at the start
    scenarios = [s, *mixed[0][: MIN_LANES - 1]]
    batch = simulate_batch(scenarios, chunk=len(scenarios))  # one lockstep batch
    assert batch[0].status == "singularity" and batch[0].data["t"].size == 1
    for a, b in zip(batch, [simulate(x) for x in scenarios], strict=True):
        assert_same(a, b)


@pytest.mark.parametrize(
    "controller",
    [
        TaskSpacePD(kp=150.0, kd=30.0),
        ComputedTorque(kp=80.0, kd=18.0),
        CNNL2Controller(networks=False),
        CNNL2Controller(derivative="filter", filter_time=0.02),
        CNNL2Controller(derivative="filter", input_map=InputMap(kind="velocity")),
    ],
    ids=["pd", "computed_torque", "backstepping", "filter", "velocity_map"],
)
def test_every_controller_family(controller) -> None:
    s = replace(_base(), controller=controller)
    scenarios = [
        s,
        replace(s, true_robot=true_robot(s.robot, "random", delta=0.2, seed=5)),
        replace(s, disturbance=Step(joint=0, time=0.05, magnitude=-1.0)),
        replace(s, torque_limit=6.0),
        replace(s, initial_condition=InitialCondition(kind="rest"), log_weights=True),
    ]
    batch = simulate_batch(scenarios, chunk=len(scenarios))  # one lockstep batch
    for a, b in zip(batch, [simulate(x) for x in scenarios], strict=True):
        assert_same(a, b)


def test_structures_are_grouped_and_the_rest_runs_alone(monkeypatch) -> None:
    s = _base()
    scenarios = [s, replace(s, t_final=0.2), replace(s, controller=TaskSpacePD())] + [
        replace(s, true_robot=true_robot(s.robot, "random", delta=0.2, seed=i)) for i in range(4)
    ]
    lanes = []
    run = _lockstep.run
    monkeypatch.setattr(_lockstep, "run", lambda *a: lanes.append(a[9].shape[1]) or run(*a))
    batch = simulate_batch(scenarios, chunk=16)
    assert lanes == [5]  # s and the four random plants; the other two alone
    for a, b in zip(batch, [simulate(x) for x in scenarios], strict=True):
        assert_same(a, b)


def test_lanes_for_machine() -> None:
    assert [_lockstep.lanes_for_machine(w) for w in (1, 2, 4, 8)] == [4, 8, 16, 16]
    assert 4 <= _lockstep.lanes_for_machine() <= 16


def test_chunk_must_be_a_positive_integer() -> None:
    with pytest.raises(ValueError, match="chunk"):
        simulate_batch([_base()], chunk=0)


def test_the_studies_engine_rows_are_unchanged() -> None:
    """run_chunk (lockstep through simulate_batch) gives the rows of one simulate_dict a run."""
    from spacerobot.studies import engine as studies
    from spacerobot.studies.spec import RunSpec, scenario_dict_of

    base = {
        "name": "C1", "controller": {"type": "cnn_l2", "k1": 10.0, "k2": 5.0},
        "t_final": 0.3, "log_every": 5, "true_robot": {"uncertainty": "random", "delta": 0.3},
        "disturbance": [{"type": "paper"}],
    }  # fmt: skip
    runs = [
        RunSpec(run_id=f"r{i:07d}", index=i, params={"controller.k1": k1}, seed=100 + i)
        for i, k1 in enumerate([5.0, 10.0, 12.0, 15.0, 20.0, -1.0])  # the last is invalid
    ]
    rows = studies.run_chunk(base, [r.model_dump() for r in runs])
    for run, row in zip(runs, rows, strict=True):
        d = scenario_dict_of(base, run)
        try:
            status, message, metrics, resolved = studies.simulate_dict(d)
        except studies.InputError as exc:
            status, message, metrics, resolved = "invalid", str(exc), {}, d
        expected = studies._row(run, resolved, status, message, metrics, 0.0)
        assert {**row, "elapsed": 0.0} == expected
    assert [r["status"] for r in rows] == ["success"] * 5 + ["invalid"]


def test_default_batches_give_every_thread_work(monkeypatch) -> None:
    """Without ``chunk``, a group is split so that every thread gets a batch; batches that
    would be under MIN_LANES lanes become single runs spread over the threads."""
    s = _base()
    plants = [
        replace(s, true_robot=true_robot(s.robot, "random", delta=0.2, seed=i)) for i in range(20)
    ] * 2
    lanes: list[int] = []
    run = _lockstep.run
    monkeypatch.setattr(_lockstep, "run", lambda *a: lanes.append(a[9].shape[1]) or run(*a))
    cases = ((1, 6, [6]), (2, 6, []), (2, 20, [10, 10]), (2, 40, [16, 16, 8]))
    for threads, group, expected in cases:
        lanes.clear()
        batch = simulate_batch(plants[:group], threads=threads)
        assert sorted(lanes, reverse=True) == expected
        assert [r.final_state.tolist() for r in batch] == [
            r.final_state.tolist() for r in simulate_batch(plants[:group], chunk=1)
        ]


def test_threads_must_be_a_positive_integer() -> None:
    with pytest.raises(ValueError, match="threads"):
        simulate_batch([_base()], threads=0)
