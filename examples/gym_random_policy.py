"""A random policy against the paper's controller as a residual policy, on PlanarTracking-v0.

Run ``python examples/gym_random_policy.py`` (needs ``pip install "spacerobot[gym]"``). Over
5 episodes each (the seeds 0 to 4: five random plants, start phases and noise seeds; 20 s at
10 ms, 2,000 steps), it runs

* a random policy: actions uniform in [-1, 1], the whole joint torque (direct mode);
* the zero-residual CNN-L2 policy: ``residual="cnn_l2"`` and the zero action, so the torque
  is the paper's controller's (the run of ``sr.simulate`` of the same sampled scenario);

and prints each one's mean return. It exits 0 when the CNN-L2 residual's mean return is the
higher, 1 otherwise. The same loop trains any Gymnasium-compatible agent: replace the policy
by the agent's (see the README, "Reinforcement learning").
"""

from __future__ import annotations

import sys
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import spacerobot.gym  # noqa: F401  (registers the environments)

EPISODES = 5


def mean_return(env: gym.Env, policy: Callable[[np.ndarray], np.ndarray]) -> float:
    """The mean over EPISODES episodes (seeds 0, 1, ...) of the sum of the rewards."""
    returns = []
    for seed in range(EPISODES):
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy(obs))
            total += float(reward)
            done = terminated or truncated
        print(f"  seed {seed}: return {total:12.4f} ({info['status']} at t = {info['t']:.2f} s)")
        returns.append(total)
    return float(np.mean(returns))


def main() -> int:
    random_env = gym.make("spacerobot/PlanarTracking-v0")
    random_env.action_space.seed(0)
    print("random policy (actions uniform in [-1, 1]):")
    random_return = mean_return(random_env, lambda obs: random_env.action_space.sample())
    cnn_env = gym.make("spacerobot/PlanarTracking-v0", residual="cnn_l2")
    zero = np.zeros(cnn_env.action_space.shape)
    print('zero-residual CNN-L2 policy (residual="cnn_l2", action 0):')
    cnn_return = mean_return(cnn_env, lambda obs: zero)
    print(f"mean return over {EPISODES} episodes: random policy {random_return:.4f}, "
          f"zero-residual CNN-L2 {cnn_return:.4f}")  # fmt: skip
    if cnn_return > random_return:
        print("the CNN-L2 residual's mean return is the higher")
        return 0
    print("the CNN-L2 residual's mean return is NOT the higher")
    return 1


if __name__ == "__main__":
    sys.exit(main())
