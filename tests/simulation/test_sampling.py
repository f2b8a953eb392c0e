"""Sampled-data control (``Scenario.sampling``): the period and hold, the delay, the noise and
quantisation of the measurement, the continuous limit, in both engines, for the built-in
controllers, a controller written in Python (through ``Stepper``) and a compiled one."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest

import spacerobot as sr

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "controllers"
sys.path.insert(0, str(EXAMPLES))

from joint_pd_compiled import joint_pd  # noqa: E402
from task_pd import TaskPD  # noqa: E402

replace = dataclasses.replace


@pytest.fixture(scope="module")
def c1() -> sr.Scenario:
    return sr.paper_scenario("C1", t_final=5.0)


def _rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))


def test_the_names_are_at_the_top_level() -> None:
    for name in ("Sampling", "Measurement", "PythonController", "compiled_controller", "Stepper"):
        assert name in sr.__all__ and getattr(sr, name) is not None
    assert "sampling" in {f.name for f in dataclasses.fields(sr.Scenario)}
    assert sr.paper_scenario("C1", t_final=0.1).sampling is None


# --------------------------------------------------------------------------- the period


def test_the_sampled_run_converges_to_the_continuous_one_at_first_order(c1) -> None:
    """CNN-L2 on C1, no delay: the rms difference in z1 from the continuous run halves with
    the period (a ratio of at least 1.7 per halving at 4, 2 and 1 ms)."""
    cont = sr.simulate(c1)
    diffs = []
    for period in (0.004, 0.002, 0.001):
        r = sr.simulate(replace(c1, sampling=sr.Sampling(period=period)))
        assert r.status == "success"
        diffs.append(_rms(r.z1, cont.z1))
    assert diffs[0] / diffs[1] >= 1.7 and diffs[1] / diffs[2] >= 1.7, diffs
    assert diffs[2] < 1e-4  # and the difference is small at 1 ms (m)


def test_the_torque_is_held_between_updates(c1) -> None:
    r = sr.simulate(replace(c1, sampling=sr.Sampling(period=0.01), log_every=1, t_final=1.0))
    tau = r.data["tau"]
    for k in range(0, 990, 10):  # 10 steps of 1 ms per update: one command each
        assert np.all(tau[k : k + 10] == tau[k])
    assert not np.all(tau[10] == tau[0])
    np.testing.assert_array_equal(r.data["tau_applied"], tau)  # no delay: applied as computed


def test_a_period_or_delay_off_the_step_grid_is_refused(c1) -> None:
    with pytest.raises(ValueError, match=r"^sampling\.period: 0\.0015 s is not a whole number"):
        replace(c1, sampling=sr.Sampling(period=0.0015), dt=0.001)
    with pytest.raises(ValueError, match=r"^sampling\.delay: 0\.0005 s is not a whole number"):
        replace(c1, sampling=sr.Sampling(period=0.01, delay=0.0005))
    with pytest.raises(ValueError, match=r"^sampling\.period: must be positive"):
        sr.Sampling(period=0.0)
    with pytest.raises(ValueError, match=r"^sampling: expected spacerobot\.Sampling"):
        replace(c1, sampling=0.01)


# --------------------------------------------------------------------------- the delay


def test_the_applied_torque_is_the_command_of_delay_ago(c1) -> None:
    """period 10 ms, delay 5 ms: the applied torque at t equals the torque computed 5 ms
    earlier (logged every step), and nothing is applied before the first command arrives."""
    s = replace(c1, sampling=sr.Sampling(period=0.01, delay=0.005), log_every=1, t_final=1.0)
    r = sr.simulate(s)
    tau, applied = r.data["tau"], r.data["tau_applied"]
    np.testing.assert_array_equal(applied[5:], tau[:-5])
    assert np.all(applied[:5] == 0.0)


def test_a_delay_of_several_periods(c1) -> None:
    s = replace(c1, sampling=sr.Sampling(period=0.01, delay=0.025), log_every=1, t_final=1.0)
    r = sr.simulate(s)
    np.testing.assert_array_equal(r.data["tau_applied"][25:], r.data["tau"][:-25])


# --------------------------------------------------------------------------- the measurement


def _noisy(c1, **options) -> sr.SimulationResult:
    sampling = sr.Sampling(period=0.01, **options)
    return sr.simulate(replace(c1, sampling=sampling, t_final=2.0))


def test_the_noise_is_seeded(c1) -> None:
    a = _noisy(c1, noise={"q": 1e-3, "qd": 1e-2}, seed=3)
    b = _noisy(c1, noise={"q": 1e-3, "qd": 1e-2}, seed=3)
    c = _noisy(c1, noise={"q": 1e-3, "qd": 1e-2}, seed=4)
    np.testing.assert_array_equal(a.z1, b.z1)
    assert not np.array_equal(a.z1, c.z1)


def test_zero_noise_is_the_noiseless_run_bit_for_bit(c1) -> None:
    quiet = _noisy(c1)
    zero = _noisy(c1, noise={"q": 0.0, "qd": [0.0, 0.0], "base_pose": 0.0}, seed=9)
    for key, value in quiet.data.items():
        np.testing.assert_array_equal(zero.data[key], value, err_msg=key)


def test_the_noise_has_its_standard_deviation(c1) -> None:
    """The measured joint angles minus the true ones, over a run: sample std within 10 % of
    sigma (200 updates, per joint), mean near zero."""
    sigma = 2e-3
    r = sr.simulate(
        replace(c1, sampling=sr.Sampling(period=0.01, noise={"q": sigma}), log_every=10)
    )
    error = r.data["q_measured"][:, 3:] - r.q[:, 3:]  # one log row per update
    assert error.shape[0] == 501
    assert np.all(np.abs(error.std(axis=0) / sigma - 1.0) < 0.10)
    assert np.all(np.abs(error.mean(axis=0)) < 4 * sigma / np.sqrt(error.shape[0]))
    assert np.all(r.data["q_measured"][:, :3] == r.q[:, :3])  # the base is not noisy


def test_quantisation_rounds_the_measured_angles(c1) -> None:
    res = 2 * np.pi / 2**12
    r = sr.simulate(
        replace(c1, sampling=sr.Sampling(period=0.01, quantization={"q": res}), t_final=1.0)
    )
    qm = r.data["q_measured"][:, 3:]
    np.testing.assert_allclose(qm / res, np.round(qm / res), rtol=0, atol=1e-6)
    assert np.abs(qm - r.q[:, 3:]).max() <= 0.5 * res * (1 + 1e-9)


def test_bad_noise_names_the_field() -> None:
    with pytest.raises(ValueError, match=r"^sampling\.noise\.q: must not be negative"):
        sr.Sampling(period=0.01, noise={"q": -1.0})
    with pytest.raises(ValueError, match=r"^sampling\.noise\.angle: unknown channel"):
        sr.Sampling(period=0.01, noise={"angle": 1.0})
    s = replace(sr.paper_scenario("C1", t_final=0.1))
    with pytest.raises(ValueError, match=r"^sampling\.noise\.q: expected one value or 2"):
        sr.simulate(replace(s, sampling=sr.Sampling(period=0.01, noise={"q": [1.0, 2.0, 3.0]})))


# --------------------------------------------------------------------------- controllers


@pytest.mark.parametrize(
    "controller",
    [
        sr.CNNL2Controller(),
        sr.CNNL2Controller(derivative="filter"),
        sr.TaskSpacePD(),
        sr.ComputedTorque(),
        sr.Backstepping(),
    ],
    ids=["cnn_l2", "cnn_l2_filter", "pd", "computed_torque", "backstepping"],
)
def test_every_built_in_controller_converges_to_its_continuous_run(c1, controller) -> None:
    """Each built-in law, sampled at 4, 2 and 1 ms: every run succeeds, and its difference
    from the continuous run shrinks at first order (at least 1.7 per halving)."""
    s = replace(c1, controller=controller)
    cont = sr.simulate(s)
    diffs = []
    for period in (0.004, 0.002, 0.001):
        r = sr.simulate(replace(s, sampling=sr.Sampling(period=period)))
        assert r.status == "success"
        diffs.append(_rms(r.z1, cont.z1))
    assert diffs[0] / diffs[1] >= 1.7 and diffs[1] / diffs[2] >= 1.7, diffs


def test_a_python_task_pd_equals_the_built_in_one(c1) -> None:
    """The hand-written TaskPD of examples/controllers on C1 at 100 Hz: the same z1 as the
    built-in TaskSpacePD under the same sampling, within 1e-9 m."""
    base = replace(
        sr.paper_scenario("C1"), controller=sr.TaskSpacePD(), sampling=sr.Sampling(period=0.01)
    )
    builtin = sr.simulate(base)
    mine = sr.simulate(replace(base, controller=sr.PythonController(TaskPD(), name="task pd")))
    assert builtin.status == mine.status == "success"
    assert np.abs(builtin.z1 - mine.z1).max() <= 1e-9


def test_a_python_controller_without_sampling_runs_at_10_ms(c1) -> None:
    r = sr.simulate(replace(c1, controller=sr.PythonController(TaskPD())))
    assert r.status == "success" and "default period 10 ms" in r.message
    s = replace(c1, log_every=1, t_final=0.1, controller=sr.PythonController(TaskPD()))
    held = sr.simulate(s).data["tau"]
    assert np.all(held[:10] == held[0]) and not np.all(held[10] == held[0])


def test_the_python_controller_gets_the_measurement(c1) -> None:
    seen: list[sr.Measurement] = []

    def law(m: sr.Measurement) -> np.ndarray:
        seen.append(m)
        return np.zeros(2)

    s = replace(c1, t_final=0.05, controller=sr.PythonController(law))
    sr.simulate(s)
    m = seen[0]
    assert [x.t for x in seen] == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04, 0.05])
    assert m.q.shape == (5,) and m.qd.shape == (5,) and m.x.shape == (2,) and m.robot is s.robot
    np.testing.assert_allclose(m.x, sr.end_effector(s.robot, m.q), rtol=0, atol=1e-14)
    np.testing.assert_allclose(m.x_d, s.reference.evaluate(0.0)[0], rtol=0, atol=1e-15)
    with pytest.raises(ValueError):
        m.q[0] = 1.0  # read-only


class _Raises:
    def __init__(self, at: int) -> None:
        self.at, self.calls = at, 0

    def reset(self, scenario: sr.Scenario) -> None:
        self.calls = 0

    def step(self, m: sr.Measurement) -> np.ndarray:
        self.calls += 1
        if self.calls == self.at:
            raise ZeroDivisionError("the user's bug")
        return np.zeros(2)


def test_a_raising_controller_stops_the_run_with_its_line(c1) -> None:
    r = sr.simulate(replace(c1, controller=sr.PythonController(_Raises(100))))
    assert r.status == "controller_error"
    assert "ZeroDivisionError: the user's bug" in r.message
    assert "test_sampling.py, line" in r.message and "in step" in r.message
    assert r.t[-1] == pytest.approx(0.99)  # the 100th call is at t = 0.99 s


@pytest.mark.parametrize(
    "tau, words",
    [
        (np.zeros(3), "shape (3,), expected (2,)"),
        (np.array([np.nan, 0.0]), "not finite"),
        ("torque", "not numbers"),
    ],
)
def test_a_bad_torque_stops_the_run_naming_what_is_wrong(c1, tau, words) -> None:
    r = sr.simulate(replace(c1, controller=sr.PythonController(lambda m: tau)))
    assert r.status == "controller_error" and words in r.message


def test_a_compiled_controller_equals_its_python_twin(c1) -> None:
    """The same joint PD compiled and in Python: the same run to 1e-12 (sampled at 100 Hz)."""
    params = [50.0, 10.0, 0.8, 2.0]
    compiled = sr.compiled_controller(joint_pd, params=params)

    def in_python(m: sr.Measurement) -> np.ndarray:
        tau = np.zeros(2)
        joint_pd(m.t, m.q, m.qd, m.x, m.xd, None, None, None, None, np.array(params), None, tau)
        return tau

    s = replace(c1, sampling=sr.Sampling(period=0.01))
    a = sr.simulate(replace(s, controller=compiled))
    b = sr.simulate(replace(s, controller=sr.PythonController(in_python)))
    assert a.status == b.status == "success"
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)


def test_a_compiled_controller_runs_continuously(c1) -> None:
    compiled = sr.compiled_controller(joint_pd, params=[50.0, 10.0, 0.8, 2.0])
    r = sr.simulate(replace(c1, controller=compiled))
    assert r.status == "success"
    np.testing.assert_allclose(r.q[-1, 3:], [0.8, 2.0], atol=5e-3)


def test_a_compiled_controller_that_does_not_compile_says_so() -> None:
    def bad(t, q, qd, x, xd, ref, J, M, c, params, state, tau):  # type: ignore[no-untyped-def]
        tau[0] = {"a": 1}  # not numba's subset

    with pytest.raises(ValueError, match=r"^controller: bad does not compile"):
        sr.compiled_controller(bad)


# --------------------------------------------------------------------------- the stepper


def test_the_stepper_runs_a_loop_and_ends(c1) -> None:
    stepper = sr.Stepper(replace(c1, t_final=0.1, sampling=sr.Sampling(period=0.02)))
    m = stepper.reset()
    count = 0
    while m is not None:
        m = stepper.step(np.zeros(2))
        count += 1
    assert count == 6 and stepper.done and stepper.status == "success"
    r = stepper.result()
    assert r.t[-1] == pytest.approx(0.1)
    with pytest.raises(ValueError, match="the run has ended"):
        stepper.step(np.zeros(2))
    again = stepper.reset()
    assert again is not None and again.t == 0.0 and not stepper.done


# --------------------------------------------------------------------------- spatial


@pytest.fixture(scope="module")
def sat7() -> sr.Scenario:
    return sr.circle_scenario("satellite_7dof", sr.TaskSpacePD(), t_final=1.0)


def test_the_spatial_sampled_run_converges_to_the_continuous_one(sat7) -> None:
    cont = sr.simulate(sat7)
    diffs = [
        _rms(sr.simulate(replace(sat7, sampling=sr.Sampling(period=p))).z1, cont.z1)
        for p in (0.004, 0.002, 0.001)
    ]
    assert diffs[0] / diffs[1] >= 1.7 and diffs[1] / diffs[2] >= 1.7, diffs


def test_the_spatial_delay_and_noise(sat7) -> None:
    s = replace(sat7, sampling=sr.Sampling(period=0.01, delay=0.005), log_every=1)
    r = sr.simulate(s)
    np.testing.assert_array_equal(r.data["tau_applied"][5:], r.data["tau"][:-5])
    noisy = sr.Sampling(period=0.01, noise={"base_pose": [1e-3] * 3 + [1e-3] * 3}, seed=1)
    rn = sr.simulate(replace(sat7, sampling=noisy))
    quat = rn.data["q_measured"][:, 3:7]
    np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0, rtol=0, atol=1e-12)
    assert not np.array_equal(rn.data["q_measured"][:, :7], rn.q[:, :7])
    zero = sr.simulate(replace(sat7, sampling=sr.Sampling(period=0.01, noise={"q": 0.0})))
    quiet = sr.simulate(replace(sat7, sampling=sr.Sampling(period=0.01)))
    np.testing.assert_array_equal(zero.z1, quiet.z1)


@pytest.mark.parametrize(
    "controller", [sr.CNNL2Controller(), sr.ComputedTorque()], ids=["cnn_l2", "computed_torque"]
)
def test_spatial_built_in_controllers_run_sampled(sat7, controller) -> None:
    s = replace(sat7, controller=controller, sampling=sr.Sampling(period=0.005))
    r = sr.simulate(s)
    assert r.status == "success"
    assert _rms(r.z1, sr.simulate(replace(s, sampling=None)).z1) < 2e-3


def test_a_python_controller_on_a_spatial_robot(sat7) -> None:
    r = sr.simulate(replace(sat7, controller=sr.PythonController(TaskPD())))
    assert r.status == "success" and r.metrics["iae_z1"] < 0.5
    m_shapes = []

    def law(m: sr.Measurement) -> np.ndarray:
        m_shapes.append((m.q.shape, m.qd.shape, m.x.shape, m.x_d.shape))
        return np.zeros(7)

    sr.simulate(replace(sat7, t_final=0.02, controller=sr.PythonController(law)))
    assert m_shapes[0] == ((14,), (13,), (3,), (3,))


def test_a_sampling_is_varied_with_replace() -> None:
    s = sr.Sampling(period=0.01, noise={"q": 1e-3}, quantization={"q": 1e-4}, seed=2)
    t = dataclasses.replace(s, period=0.02)
    assert t.period == 0.02 and t.noise == s.noise and t.quantization == s.quantization
    assert dict(t.noise) == {"q": (1e-3,)} and hash(t) != hash(s)
