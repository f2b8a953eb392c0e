"""The Gymnasium environments (issue 17): ``spacerobot/PlanarTracking-v0`` and
``spacerobot/SpatialTracking-v0`` against Gymnasium's own checker, the runs they wrap
(``sr.simulate`` of the same sampled scenario, bit for bit), their seeding, bad actions, the
observation's layout and bounds, the reward's terms recomputed from the plant's truth, and
the default torque limits recomputed from the CNN law's runs.

Skipped as a whole where Gymnasium is not installed (the ``gym`` extra; the ``test`` extra
installs it, so CI runs them).
"""

from __future__ import annotations

import ast
import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import spacerobot as sr  # noqa: E402
import spacerobot.gym as srgym  # noqa: E402
from spacerobot.gym import PlanarTrackingEnv, SpatialTrackingEnv  # noqa: E402
from spacerobot.simulation.result import metric_names  # noqa: E402

PLANAR, SPATIAL = "spacerobot/PlanarTracking-v0", "spacerobot/SpatialTracking-v0"
SRC = Path(sr.__file__).parent
replace = dataclasses.replace


def _sampled(scenario: sr.Scenario, **changes: object) -> sr.Scenario:
    return replace(scenario, sampling=sr.Sampling(period=0.01), **changes)


def _run(env: gym.Env, actions: np.ndarray) -> tuple[list[np.ndarray], list[float], list[dict]]:
    """Step ``env`` (already reset) with the rows of ``actions`` until it ends or they run
    out: the observations, rewards and infos."""
    obs, rewards, infos = [], [], []
    for a in actions:
        o, r, terminated, truncated, info = env.step(a)
        obs.append(o)
        rewards.append(r)
        infos.append(info)
        if terminated or truncated:
            break
    return obs, rewards, infos


# --------------------------------------------------------------------------- the contract


def test_importing_registers_both_environments() -> None:
    assert PLANAR in gym.registry and SPATIAL in gym.registry
    assert gym.spec(PLANAR).entry_point == "spacerobot.gym.tracking:PlanarTrackingEnv"
    assert isinstance(gym.make(PLANAR).unwrapped, PlanarTrackingEnv)


def test_the_core_package_does_not_import_gymnasium() -> None:
    """Only spacerobot/gym imports Gymnasium; ``import spacerobot`` loads neither it nor the
    environments."""
    offenders = []
    for path in sorted(SRC.rglob("*.py")):
        if path.relative_to(SRC).parts[0] == "gym":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            offenders += [f"{path.name}: {n}" for n in names if n.split(".")[0] == "gymnasium"]
    assert offenders == []
    code = "import sys, spacerobot; print([m for m in ('gymnasium', 'spacerobot.gym') if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_planar_environment_passes_check_env() -> None:
    """Gymnasium's checker (warnings are errors in this suite), on the registered
    environment and on one in residual mode."""
    check_env(gym.make(PLANAR).unwrapped)
    check_env(gym.make(PLANAR, residual="cnn_l2").unwrapped)


@pytest.mark.slow
def test_the_spatial_environment_passes_check_env() -> None:
    check_env(gym.make(SPATIAL).unwrapped)


def test_a_sync_vector_environment_runs_and_resets_itself() -> None:
    envs = gym.make_vec(PLANAR, num_envs=2, vectorization_mode="sync", t_final=0.05)
    obs, info = envs.reset(seed=7)
    assert obs.shape == (2, 14) and info["tracking_error"].shape == (2,)
    ends = 0
    for _ in range(7):  # an episode of 5 steps, then the next one starts by itself
        obs, reward, terminated, truncated, info = envs.step(np.zeros((2, 2)))
        assert obs.shape == (2, 14) and reward.shape == (2,) and np.all(np.isfinite(reward))
        ends += int(truncated.sum())
    assert ends == 2 and not terminated.any()
    envs.close()


# --------------------------------------------------------------------------- the wrapped run


@pytest.mark.slow
def test_a_zero_cnn_residual_is_c1_simulated_with_the_same_sampling() -> None:
    """Acceptance: residual "cnn_l2", zero actions, a whole C1 episode (20 s at 10 ms)
    equals sr.simulate of C1 with Sampling(period=0.01): z1 to 1e-12 (in fact bit for bit),
    the torques and the metrics."""
    reference = sr.simulate(_sampled(sr.paper_scenario("C1")))
    env = PlanarTrackingEnv(residual="cnn_l2", uncertainty="paper", phase_range=0.0)
    env.reset(seed=0)
    obs, _, infos = _run(env, np.zeros((3000, 2)))
    assert len(obs) == 2000 and infos[-1]["status"] == "success"
    r = env.result
    assert r is not None and r.z1.shape == reference.z1.shape == (2001, 2)
    assert np.abs(r.z1 - reference.z1).max() <= 1e-12
    np.testing.assert_array_equal(r.data["tau"], reference.data["tau"])
    assert infos[-1]["metrics"] == reference.metrics
    torques = np.array([i["torque"] for i in infos])  # each step's command, as logged
    np.testing.assert_array_equal(torques, reference.data["tau"][:-1])


@pytest.mark.parametrize("residual", ["computed_torque", "pd"])
def test_a_zero_baseline_residual_is_its_sampled_run(residual: str) -> None:
    controller = {"computed_torque": sr.ComputedTorque(), "pd": sr.TaskSpacePD()}[residual]
    c1 = sr.paper_scenario("C1", t_final=2.0)
    reference = sr.simulate(_sampled(c1, controller=controller))
    env = PlanarTrackingEnv(c1, residual=residual, uncertainty="paper", phase_range=0.0)
    env.reset(seed=1)
    _run(env, np.zeros((300, 2)))
    assert env.result is not None and env.result.status == "success"
    np.testing.assert_array_equal(env.result.z1, reference.z1)


@pytest.mark.slow
def test_a_zero_spatial_residual_is_its_sampled_run() -> None:
    base = sr.circle_scenario("satellite_7dof", t_final=1.0)
    reference = sr.simulate(_sampled(base))
    env = SpatialTrackingEnv(base, residual="cnn_l2", uncertainty="paper", phase_range=0.0)
    env.reset(seed=2)
    _run(env, np.zeros((200, 7)))
    assert env.result is not None and env.result.status == "success"
    assert np.abs(env.result.z1 - reference.z1).max() <= 1e-12


def test_a_residual_action_adds_its_scaled_torque() -> None:
    """The command is the controller's plus torque_limit times the action: the run of
    actions a equals a direct run of the logged commands."""
    c1 = sr.paper_scenario("C1", t_final=0.5)
    env = PlanarTrackingEnv(c1, residual="cnn_l2", uncertainty="paper", phase_range=0.0)
    env.reset(seed=0)
    actions = np.random.default_rng(5).uniform(-0.1, 0.1, (50, 2))
    zero = PlanarTrackingEnv(c1, residual="cnn_l2", uncertainty="paper", phase_range=0.0)
    zero.reset(seed=0)
    _, _, infos = _run(env, actions)
    _, _, first = _run(zero, np.zeros((1, 2)))
    np.testing.assert_allclose(
        infos[0]["torque"] - first[0]["torque"], env.torque_limit * actions[0], rtol=0, atol=1e-12
    )
    direct = PlanarTrackingEnv(c1, uncertainty="paper", phase_range=0.0, torque_limit=100.0)
    direct.reset(seed=0)
    commands = np.array([i["torque"] for i in infos]) / direct.torque_limit
    _run(direct, commands)
    assert env.result is not None and direct.result is not None
    np.testing.assert_allclose(direct.result.z1, env.result.z1, rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- seeding


def test_a_seed_gives_the_same_episode_under_the_same_actions() -> None:
    env = gym.make(PLANAR)
    actions = np.random.default_rng(11).uniform(-0.05, 0.05, (40, 2))
    runs = []
    for _ in range(2):
        obs0, _ = env.reset(seed=3)
        obs, rewards, _ = _run(env, actions)
        runs.append((obs0, np.array(obs), rewards, env.unwrapped.stepper.true_state()))
    (o1, a1, r1, t1), (o2, a2, r2, t2) = runs
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(a1, a2)
    assert r1 == r2 and len(a1) == 40
    np.testing.assert_array_equal(np.concatenate(t1), np.concatenate(t2))


def test_seeds_3_and_4_give_different_plants_phases_and_noise() -> None:
    noisy = sr.Sampling(period=0.01, noise={"q": 1e-4})
    env = PlanarTrackingEnv(sampling=noisy)
    episodes = []
    for seed in (3, 4, 3):
        env.reset(seed=seed)
        s = env.episode
        episodes.append((s.true_robot.packed.copy(), s.reference.phase, s.sampling.seed))
    (p3, phase3, noise3), (p4, phase4, noise4), again = episodes
    assert not np.array_equal(p3, p4) and phase3 != phase4 and noise3 != noise4
    np.testing.assert_array_equal(again[0], p3)
    assert again[1:] == (phase3, noise3)
    env.reset(seed=3)
    true, nominal = env.episode.true_robot, env.episode.robot
    masses = np.array([true.base_mass, *true.link_masses, true.base_inertia, *true.link_inertias])
    nominals = [nominal.base_mass, *nominal.link_masses, nominal.base_inertia,
                *nominal.link_inertias]  # fmt: skip
    factors = masses / np.array(nominals)  # "random", delta = 0.3: U(0.7, 1.3) each
    assert np.all(np.abs(factors - 1) <= 0.3) and np.unique(factors).size == factors.size
    assert abs(phase3 - sr.paper_scenario("C1").reference.phase) <= 0.1


# --------------------------------------------------------------------------- bad actions


def test_a_nan_action_ends_the_episode_with_a_controller_error() -> None:
    env = gym.make(PLANAR)
    env.reset(seed=0)
    _run(env, np.zeros((3, 2)))
    obs, reward, terminated, truncated, info = env.step(np.array([np.nan, 0.0]))
    assert terminated and not truncated and info["status"] == "controller_error"
    assert "not finite" in info["message"] and math.isfinite(reward)
    assert obs in env.observation_space
    u = env.unwrapped
    assert reward == -u.termination_cost * (u.horizon - 3) == info["reward_termination"]
    assert info["metrics"]["status"] == "controller_error"
    with pytest.raises(ValueError, match="episode has ended"):
        env.step(np.zeros(2))


@pytest.mark.parametrize("action", [np.zeros(3), np.zeros((1, 2)), 0.0])
def test_an_action_of_another_shape_raises_gymnasiums_value_error(action) -> None:
    env = gym.make(PLANAR)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"^Action dimension mismatch. Expected \(2,\), found"):
        env.step(action)


def test_an_action_that_is_not_numbers_raises() -> None:
    env = PlanarTrackingEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not an array of numbers"):
        env.step(["a", "b"])


def test_actions_beyond_one_are_clipped() -> None:
    envs = [PlanarTrackingEnv(t_final=0.1) for _ in range(2)]
    for env, a in zip(envs, ([5.0, -9.0], [1.0, -1.0]), strict=True):
        env.reset(seed=0)
        _, _, _, _, info = env.step(np.array(a))
        np.testing.assert_array_equal(info["torque"], [env.torque_limit, -env.torque_limit])


# --------------------------------------------------------------------------- observation


def test_the_observation_is_the_measurement_in_the_documented_order() -> None:
    """Planar: [q1, q2, q1', q2', theta0, theta0', x (2), x' - x_d' (2), x_d (2), x_d' (2)],
    the angles wrapped, recomputed from the measurement and the reference."""
    env = PlanarTrackingEnv(residual="cnn_l2")
    assert env.observation_labels == (
        "q1", "q2", "q1_dot", "q2_dot", "theta0", "theta0_dot", "x", "y", "ex_dot", "ey_dot",
        "x_d", "y_d", "x_d_dot", "y_d_dot",
    )  # fmt: skip
    env.reset(seed=5)
    obs, *_ = _run(env, np.zeros((1000, 2)))
    m = env.stepper._measurement
    assert m is not None
    wrap = lambda a: (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi
    ref = env.episode.reference.evaluate(m.t)
    expected = np.concatenate([wrap(m.q[3:]), m.qd[3:], wrap(m.q[2:3]), m.qd[2:3],
                               sr.end_effector(env.episode.robot, m.q), m.xd - ref[1],
                               ref[0], ref[1]])  # fmt: skip
    np.testing.assert_allclose(obs[-1], expected, rtol=0, atol=1e-12)
    assert abs(m.q[2]) > np.pi and abs(m.q[3]) > np.pi  # the base and joint 1 turned past pi


def test_the_spatial_observation_layout() -> None:
    env = SpatialTrackingEnv()
    labels = env.observation_labels
    assert len(labels) == env.observation_space.shape[0] == 7 + 7 + 3 + 3 + 4 * 3
    assert labels[14:20] == ("rx0", "ry0", "rz0", "wx0", "wy0", "wz0")
    assert np.all(np.isfinite(env.observation_space.high))


@pytest.mark.slow
def test_prismatic_and_mimic_joints_keep_their_positions() -> None:
    """A hand with a prismatic finger and its mimic follower: one entry per coordinate
    (the follower has none), the finger's position neither wrapped nor bounded by pi."""
    urdf = Path(__file__).resolve().parents[1] / "spatial" / "urdfs" / "arm_with_hand.urdf"
    robot = sr.load_urdf(urdf, mimic="follow")
    assert robot.coordinate_names == ("j1", "j2", "j3", "j4", "f_l")
    scenario = sr.circle_scenario(robot, frame="tcp", home=(0.0, 0.7, 1.2, 0.6, 0.01))
    env = SpatialTrackingEnv(scenario)
    high = env.observation_space.high
    np.testing.assert_array_equal(high[:4], np.pi)
    assert high[4] == scenario.divergence_limit + max(map(abs, scenario.reference.centre)) + 0.15
    env.reset(seed=0)
    obs, *_ = _run(env, np.zeros((5, 5)))
    m = env.stepper._measurement
    assert m is not None and obs[-1][4] == m.q[7 + 4] and obs[-1] in env.observation_space


def test_the_bounds_are_finite_and_clip() -> None:
    """Angles within pi, rates within RATE_BOUND, positions within the divergence limit
    plus the circle's reach; a random policy's observations stay inside the Box."""
    env = PlanarTrackingEnv()
    high = env.observation_space.high
    c = sr.paper_scenario("C1")
    reach = c.divergence_limit + max(abs(v) for v in c.reference.centre) + c.reference.radius
    np.testing.assert_array_equal(high[[0, 1, 4]], np.pi)
    np.testing.assert_array_equal(high[[2, 3, 5, 8, 9, 12, 13]], srgym.tracking.RATE_BOUND)
    np.testing.assert_array_equal(high[[6, 7, 10, 11]], reach)
    assert np.array_equal(env.observation_space.low, -high)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(300):
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert obs in env.observation_space
        if terminated or truncated:
            env.reset()


# --------------------------------------------------------------------------- reward and info


def test_the_reward_terms_follow_from_the_truth() -> None:
    """With sensor noise the reward still prices the true state: z1 as the run's log
    records it (the compiled loop's truth), the commanded torque, the base's true turn; the
    terms sum to the reward; the momentum drift is the true plant's (conserved to 1e-9)."""
    noisy = sr.Sampling(period=0.01, noise={"q": 1e-3, "base_pose": 1e-3})
    env = PlanarTrackingEnv(sampling=noisy, w_base=0.5, t_final=0.3)
    env.reset(seed=9)
    actions = np.random.default_rng(2).uniform(-0.2, 0.2, (30, 2))
    _, rewards, infos = _run(env, actions)
    r = env.result
    assert r is not None and r.status == "success" and len(infos) == 30
    assert not np.array_equal(r.data["q_measured"], r.q)  # the measurement was noisy
    terms = ("reward_tracking", "reward_torque", "reward_base", "reward_termination")
    for j, (a, reward, info) in enumerate(zip(actions, rewards, infos, strict=True)):
        z1 = r.z1[j + 1]
        assert info["t"] == pytest.approx(r.t[j + 1], abs=1e-12)
        np.testing.assert_allclose(info["z1"], z1, rtol=0, atol=1e-12)
        assert info["tracking_error"] == pytest.approx(np.linalg.norm(z1), rel=1e-9)
        assert info["reward_tracking"] == pytest.approx(-(z1 @ z1) / 1.0**2, rel=1e-9)
        tau = env.torque_limit * a
        np.testing.assert_array_equal(info["torque"], tau)
        np.testing.assert_array_equal(r.data["tau"][j], tau)
        assert info["reward_torque"] == pytest.approx(-1e-3 * (tau @ tau) / 13.0**2, rel=1e-12)
        theta0 = r.q[j + 1, 2] - r.q[0, 2]
        assert info["base_rotation"] == pytest.approx(theta0, rel=1e-12, abs=1e-15)
        assert info["reward_base"] == pytest.approx(-0.5 * theta0**2, rel=1e-12, abs=1e-18)
        assert reward == pytest.approx(sum(info[k] for k in terms), rel=1e-15)
        assert 0.0 <= info["momentum_drift"] < 1e-9


def test_the_default_weights() -> None:
    assert (PlanarTrackingEnv().w_tau, PlanarTrackingEnv().w_base) == (1e-3, 0.0)
    assert SpatialTrackingEnv().w_base == 1e-2
    assert PlanarTrackingEnv().termination_cost == (10.0 / 1.0) ** 2
    assert SpatialTrackingEnv().termination_cost == pytest.approx((5.0 / 0.15) ** 2)


def test_the_episode_is_truncated_at_the_horizon_with_the_metrics() -> None:
    env = PlanarTrackingEnv(t_final=0.1, residual="pd")
    env.reset(seed=0)
    obs, _, infos = _run(env, np.zeros((20, 2)))
    assert len(obs) == 10 and all("metrics" not in i for i in infos[:-1])
    last = infos[-1]
    assert last["status"] == "success" and last["t"] == pytest.approx(0.1)
    assert env.result is not None and last["metrics"] == env.result.metrics
    assert last["metrics"] is not env.result.metrics
    assert tuple(last["metrics"]) == metric_names("planar")


def test_a_horizon_off_the_period_is_refused() -> None:
    with pytest.raises(ValueError, match=r"^t_final: 0.105 s is not a whole number of control"):
        PlanarTrackingEnv(t_final=0.105)


@pytest.mark.parametrize(
    ("options", "words"),
    [
        ({"residual": "lqr"}, "^residual: unknown 'lqr'"),
        ({"uncertainty": "big"}, "^uncertainty: unknown preset 'big'"),
        ({"delta": 1.5}, r"^delta: must lie in \[0, 1\)"),
        ({"torque_limit": 0.0}, "^torque_limit: must be a positive number"),
        ({"phase_range": -1.0}, "^phase_range: must be a non-negative number"),
        (
            {"scenario": sr.circle_scenario("satellite_7dof")},
            "^scenario: this environment takes a planar",
        ),
        ({"render_mode": "human"}, "^render_mode: this environment does not render"),
    ],
)
def test_bad_options_name_the_field(options: dict, words: str) -> None:
    with pytest.raises(ValueError, match=words):
        PlanarTrackingEnv(**options)


def test_reset_takes_no_options() -> None:
    env = PlanarTrackingEnv()
    env.reset(seed=0, options={})
    with pytest.raises(ValueError, match=r"^options: this environment takes none, got phase"):
        env.reset(options={"phase": 0.0})


# --------------------------------------------------------------------------- torque limits


def _rounded_up_peak(scenario: sr.Scenario) -> tuple[float, float]:
    r = sr.simulate(_sampled(scenario))
    assert r.status == "success"
    peak = r.metrics["max_abs_tau"]
    return peak, float(math.ceil(peak))


@pytest.mark.slow
def test_the_planar_torque_limit_is_the_cnn_peak_on_c1_rounded_up() -> None:
    peak, limit = _rounded_up_peak(sr.paper_scenario("C1"))
    assert srgym.PLANAR_TORQUE_LIMIT == limit == PlanarTrackingEnv().torque_limit
    assert limit - 1 < peak <= limit


@pytest.mark.slow
def test_the_spatial_torque_limit_is_the_cnn_peak_on_its_circle_rounded_up() -> None:
    peak, limit = _rounded_up_peak(sr.circle_scenario("satellite_7dof"))
    assert srgym.SPATIAL_TORQUE_LIMIT == limit == SpatialTrackingEnv().torque_limit
    assert limit - 1 < peak <= limit


# --------------------------------------------------------------------------- the example


@pytest.mark.slow
def test_the_worked_example_prints_both_returns_and_exits_0() -> None:
    """examples/gym_random_policy.py: 5 episodes of each policy; the zero-residual CNN-L2
    policy's mean return is the higher."""
    script = Path(__file__).resolve().parents[2] / "examples" / "gym_random_policy.py"
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    last = [line for line in out.stdout.splitlines() if line.startswith("mean return")]
    assert len(last) == 1 and "random policy" in last[0] and "zero-residual CNN-L2" in last[0]
    values = [float(v.split()[-1]) for v in last[0].split(":", 1)[1].split(",")]
    assert values[1] > values[0]
    assert out.stdout.count("seed ") == 10
