"""Environment steps per second: ``spacerobot/PlanarTracking-v0`` against MuJoCo.

Run ``python benchmarks/bench_gym.py`` (options: ``--help``). Prints the machine, then the
median over ``--repeats`` interleaved repeats (each ``--episodes`` whole episodes of 20 s at
10 ms: 2,000 steps, the resets and the end-of-episode metrics included) of:

* ``PlanarTracking-v0`` as registered (``gymnasium.make``: a random plant, phase and noise
  seed at each reset; the action the whole torque), the compiled RK4 at dt = 1 ms between
  steps;
* the peer: a MuJoCo environment of the same bare plant written here (the paper's robot as
  the MJCF of ``benchmarks/bench_study.py``: a free base in the plane, slide x, slide y, hinge
  z, and two hinges, no gravity, RK4 at 1 ms; ``mujoco.mj_step`` x 10 per env step, then
  the kinematics and the momentum), with the same observation (14 entries, the same order
  and bounds), the same reward and the same per-step info, the same kind of reset (the
  paper's q0 and matched joint rates, masses and inertias x U(0.7, 1.3), a start phase),
  registered and made through ``gymnasium.make`` too; its mass matrix at q0 is checked
  against spacerobot's first;
* ``PlanarTracking-v0`` in residual mode (``residual="cnn_l2"``: the CNN law's command at
  each step as well) and ``SpatialTracking-v0`` (``satellite_7dof``, 10-s episodes of 1,000
  steps), for reference.

Both planar environments run the same policy, a joint-rate damper read off the observation
(``a = clip(-0.2 qd_m, -1, 1)``), which keeps every episode to its horizon (a random policy
ends most of ours early at a singularity of the nominal model, which the peer has no notion
of); the spatial one the same damper on its seven joints.

Target (issue 17): ours >= 1x MuJoCo's steps per second. MuJoCo is in the ``bench`` extra,
Gymnasium in ``gym``: ``pip install "spacerobot[gym,bench]"``.

BLAS threads: the end-of-episode metrics fit gamma* by one small ridge solve; on a loaded
machine OpenBLAS' idle threads spin for a while after each call (RESULTS.md, closed loop), so
the whole benchmark runs with one BLAS thread, as ``bench_study.py``'s single-run rate does.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from threadpoolctl import threadpool_limits

import _common as common
import spacerobot as sr
import spacerobot.gym as srgym
from bench_study import MUJOCO_PLANT

TARGET_RATIO = 1.0
PEER_ID = "bench/MujocoPlanarTracking-v0"


class MujocoPlanarTracking(gym.Env[np.ndarray, np.ndarray]):
    """The bare planar plant in MuJoCo with PlanarTracking-v0's observation, reward and info.

    Parameters
    ----------
    delta : float
        Masses and inertias x U(1 - delta, 1 + delta) at each reset.
    frame_skip : int
        RK4 steps of 1 ms per env step.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, delta: float = 0.3, frame_skip: int = 10) -> None:
        import mujoco

        self.mj = mujoco
        ours = srgym.PlanarTrackingEnv()
        self.robot = r = ours.scenario.robot
        (m1, m2), (I1, I2), (a1, a2), (b1, b2) = r.link_masses, r.link_inertias, r.a, r.b
        xml = MUJOCO_PLANT.format(dt=1e-3, m0=r.base_mass, I0=r.base_inertia, b0=r.b0, m1=m1,
                                  I1=I1, a1=a1, l1=a1 + b1, m2=m2, I2=I2, a2=a2)  # fmt: skip
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self.mass0 = self.model.body_mass.copy()
        self.inertia0 = self.model.body_inertia.copy()
        self.tip = self.model.body("link2").id
        self.l2 = a2 + b2
        self.frame_skip, self.delta = frame_skip, delta
        ref = ours.scenario.reference
        self.c, self.R, self.w, self.phi = np.array(ref.centre), ref.radius, ref.omega, ref.phase
        self.phase_range, self.limit, self.w_tau = ours.phase_range, ours.torque_limit, ours.w_tau
        self.bound = ours.observation_space.high.copy()
        self.horizon = ours.horizon
        ours.reset(seed=0)
        self.q0, self.qd0 = ours.stepper.true_state()
        self.observation_space = ours.observation_space
        self.action_space = ours.action_space
        self.jacp = np.zeros((3, self.model.nv))

    def mass_matrix_deviation(self) -> float:
        """max |H_mujoco - H_spacerobot| at q0, with the nominal masses."""
        mj, d = self.mj, self.data
        d.qpos[:] = self.q0
        mj.mj_forward(self.model, d)
        H = np.zeros((self.model.nv, self.model.nv))
        try:
            mj.mj_fullM(self.model, d, H)  # MuJoCo 4
        except TypeError:
            mj.mj_fullM(self.model, H, d.qM)  # MuJoCo 3
        return float(np.abs(H - sr.mass_matrix(self.robot, self.q0)).max())

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        rng, d = self.np_random, self.delta
        nb = self.mass0.shape[0]
        self.model.body_mass[:] = self.mass0 * rng.uniform(1 - d, 1 + d, nb)
        self.model.body_inertia[:] = self.inertia0 * rng.uniform(1 - d, 1 + d, (nb, 1))
        self.phase = self.phi + self.phase_range * rng.uniform(-1.0, 1.0)
        self.mj.mj_resetData(self.model, self.data)
        self.data.qpos[:], self.data.qvel[:] = self.q0, self.qd0
        self.steps = 0
        obs, info = self._observe(np.zeros(2), first=True)
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(f"Action dimension mismatch. Expected (2,), found {a.shape}")
        tau = self.limit * np.clip(a, -1.0, 1.0)
        self.data.ctrl[:] = tau
        for _ in range(self.frame_skip):
            self.mj.mj_step(self.model, self.data)
        self.steps += 1
        obs, info = self._observe(tau)
        reward = info["reward_tracking"] + info["reward_torque"] + info["reward_base"]
        return obs, reward, False, self.steps >= self.horizon, info

    def _observe(self, tau: np.ndarray, first: bool = False) -> tuple[np.ndarray, dict[str, Any]]:
        """The observation (kinematics and momentum at the new state) and the info."""
        mj, m, d = self.mj, self.model, self.data
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        mj.mj_comVel(m, d)
        mj.mj_subtreeVel(m, d)
        tip = d.xpos[self.tip] + self.l2 * d.xmat[self.tip].reshape(3, 3)[:, 0]
        mj.mj_jac(m, d, self.jacp, None, tip, self.tip)
        xd = self.jacp @ d.qvel
        t = d.time
        th = self.w * t + self.phase
        u = np.array([math.cos(th), math.sin(th)])
        v = np.array([-u[1], u[0]])
        x_d, xd_d = self.c + self.R * u, self.R * self.w * v
        qpos, qvel = d.qpos, d.qvel
        obs = np.concatenate([qpos[3:], qvel[3:], qpos[2:3], qvel[2:3], tip[:2],
                              xd[:2] - xd_d, x_d, xd_d])  # fmt: skip
        w = [0, 1, 4]
        obs[w] = (obs[w] + math.pi) % (2 * math.pi) - math.pi
        np.clip(obs, -self.bound, self.bound, out=obs)
        P = d.subtree_linvel[0, :2] * m.body_subtreemass[0]
        rG = d.subtree_com[0]
        L = d.subtree_angmom[0, 2] + rG[0] * P[1] - rG[1] * P[0]
        if first:
            self.P0, self.L0 = P.copy(), L
        z1 = tip[:2] - x_d
        e2 = float(z1 @ z1)
        info = {
            "t": t,
            "tracking_error": math.sqrt(e2),
            "z1": z1,
            "torque": tau.copy(),
            "momentum_drift": max(float(np.linalg.norm(P - self.P0)), abs(L - self.L0)),
            "base_rotation": float(qpos[2] - self.q0[2]),
            "reward_tracking": -e2 / self.R**2,
            "reward_torque": -self.w_tau * float(tau @ tau) / self.limit**2,
            "reward_base": 0.0,
            "reward_termination": 0.0,
        }
        return obs, info


def damper(rates: slice) -> Callable[[np.ndarray], np.ndarray]:
    """The benchmark's policy: clip(-0.2 qd_m, -1, 1), qd_m = obs[rates]."""

    def policy(obs: np.ndarray) -> np.ndarray:
        out: np.ndarray = np.clip(-0.2 * obs[rates], -1.0, 1.0)
        return out

    return policy


def episodes(
    env: gym.Env[Any, Any], policy: Callable[[np.ndarray], np.ndarray], count: int, seed: int
) -> tuple[int, list[str]]:
    """Run ``count`` whole episodes; the steps taken and each episode's end."""
    steps, ends = 0, []
    for e in range(count):
        obs, _ = env.reset(seed=seed + e)
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            steps += 1
            if terminated or truncated:
                ends.append(str(info.get("status", "truncated")))
                break
    return steps, ends


def rates(
    runs: dict[str, tuple[gym.Env[Any, Any], Callable[[np.ndarray], np.ndarray]]],
    count: int,
    repeats: int,
) -> tuple[dict[str, float], dict[str, list[str]]]:
    """Steps per second of each environment (median over interleaved repeats of ``count``
    episodes, after one warm-up episode), and the ends of the episodes of the last repeat."""
    ends: dict[str, list[str]] = {}
    for env, policy in runs.values():
        episodes(env, policy, 1, seed=10_000)
    times: dict[str, list[float]] = {name: [] for name in runs}
    for r in range(repeats):
        for name, (env, policy) in runs.items():
            t0 = time.perf_counter()
            steps, ends[name] = episodes(env, policy, count, seed=r * count)
            times[name].append(steps / (time.perf_counter() - t0))
    return {name: statistics.median(v) for name, v in times.items()}, ends


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--repeats", type=int, default=5, help="interleaved repeats (default: %(default)s)"
    )
    parser.add_argument(
        "--episodes", type=int, default=2, help="episodes per repeat (default: %(default)s)"
    )
    parser.add_argument("--no-spatial", action="store_true", help="skip SpatialTracking-v0")
    args = parser.parse_args()  # fmt: skip
    import mujoco

    print(common.machine(("gymnasium", gym.__version__), ("mujoco", mujoco.__version__),
                         ("spacerobot", sr.__version__), load=True))  # fmt: skip
    if PEER_ID not in gym.registry:
        gym.register(id=PEER_ID, entry_point=MujocoPlanarTracking)
    peer = gym.make(PEER_ID)
    dev = peer.unwrapped.mass_matrix_deviation()  # type: ignore[attr-defined]
    print(
        f"peer: MuJoCo {mujoco.__version__}, mass matrix at q0 equal to spacerobot's to {dev:.1e}"
    )
    planar = damper(slice(2, 4))
    runs = {
        "PlanarTracking-v0": (gym.make("spacerobot/PlanarTracking-v0"), planar),
        "MuJoCo, the same bare plant": (peer, planar),
        'PlanarTracking-v0, residual="cnn_l2"': (
            gym.make("spacerobot/PlanarTracking-v0", residual="cnn_l2"), planar),
    }  # fmt: skip
    if not args.no_spatial:
        runs["SpatialTracking-v0"] = (
            gym.make("spacerobot/SpatialTracking-v0"),
            damper(slice(7, 14)),
        )
    with threadpool_limits(limits=1, user_api="blas"):
        found, ends = rates(runs, args.episodes, args.repeats)
    print(f"median of {args.repeats} interleaved repeats of {args.episodes} whole episodes "
          f"(resets and end-of-episode metrics included), one BLAS thread:")  # fmt: skip
    peer_rate = found["MuJoCo, the same bare plant"]
    for name, rate in found.items():
        print(f"  {name:40s} {rate:9,.0f} steps/s  {rate / peer_rate:5.2f}x MuJoCo  "
              f"(episodes ended: {', '.join(sorted(set(ends[name])))})")  # fmt: skip
    ratio = found["PlanarTracking-v0"] / peer_rate
    verdict = "met" if ratio >= TARGET_RATIO else "NOT met"
    print(f"target: PlanarTracking-v0 >= {TARGET_RATIO:g}x MuJoCo: {ratio:.2f}x, {verdict}")


if __name__ == "__main__":
    main()
