"""Tracking environments: a free-floating robot's tool follows a reference, one control period
per step (:class:`PlanarTrackingEnv`, :class:`SpatialTrackingEnv`).

Each environment is a thin wrapper over :class:`spacerobot.Stepper`: a step applies the
action's joint torques for one period of the scenario's :class:`~spacerobot.Sampling`
(default 10 ms, with its delay, noise and quantisation) while the compiled RK4 plant runs
(dt = 1 ms by default) in between.

Episode
    :meth:`~TrackingEnv.reset` draws, from the environment's generator (seeded by
    ``reset(seed=...)``), in this order: the true plant's seed (``true_robot(robot,
    uncertainty, delta=delta, seed=...)``, "random" with delta = 0.3 by default: every mass
    and inertia x U(0.7, 1.3)), the sensor noise's seed (``Sampling.seed``) and the start
    phase: the circle's phase phi0 moves by U(-phase_range, phase_range) (default 0.1 rad)
    with the robot's start kept, so the start error gains a tangential part of up to
    ``R phase_range`` (0.1 m on the paper's circle, whose radial start error is 0.119 m;
    15 mm on the spatial circle of radius 0.15 m, radial 50 mm). The same seed gives the
    same plant, noise and start, so identical actions give identical observations.
    An episode lasts ``t_final / period`` steps (2,000 on C1: 20 s at 10 ms); then
    ``truncated`` is True. ``terminated`` is True when the run stops early: a singular
    model ("singularity"), a divergence ("diverged": the tool farther than the scenario's
    divergence limit from the reference, or a runaway state), a NaN state ("nan"), an action
    that is not finite ("controller_error") or an aborting torque limit ("torque_limit").

Action, shape (n,)
    Joint torques scaled by ``torque_limit``: tau = torque_limit * clip(a, -1, 1) (N m). In
    residual mode (``residual="cnn_l2"``, ``"computed_torque"`` or ``"pd"``) the scenario
    runs that built-in controller and the action is added to its command,
    ``tau = tau_controller + torque_limit * clip(a, -1, 1)``; a zero action gives the run of
    the scenario simulated with that controller under the same sampling. An action of
    another shape raises ValueError; one that holds a NaN ends the episode.

Observation, float64, shape (2 n + 2 + 4 m) planar (14), (2 n + 6 + 4 m) spatial (32)
    What the controllers see at the update (the measurement, noisy when the sampling is),
    in this order (see :attr:`TrackingEnv.observation_labels`):

    ========================  =====  =====================================================
    block                     size   content, unit, bound of the Box
    ========================  =====  =====================================================
    joint positions           n      q_m, rad (revolute joints wrapped to [-pi, pi]);
                                     m for prismatic joints (bound P)
    joint rates               n      qd_m, rad/s (m/s), bound V
    base attitude             1 | 3  planar theta0 wrapped to [-pi, pi]; spatial the
                                     rotation vector of the base quaternion (|.| <= pi)
    base rate                 1 | 3  planar theta0'; spatial w0 in the base frame, rad/s,
                                     bound V
    tool position             m      x, m, bound P
    velocity error            m      x' - x_d', m/s, bound V
    reference position        m      x_d, m, bound P
    reference velocity        m      x_d', m/s, bound V
    ========================  =====  =====================================================

    Bounds: angles [-pi, pi] (wrapped, never clipped); rates and velocities
    V = :data:`RATE_BOUND` = 50 (rad/s or m/s); positions P = the divergence limit plus the
    largest |coordinate| the reference reaches (for a circle |c_i| + R), so a tool that
    has not diverged is inside. Values beyond a bound are clipped to it.

Reward
    ``r = -(|z1|^2 / R^2 + w_tau |tau|^2 / tau_max^2 + w_base theta0^2)`` at the end of the
    step: z1 = x - x_d the true tool's tracking error (m), R the circle's radius (1 m on C1,
    0.15 m on the spatial circle; ``error_scale`` for other references), tau the joint
    torques commanded in the step (N m; in residual mode the controller's plus the
    action's), tau_max = ``torque_limit``, theta0 the base's true attitude change since
    the start (rad: planar theta0(t) - theta0(0), not wrapped; spatial the angle of the
    rotation R0(0)^T R0(t)). Defaults: w_tau = :data:`W_TAU` = 1e-3 (a full torque on
    every joint costs like a tracking error of sqrt(1e-3 n) R: 45 mm on C1); w_base =
    :data:`W_BASE` = 1e-2 in the spatial environment (a base turned by 0.1 rad costs like
    a 1.5 mm error on its circle; the 7-joint arm can keep its base still while it
    tracks) and 0 in the planar one (two joints for two task coordinates: the tool's path
    fixes the base's turn, 9.1 rad in 20 s on C1 under the CNN-L2 law). The step that
    ends a run early is worth ``-termination_cost`` for it and for each step left in the
    horizon; by default ``(divergence_limit / R)^2`` (100 on C1), the tracking cost of a
    tool at the divergence limit, so that ending a run costs at least what tracking at
    that limit to the horizon would have.

Info, each step
    ``t`` (s), ``tracking_error`` (|z1|, m), ``z1`` (m), ``torque`` (tau, N m),
    ``momentum_drift`` (the true plant's max(|P - P(0)|, |L - L(0)|), the invariant the
    plant conserves), ``base_rotation`` (theta0 of the reward, rad), and the reward's terms
    ``reward_tracking``, ``reward_torque``, ``reward_base``, ``reward_termination`` (they sum
    to the reward). At the end of an episode (terminated or truncated) also ``status``,
    ``message`` and ``metrics`` (the run's :attr:`SimulationResult.metrics`; the whole
    result is :attr:`TrackingEnv.result`). On a step that ends a run early the observation
    and the state terms repeat the last update's (the run made no new measurement), their
    reward terms are 0 and ``reward_termination`` holds the whole reward.

References
----------
Zhang et al. (2015), eq. (8) (z1).
Design notes (``docs/design.md``), section 2.9 (sampled-data control).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar, TypeGuard

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

import spacerobot as sr
from spacerobot._validate import shown
from spacerobot.control.controllers import CNNL2Controller, ComputedTorque, TaskSpacePD
from spacerobot.simulation.sampling import Measurement, Sampling
from spacerobot.simulation.scenario import Scenario
from spacerobot.simulation.stepper import Stepper
from spacerobot.uncertainty import UNCERTAINTY_PRESETS, true_robot

__all__ = [
    "PHASE_RANGE",
    "PLANAR_TORQUE_LIMIT",
    "RATE_BOUND",
    "RESIDUALS",
    "SPATIAL_TORQUE_LIMIT",
    "W_BASE",
    "W_TAU",
    "PlanarTrackingEnv",
    "SpatialTrackingEnv",
    "TrackingEnv",
]

Array = NDArray[np.float64]

#: The built-in controllers of the residual mode, by name.
RESIDUALS: dict[str, type] = {
    "cnn_l2": CNNL2Controller,
    "computed_torque": ComputedTorque,
    "pd": TaskSpacePD,
}

#: N m: the CNN L2-gain law's peak |tau| on C1 sampled at 10 ms (12.40 N m), rounded up to a
#: whole N m; the planar action scale (tests/gym recomputes it).
PLANAR_TORQUE_LIMIT = 13.0
#: N m: the CNN L2-gain law's peak |tau| on satellite_7dof's circle sampled at 10 ms,
#: rounded up to a whole N m; the spatial action scale (tests/gym recomputes it).
SPATIAL_TORQUE_LIMIT = 20.0
#: The bound of every rate and velocity in the observation (rad/s, m/s).
RATE_BOUND = 50.0
#: The default half-width of the start phase's draw, rad.
PHASE_RANGE = 0.1
#: The reward's default weight of the torque, and of the base attitude where the robot can
#: keep its base still while it tracks (the spatial environment; the planar one: 0).
W_TAU, W_BASE = 1e-3, 1e-2
#: The control period when the scenario has no sampling, s.
PERIOD = 0.01
#: The statuses of a run that did not reach its horizon.
TERMINAL = ("singularity", "nan", "diverged", "torque_limit", "controller_error")


class TrackingEnv(gym.Env[Array, Array]):
    """A scenario's tracking task as a Gymnasium environment (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        Its robot, nominal model, reference, disturbance, horizon (``t_final``, a whole
        number of periods), sampling (None: :data:`PERIOD`, no delay, exact measurement),
        limits and divergence limit.
    residual : {None, "cnn_l2", "computed_torque", "pd"}
        None: the action is the whole torque. A name: the action is added to that built-in
        controller's command (the scenario's controller when it is of that class, else the
        class with its default gains).
    uncertainty : str or None
        The true plant's preset (:func:`spacerobot.true_robot`), drawn at each reset; None
        keeps the scenario's ``true_robot``.
    delta : float
        Its relative half-width for "random" and "com_offset".
    phase_range : float
        Half-width of the start phase's draw, rad (circles only; 0: the scenario's phase).
    sampling : Sampling, optional
        Replaces the scenario's (its ``seed`` is drawn at each reset).
    torque_limit : float, optional
        tau_max, N m: the action's scale (default the scenario's ``torque_limit``, else the
        class's :attr:`DEFAULT_TORQUE_LIMIT`).
    t_final : float, optional
        The horizon, s (default the scenario's).
    w_tau : float
        The reward's weight of the torque.
    w_base : float, optional
        The reward's weight of the base's turn (default the class's
        :attr:`DEFAULT_W_BASE`).
    error_scale : float, optional
        R of the reward, m (default the reference's radius; required for a reference
        without one).
    termination_cost : float, optional
        The cost of each step left when a run stops early (default
        ``(divergence_limit / R)^2``).
    render_mode : None
        No rendering.

    Attributes
    ----------
    scenario : Scenario
        The environment's scenario (with its sampling, horizon and residual controller).
    episode : Scenario
        The current episode's: ``scenario`` with the drawn plant, phase and noise seed.
    result : SimulationResult or None
        The last episode's run, once it has ended.
    observation_labels : tuple of str
        The observation's entries, in order.
    torque_limit, horizon, period, error_scale, termination_cost, w_tau, w_base
        tau_max (N m), the steps of an episode, the control period (s), R (m), the cost of a
        step left when a run stops early, the reward's weights.
    """

    metadata = {"render_modes": []}  # noqa: RUF012 (Env declares it an instance variable)
    KIND: ClassVar[str] = ""
    DEFAULT_TORQUE_LIMIT: ClassVar[float] = 0.0
    DEFAULT_W_BASE: ClassVar[float] = W_BASE

    def __init__(
        self,
        scenario: Scenario,
        *,
        residual: str | None = None,
        uncertainty: str | None = "random",
        delta: float = 0.3,
        phase_range: float = PHASE_RANGE,
        sampling: Sampling | None = None,
        torque_limit: float | None = None,
        t_final: float | None = None,
        w_tau: float = W_TAU,
        w_base: float | None = None,
        error_scale: float | None = None,
        termination_cost: float | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(
                f"render_mode: this environment does not render, got {shown(render_mode)}"
            )
        self.render_mode = None
        self.scenario = _base_scenario(self.KIND, scenario, residual, sampling, t_final)
        s = self.scenario
        self.residual = residual
        self.uncertainty, self.delta = _uncertainty(uncertainty, delta)
        self.phase_range = _non_negative("phase_range", phase_range)
        self.w_tau = _non_negative("w_tau", w_tau)
        self.w_base = _non_negative("w_base", self.DEFAULT_W_BASE if w_base is None else w_base)
        limit = torque_limit if torque_limit is not None else s.torque_limit
        self.torque_limit = _positive(
            "torque_limit", self.DEFAULT_TORQUE_LIMIT if limit is None else limit
        )
        self.error_scale = _error_scale(s.reference, error_scale)
        cost = (s.divergence_limit / self.error_scale) ** 2
        self.termination_cost = _non_negative(
            "termination_cost", cost if termination_cost is None else termination_cost
        )
        assert s.sampling is not None
        self.period = s.sampling.period
        self.horizon = _horizon(s)
        self.n_joints: int = s.robot.n_joints
        self._exact = s.sampling.noiseless and not any(
            v for _, values in s.sampling.quantization for v in values
        )
        self._layout = _Layout(s)
        self.observation_labels: tuple[str, ...] = self._layout.labels
        self.observation_space = spaces.Box(
            -self._layout.bound, self._layout.bound, dtype=np.float64
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.n_joints,), dtype=np.float64)
        self.result: sr.SimulationResult | None = None
        self.episode: Scenario = s
        self._stepper: Stepper | None = None

    @property
    def stepper(self) -> Stepper:
        """The episode's :class:`~spacerobot.Stepper` (its measurement, true state, result).

        Raises
        ------
        ValueError
            Before the first :meth:`reset`.
        """
        if self._stepper is None:
            raise ValueError("stepper: no episode yet; call reset() first")
        return self._stepper

    # ----------------------------------------------------------------------- the episode

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Array, dict[str, Any]]:
        """Start an episode: a new plant, noise seed and start phase from the generator.

        Parameters
        ----------
        seed : int, optional
            Seeds the environment's generator (Gymnasium's convention).
        options : dict, optional
            Takes no keys.

        Returns
        -------
        obs : ndarray, shape (observation size,)
        info : dict
            ``t``, ``tracking_error``, ``z1``, ``torque`` (zeros), ``momentum_drift`` (0).
        """
        super().reset(seed=seed)
        if options:
            raise ValueError(
                f"options: this environment takes none, got {', '.join(map(str, options))}"
            )
        self.episode = self._episode_scenario()
        self._stepper = Stepper(self.episode)
        m = self._stepper.reset()
        if m is None:
            raise ValueError(
                "scenario: the nominal model is singular at the start; choose another start"
            )
        self.steps, self.result, self._ended = 0, None, False
        q, qd = self._truth(m)
        P0, L0 = sr.momentum(self.episode.true_robot, q, qd)
        self._P0, self._L0 = _floats(P0), _floats(L0)
        self._start = self._layout.attitude(q)
        self._tau = np.zeros(self.n_joints)
        self._obs = self._layout.observe(m)
        self._last = self._state_info(m, q, qd, self._tau)
        return self._obs.copy(), dict(self._last, z1=self._last["z1"].copy(),
                                      torque=self._tau.copy())  # fmt: skip

    def _episode_scenario(self) -> Scenario:
        """The scenario of a new episode: the draws of the generator, in the documented
        order (plant seed, noise seed, phase)."""
        s, rng = self.scenario, self.np_random
        plant_seed = int(rng.integers(0, 2**63 - 1))
        noise_seed = int(rng.integers(0, 2**63 - 1))
        phase = self.phase_range * float(rng.uniform(-1.0, 1.0))
        changes: dict[str, Any] = {"sampling": _reseeded(s.sampling, noise_seed)}
        if self.uncertainty is not None:
            changes["true_robot"] = true_robot(
                s.robot, self.uncertainty, delta=self.delta, seed=plant_seed
            )
        if phase != 0.0 and _is_circle(s.reference):
            changes["reference"] = dataclasses.replace(s.reference, phase=s.reference.phase + phase)
        return dataclasses.replace(s, **changes)

    def step(self, action: ArrayLike) -> tuple[Array, float, bool, bool, dict[str, Any]]:
        """Apply the action for one control period.

        Parameters
        ----------
        action : array_like, shape (n,)
            In [-1, 1] (clipped); a NaN ends the episode with status "controller_error".

        Returns
        -------
        obs, reward, terminated, truncated, info
            See the module docstring.

        Raises
        ------
        ValueError
            For an action of another shape or not numbers, or a step after the episode ended.
        """
        a = self._action(action)
        stepper = self._stepper
        if stepper is None or self._ended:
            raise ValueError("step: the episode has ended (or not begun); call reset()")
        tau = self._command(a)
        m = None if tau is None else stepper.step(tau)
        if tau is None or m is None:
            return self._stopped()
        self.steps += 1
        self._tau = tau
        q, qd = self._truth(m)
        self._obs = self._layout.observe(m)
        info = self._state_info(m, q, qd, tau)
        reward = info["reward_tracking"] + info["reward_torque"] + info["reward_base"]
        self._last = info
        truncated = self.steps >= self.horizon
        terminated = False
        if truncated:
            terminated = self._close(a)
            info.update(self._final_info())
        return self._obs.copy(), float(reward), terminated, truncated, info

    def _action(self, action: ArrayLike) -> Array:
        """The action as a float64 (n,) array clipped to [-1, 1] (a NaN stays)."""
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(
                f"Action is not an array of numbers: {shown(action)}; expected shape "
                f"{(self.n_joints,)}"
            ) from None
        if a.shape != (self.n_joints,):
            raise ValueError(
                f"Action dimension mismatch. Expected {(self.n_joints,)}, found {a.shape}"
            )
        clipped: Array = np.minimum(a, 1.0)
        np.maximum(clipped, -1.0, out=clipped)
        return clipped

    def _command(self, a: Array) -> Array | None:
        """The joint torques of action ``a``: the controller's command plus the scaled
        action (residual mode), or the scaled action; None when the controller ended the
        run."""
        assert self._stepper is not None
        scaled = self.torque_limit * a
        if self.residual is None:
            return scaled
        base = self._stepper.builtin_command()
        return None if base is None else base + scaled

    def _close(self, a: Array) -> bool:
        """End the run at the horizon: its last row logged with the last action's torque (on
        the controller's last command in residual mode). Whether that stopped it."""
        assert self._stepper is not None
        tau = self._command(a)
        if tau is not None:
            self._stepper.step(tau)
        self._ended = True
        self.result = self._stepper.result()
        return self.result.status in TERMINAL

    def _stopped(self) -> tuple[Array, float, bool, bool, dict[str, Any]]:
        """The step on which the run stopped before its next update (the horizon is a
        whole number of periods, so only a run that ends early gets here): terminated, worth
        the termination cost of this step and of each one left."""
        assert self._stepper is not None
        self.steps += 1
        self._ended = True
        self.result = self._stepper.result()
        reward = -self.termination_cost * (self.horizon - self.steps + 1)
        info = dict(self._last, z1=self._last["z1"].copy(), torque=self._tau.copy())
        info.update(reward_tracking=0.0, reward_torque=0.0, reward_base=0.0,
                    reward_termination=reward, **self._final_info())  # fmt: skip
        return self._obs.copy(), float(reward), True, False, info

    def _final_info(self) -> dict[str, Any]:
        assert self.result is not None
        r = self.result
        return {"status": r.status, "message": r.message, "metrics": dict(r.metrics)}

    # ----------------------------------------------------------------------- the reward

    def _truth(self, m: Measurement) -> tuple[Array, Array]:
        """The true ``(q, qd)`` at the update of measurement ``m``: the measured ones where the
        sampling is exact (no noise, no quantisation: the same numbers), else the plant's."""
        if self._exact:
            return m.q, m.qd
        assert self._stepper is not None
        return self._stepper.true_state()

    def _state_info(self, m: Measurement, q: Array, qd: Array, tau: Array) -> dict[str, Any]:
        """The step's info: the true tracking error, the torque, the momentum drift and the
        reward's terms at the update of measurement ``m`` (true state ``q``, ``qd``)."""
        s = self.episode
        x = m.x if self._exact else sr.end_effector(s.true_robot, q, frame=s.frame)
        z1 = [a - b for a, b in zip(x.tolist(), m.x_d.tolist(), strict=True)]
        e2 = _squared(z1)
        P, L = sr.momentum(s.true_robot, q, qd)
        drift = math.sqrt(max(_squared_change(P, self._P0), _squared_change(L, self._L0)))
        theta = self._layout.attitude_change(self._start, q)
        return {
            "t": m.t,
            "tracking_error": math.sqrt(e2),
            "z1": np.array(z1),
            "torque": tau.copy(),
            "momentum_drift": drift,
            "base_rotation": theta,
            "reward_tracking": -e2 / self.error_scale**2,
            "reward_torque": -self.w_tau * _squared(tau.tolist()) / self.torque_limit**2,
            "reward_base": -self.w_base * theta * theta,
            "reward_termination": 0.0,
        }

    def render(self) -> None:
        """No rendering (``render_mode`` is None)."""
        return None


class PlanarTrackingEnv(TrackingEnv):
    """``spacerobot/PlanarTracking-v0``: the paper's robot tracking the paper's circle.

    Parameters
    ----------
    scenario : Scenario, optional
        A planar scenario; default :func:`spacerobot.paper_scenario` ("C1": k1 = 10, k2 = 5,
        the paper's disturbance, 20 s).
    **options
        See :class:`TrackingEnv`; torque_limit defaults to :data:`PLANAR_TORQUE_LIMIT`,
        w_base to 0: the paper's robot has two joints for two task coordinates, so the
        tool's path fixes how its base turns (on C1 the CNN-L2 law's base turns 9.1 rad in
        20 s, about 4.5 rad a lap), and a weight on theta0 would price the reference more
        than the policy.
    """

    KIND = "planar"
    DEFAULT_TORQUE_LIMIT = PLANAR_TORQUE_LIMIT
    DEFAULT_W_BASE = 0.0

    def __init__(self, scenario: Scenario | None = None, **options: Any) -> None:
        super().__init__(scenario or sr.paper_scenario("C1"), **options)


class SpatialTrackingEnv(TrackingEnv):
    """``spacerobot/SpatialTracking-v0``: ``satellite_7dof`` tracking a 3-D circle.

    Parameters
    ----------
    scenario : Scenario, optional
        Any spatial scenario with a position task; default
        :func:`spacerobot.circle_scenario` ("satellite_7dof": radius 0.15 m, one lap in 5 s,
        10 s).
    **options
        See :class:`TrackingEnv`; torque_limit defaults to :data:`SPATIAL_TORQUE_LIMIT`.
    """

    KIND = "spatial"
    DEFAULT_TORQUE_LIMIT = SPATIAL_TORQUE_LIMIT

    def __init__(self, scenario: Scenario | None = None, **options: Any) -> None:
        super().__init__(scenario or sr.circle_scenario("satellite_7dof"), **options)


# --------------------------------------------------------------------------- observations


class _Layout:
    """The observation's blocks for one scenario: labels, bounds, and the vector of a
    measurement. Built from Python floats: a dozen numbers per step cost less so than
    through a numpy call each."""

    def __init__(self, s: Scenario) -> None:
        n, m = s.robot.n_joints, s.task_dim
        self.planar = s.kind == "planar"
        self.n, self.m = n, m
        self.nq = (3 if self.planar else 7) + n
        nb = 1 if self.planar else 3
        types = ("revolute",) * n if self.planar else _coordinate_types(s.robot)
        self.revolute = tuple(t != "prismatic" for t in types)
        P = s.divergence_limit + _reach(s)
        axes = "xy" if m == 2 else "xyz"
        base = ("theta0",) if self.planar else ("rx0", "ry0", "rz0")
        rate = ("theta0_dot",) if self.planar else ("wx0", "wy0", "wz0")
        blocks: list[tuple[tuple[str, ...], list[float]]] = [
            (tuple(f"q{j + 1}" for j in range(n)), [math.pi if r else P for r in self.revolute]),
            (tuple(f"q{j + 1}_dot" for j in range(n)), [RATE_BOUND] * n),
            (base, [math.pi] * nb),
            (rate, [RATE_BOUND] * nb),
            (tuple(axes), [P] * m),
            (tuple(f"e{a}_dot" for a in axes), [RATE_BOUND] * m),
            (tuple(f"{a}_d" for a in axes), [P] * m),
            (tuple(f"{a}_d_dot" for a in axes), [RATE_BOUND] * m),
        ]
        self.labels = tuple(label for names, _ in blocks for label in names)
        self._bounds = [b for _, bounds in blocks for b in bounds]
        self.bound: Array = np.array(self._bounds)

    def observe(self, meas: Measurement) -> Array:
        """The observation of a measurement (a new array)."""
        n, m = self.n, self.m
        q, qd = meas.q.tolist(), meas.qd.tolist()
        joints = [
            _wrap(a) if r else a for a, r in zip(q[self.nq - n :], self.revolute, strict=True)
        ]
        if self.planar:
            base, rate = [_wrap(q[2])], [qd[2]]
        else:
            base, rate = _rotation_vector(q[3:7]), qd[3:6]
        x_d, xd_d = meas.x_d.tolist(), meas.xd_d.tolist()
        error = [a - b for a, b in zip(meas.xd.tolist()[:m], xd_d, strict=True)]
        values = joints + qd[len(qd) - n :] + base + rate + meas.x.tolist()[:m] + error + x_d + xd_d
        return np.array([min(max(v, -b), b) for v, b in zip(values, self._bounds, strict=True)])

    def attitude(self, q: Array) -> list[float]:
        """The base attitude of configuration q: planar [theta0], spatial its quaternion."""
        out: list[float] = (q[2:3] if self.planar else q[3:7]).tolist()
        return out

    def attitude_change(self, start: list[float], q: Array) -> float:
        """The angle the base has turned from attitude ``start`` to configuration q, rad
        (planar: theta0 - theta0(0), not wrapped; spatial: in [0, pi])."""
        if self.planar:
            return float(q[2]) - start[0]
        return _angle_between(start, q[3:7].tolist())


def _coordinate_types(robot: Any) -> tuple[str, ...]:
    """The joint types of a spatial robot's coordinates (its tree joints but the mimic
    followers, in the order of ``q[7:]``)."""
    types = dict(zip(robot.joint_names, robot.joint_types, strict=True))
    return tuple(types[name] for name in robot.coordinate_names)


def _wrap(a: float) -> float:
    """An angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _rotation_vector(quat: list[float]) -> list[float]:
    """The rotation vector (axis times angle, |.| <= pi) of a unit quaternion (x, y, z, w)."""
    x, y, z, w = quat
    s = math.sqrt(x * x + y * y + z * z)
    if s == 0.0:
        return [0.0, 0.0, 0.0]
    angle = 2.0 * math.atan2(s, w)
    if angle > math.pi:
        angle -= 2.0 * math.pi
    f = angle / s
    return [f * x, f * y, f * z]


def _angle_between(q0: list[float], q1: list[float]) -> float:
    """The angle of the rotation between two unit quaternions (x, y, z, w), in [0, pi]."""
    dot = abs(sum(a * b for a, b in zip(q0, q1, strict=True)))
    return 2.0 * math.acos(min(dot, 1.0))


def _squared(v: list[float]) -> float:
    """|v|^2."""
    return sum(a * a for a in v)


def _floats(v: Array) -> list[float]:
    """A vector or a scalar (0-d array) as a list of floats."""
    out = v.tolist()
    return out if isinstance(out, list) else [out]


def _squared_change(v: Array, v0: list[float]) -> float:
    """|v - v0|^2 of a vector or a scalar (a 0-d array) and its start."""
    return sum((a - b) ** 2 for a, b in zip(_floats(v), v0, strict=True))


def _reach(s: Scenario) -> float:
    """The largest |coordinate| of the reference over the horizon, m (a circle's exactly,
    over every phase: |c_i| + R)."""
    ref = s.reference
    if _is_circle(ref):
        return float(np.max(np.abs(ref.centre))) + float(ref.radius)
    t = np.arange(s.n_steps + 1) * s.dt
    return float(np.max(np.abs(ref.evaluate(t)[:, 0])))


def _is_circle(ref: Any) -> TypeGuard[sr.Circle | sr.Circle3D]:
    return isinstance(ref, sr.Circle | sr.Circle3D)


# --------------------------------------------------------------------------- options


def _base_scenario(
    kind: str,
    scenario: Any,
    residual: str | None,
    sampling: Sampling | None,
    t_final: float | None,
) -> Scenario:
    """The environment's scenario: of its kind, with a sampling, horizon and controller."""
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario: expected a spacerobot.Scenario, got {shown(scenario)}")
    if scenario.kind != kind:
        raise ValueError(
            f"scenario: this environment takes a {kind} scenario, got a {scenario.kind} one"
        )
    if scenario.task != "position":
        raise ValueError(
            f"scenario.task: the environment tracks a position, got {shown(scenario.task)}"
        )
    if sampling is not None and not isinstance(sampling, Sampling):
        raise ValueError(f"sampling: expected spacerobot.Sampling, got {shown(sampling)}")
    changes: dict[str, Any] = {"sampling": sampling or scenario.sampling or Sampling(period=PERIOD)}
    if t_final is not None:
        changes["t_final"] = t_final
    if residual is not None:
        if residual not in RESIDUALS:
            raise ValueError(
                f"residual: unknown {shown(residual)}; choose one of {', '.join(RESIDUALS)} or None"
            )
        cls = RESIDUALS[residual]
        if type(scenario.controller) is not cls:
            changes["controller"] = cls()
    return dataclasses.replace(scenario, **changes)


def _reseeded(sampling: Sampling | None, seed: int) -> Sampling:
    """``sampling`` with another noise seed."""
    assert sampling is not None
    return dataclasses.replace(sampling, seed=seed)


def _horizon(s: Scenario) -> int:
    """The steps of an episode: t_final / period, a whole number."""
    assert s.sampling is not None
    period, _ = s.sampling.steps(s.dt)
    if s.n_steps % period:
        raise ValueError(
            f"t_final: {s.t_final:g} s is not a whole number of control periods of "
            f"{s.sampling.period:g} s; choose a multiple"
        )
    return s.n_steps // period


def _uncertainty(uncertainty: str | None, delta: float) -> tuple[str | None, float]:
    if uncertainty is not None and uncertainty not in UNCERTAINTY_PRESETS:
        raise ValueError(
            f"uncertainty: unknown preset {shown(uncertainty)}; choose one of "
            f"{', '.join(UNCERTAINTY_PRESETS)} or None"
        )
    d = _non_negative("delta", delta)
    if d >= 1.0:
        raise ValueError(f"delta: must lie in [0, 1), got {d}")
    return uncertainty, d


def _error_scale(reference: Any, given: float | None) -> float:
    if given is not None:
        return _positive("error_scale", given)
    radius = getattr(reference, "radius", None)
    if radius is None:
        raise ValueError(
            f"error_scale: the reference ({type(reference).__name__}) has no radius; give R, m"
        )
    return float(radius)


def _non_negative(field: str, value: Any) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0:
        raise ValueError(f"{field}: must be a non-negative number, got {shown(value)}")
    return float(value)


def _positive(field: str, value: Any) -> float:
    if _non_negative(field, value) <= 0:
        raise ValueError(f"{field}: must be a positive number, got {shown(value)}")
    return float(value)
