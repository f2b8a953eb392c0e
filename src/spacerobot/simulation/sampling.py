"""What a controller sees, and when: :class:`Sampling` (a flight computer's rate, delay, sensor
noise and quantisation) and :class:`Measurement` (one sample, for controllers written in Python).

With ``Scenario.sampling = None`` (the default) the controller runs continuously: the law is
evaluated at every RK4 stage on the true state. With a :class:`Sampling`, it runs as a sampled
-data controller:

* **Period and hold.** The controller runs at ``t_k = k T`` (``T = period``, a whole number of
  RK4 steps) on the measurement taken at ``t_k``; its torque is held constant (zero-order
  hold) until it is replaced.
* **Delay.** The torque computed at ``t_k`` is applied from ``t_k + delay`` (a whole number of
  RK4 steps, any fraction or multiple of the period). Before the first command arrives the
  joints get no torque.
* **The controller's own states** (network weights, command filter) are updated once per
  period: their ODE is integrated over the period by one classic RK4 step with the
  measurement and the reference held at their values at ``t_k``, so the controller is the
  discrete-time system ``c_{k+1} = Phi(c_k, m_k, r_k)``. The torque of sample k is the law at
  ``c_k``. As T shrinks to dt with no delay the run converges to the continuous one, at first
  order in T.
* **Measurement.** The plant integrates the truth; the controller sees
  ``quantize(truth + noise)`` per channel: ``"q"`` the joint positions, ``"qd"`` the joint
  rates, ``"base_pose"`` the base position and attitude (planar ``[x0, y0, theta0]``; spatial
  ``[p0 (3), rotation vector (3)]``, the attitude noise turning the measured base quaternion),
  ``"base_twist"`` the base velocity (planar ``[x0', y0', theta0']``; spatial ``[v0, w0]``,
  base frame). Noise is zero-mean Gaussian with standard deviation sigma (a scalar, or one
  value per coordinate of the channel), seeded by ``seed``: the same seed gives the same run,
  and the draws of one channel do not depend on the sigma of another. Quantisation rounds to
  the nearest multiple of the resolution (rad, m, rad/s, m/s): ``r floor(v / r + 1/2)``.
  The tool position and velocity the laws use follow from the measured state through the
  kinematics (the same for the nominal and the true model: uncertainty scales masses and
  inertias only).

References
----------
Design notes (``docs/design.md``), section 2.9 (sampled-data control).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spacerobot import _validate

__all__ = ["CHANNELS", "Measurement", "Sampling"]

Array = NDArray[np.float64]

#: The measured channels, in the order of the noise draws of one sample.
CHANNELS = ("base_pose", "q", "base_twist", "qd")

#: The default period of a Python controller when a scenario has no sampling, s.
PYTHON_PERIOD = 0.01


def _channel_values(field: str, given: Any) -> tuple[tuple[str, tuple[float, ...]], ...]:
    """A ``{channel: sigma or resolution}`` mapping as sorted ``(channel, values)`` pairs, each
    value finite and non-negative (a scalar is a 1-tuple, broadcast later)."""
    if given is None:
        return ()
    if isinstance(given, tuple) and all(isinstance(p, tuple) and len(p) == 2 for p in given):
        given = dict(given)  # the stored form (dataclasses.replace passes it back)
    if not isinstance(given, Mapping):
        raise ValueError(
            f"sampling.{field}: expected a table of channels ({', '.join(CHANNELS)}) to values, "
            f"got {_validate.shown(given)}"
        )
    pairs = []
    for name, value in given.items():
        if name not in CHANNELS:
            raise ValueError(
                f"sampling.{field}.{name}: unknown channel; choose among {', '.join(CHANNELS)}"
            )
        where = f"sampling.{field}.{name}"
        raw = value if isinstance(value, list | tuple | np.ndarray) else [value]
        values = tuple(_validate.finite(where, v, refuse_nan=True) for v in raw)
        if not values:
            raise ValueError(f"{where}: expected a number or a list of numbers, got none")
        if any(v < 0 for v in values):
            raise ValueError(f"{where}: must not be negative, got {list(values)}")
        pairs.append((str(name), values))
    return tuple(sorted(pairs))


@dataclasses.dataclass(frozen=True)
class Sampling:
    """A sampled-data controller: its period, delay, sensor noise and quantisation.

    Parameters
    ----------
    period : float
        T, the control period in s; a whole number of the scenario's RK4 steps ``dt``.
    delay : float, optional
        Computation and communication delay in s, a whole number of ``dt`` (default 0): the
        torque computed at ``t_k`` is applied from ``t_k + delay``.
    noise : mapping, optional
        ``{channel: sigma}``: zero-mean Gaussian noise on the measured channels ("q", "qd",
        "base_pose", "base_twist"; see the module docstring), sigma a number or one per
        coordinate of the channel (rad, m, rad/s, m/s).
    quantization : mapping, optional
        ``{channel: resolution}``: the measurement rounded to multiples of the resolution, e.g.
        ``{"q": 2 * pi / 2**14}`` for 14-bit encoders; 0 for none.
    seed : int, optional
        Seed of the noise (``numpy.random.SeedSequence``); default 0.

    The noise and quantisation tables are kept as sorted ``(channel, values)`` pairs (so that a
    Sampling is hashable); ``dict(sampling.noise)`` gives the mapping back.
    """

    period: float
    delay: float = 0.0
    noise: Any = None
    quantization: Any = None
    seed: int = 0

    def __post_init__(self) -> None:
        _validate.set_field(self, "period", _validate.positive("sampling.period", self.period))
        delay = _validate.finite("sampling.delay", self.delay, refuse_nan=True)
        if delay < 0:
            raise ValueError(f"sampling.delay: must not be negative, got {delay}")
        _validate.set_field(self, "delay", delay)
        _validate.set_field(self, "noise", _channel_values("noise", self.noise))
        _validate.set_field(
            self, "quantization", _channel_values("quantization", self.quantization)
        )
        _validate.set_field(self, "seed", _validate.index("sampling.seed", self.seed))

    def steps(self, dt: float) -> tuple[int, int]:
        """``(period, delay)`` in RK4 steps of ``dt``.

        Raises
        ------
        ValueError
            If either is not a whole number of steps (within 1e-9 relative), naming it.
        """
        out = []
        for name, value in (("period", self.period), ("delay", self.delay)):
            k = round(value / dt)
            if abs(k * dt - value) > 1e-9 * max(value, dt) or (name == "period" and k < 1):
                raise ValueError(
                    f"sampling.{name}: {value:g} s is not a whole number of RK4 steps of "
                    f"dt = {dt:g} s; choose a multiple of dt"
                )
            out.append(int(k))
        return out[0], out[1]

    def sigma(self, channel: str, size: int) -> Array:
        """The noise's standard deviations of ``channel``, broadcast to ``size`` coordinates.

        Raises
        ------
        ValueError
            If the channel was given a list of another length.
        """
        return _broadcast("noise", channel, dict(self.noise).get(channel, (0.0,)), size)

    def resolution(self, channel: str, size: int) -> Array:
        """The quantisation resolutions of ``channel`` (0: none), broadcast to ``size``."""
        values = dict(self.quantization).get(channel, (0.0,))
        return _broadcast("quantization", channel, values, size)

    @property
    def noiseless(self) -> bool:
        """Whether every noise sigma is zero."""
        return all(v == 0.0 for _, values in self.noise for v in values)


def _broadcast(field: str, channel: str, values: tuple[float, ...], size: int) -> Array:
    if len(values) == 1:
        return np.full(size, values[0])
    if len(values) != size:
        raise ValueError(
            f"sampling.{field}.{channel}: expected one value or {size} (one per coordinate), "
            f"got {len(values)}"
        )
    return np.array(values, dtype=np.float64)


def samples(period_steps: int, n_steps: int) -> int:
    """The number of controller updates of a run: at steps 0, P, 2P, ... up to n_steps."""
    return n_steps // period_steps + 1


def coordinate_tables(sampling: Sampling, sizes: Mapping[str, int]) -> tuple[Array, Array]:
    """The noise sigmas and the quantisation resolutions of every measured coordinate, the
    channels in the order of :data:`CHANNELS`, channel c taking ``sizes[c]`` coordinates."""
    sigma = np.concatenate([sampling.sigma(c, sizes[c]) for c in CHANNELS])
    res = np.concatenate([sampling.resolution(c, sizes[c]) for c in CHANNELS])
    return sigma, res


def noise_table(sampling: Sampling, sizes: Mapping[str, int], n_samples: int) -> Array:
    """The noise of each update, (n_samples, coordinates): standard normal draws of the seed
    times each coordinate's sigma. The draws are the same for every sigma, so that sweeping a
    sigma scales one realisation (common random numbers); all zeros without noise."""
    sigma, _ = coordinate_tables(sampling, sizes)
    if not np.any(sigma):
        return np.zeros((n_samples, sigma.shape[0]))
    rng = np.random.default_rng(np.random.SeedSequence(sampling.seed))
    out: Array = rng.standard_normal((n_samples, sigma.shape[0])) * sigma
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class Measurement:
    """What a controller written in Python sees at one sample (read-only arrays).

    Attributes
    ----------
    t : float
        The sample time t_k, s.
    q, qd : ndarray
        The measured generalized coordinates and velocities, in the engine's convention
        (planar ``[x0, y0, theta0, q_m]`` and its rate; spatial ``[p0, quat0 (x, y, z, w),
        q_m]`` and ``[v0, w0 (base frame), qd_m]``).
    x, xd : ndarray, shape (m,)
        The tool position and velocity (m, m/s) from the measured state through the nominal
        model (for a spatial pose task, the attitude error e_R and its rate follow).
    x_d, xd_d, xdd_d : ndarray, shape (m,)
        The reference position, velocity and acceleration at t_k.
    robot : PlanarRobot or SpatialRobot
        The nominal model, usable with :func:`spacerobot.generalized_jacobian`,
        :func:`spacerobot.mass_matrix` and the other dynamics functions.
    """

    t: float
    q: Array
    qd: Array
    x: Array
    xd: Array
    x_d: Array
    xd_d: Array
    xdd_d: Array
    robot: Any

    def __post_init__(self) -> None:
        for value in (self.q, self.qd, self.x, self.xd, self.x_d, self.xd_d, self.xdd_d):
            if value.flags.writeable:
                value.flags.writeable = False

    @property
    def q_m(self) -> Array:
        """The measured joint positions alone."""
        return self.q[self.q.shape[0] - self.robot.n_joints :]

    @property
    def qd_m(self) -> Array:
        """The measured joint rates alone."""
        return self.qd[self.qd.shape[0] - self.robot.n_joints :]


def check(sampling: Any, dt: float) -> None:
    """Refuse a Scenario's ``sampling`` that is not a :class:`Sampling`, or whose period or
    delay is not a whole number of RK4 steps."""
    if sampling is None:
        return
    if not isinstance(sampling, Sampling):
        raise ValueError(
            f"sampling: expected spacerobot.Sampling(period, ...) or None, got "
            f"{_validate.shown(sampling)}"
        )
    sampling.steps(dt)
    if not math.isfinite(sampling.period):
        raise ValueError("sampling.period: must be finite")
