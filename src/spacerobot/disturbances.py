"""Joint-space disturbance torques tau_d(t) and actuator faults: vectorised functions of time.

The compiled simulator tabulates these on the RK4 stage grid ``t_j = j dt / 2`` before a run,
so every object here depends on time only (and on the joint count it is asked for).

Glossary
--------
tau_d : disturbance torque on the joints, shape (n_joints,), in N m (added to the plant).
a, n_c : amplitude (N m) and frequency (rad/s) of the paper's disturbance (Table 1).
eta, b : actuator effectiveness in [0, 1] and bias (N m): a faulty joint applies
    ``eta tau + b`` instead of the commanded tau.

References
----------
Zhang et al. (2015), Table 1 (tau_d); design notes (``docs/design.md``), section 5.2.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any, ClassVar, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot._errors import shown
from spacerobot._validate import (
    called,
    finite,
    integer,
    number,
    plain,
    positive,
    result,
    set_field,
    times,
)

__all__ = [
    "DISTURBANCES",
    "ActuatorFault",
    "CallableDisturbance",
    "Disturbance",
    "Noise",
    "PaperDisturbance",
    "Sinusoid",
    "Step",
    "Sum",
    "Zero",
    "fault_tables",
]

Array = NDArray[np.float64]

#: Samples per independently seeded block of :class:`Noise`.
NOISE_BLOCK = 1024


class Disturbance(abc.ABC):
    """A joint disturbance torque ``t -> tau_d(t)``.

    Subclasses are frozen dataclasses in SI units; ``name`` is their registry key.
    """

    name: ClassVar[str]

    @abc.abstractmethod
    def evaluate(self, t: ArrayLike, n_joints: int) -> Array:
        """The disturbance torques at the given times.

        Parameters
        ----------
        t : float or array_like, shape (T,)
            Times in s.
        n_joints : int
            n, the number of joints of the robot.

        Returns
        -------
        ndarray, shape (T, n_joints), or (n_joints,) for a scalar ``t``
            tau_d in N m.
        """

    @abc.abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """The parameters as plain numbers, with the registry name under ``'type'``."""


@final
@dataclasses.dataclass(frozen=True)
class PaperDisturbance(Disturbance):
    """The paper's ``tau_d = a [2 sin(n_c t), cos(2 n_c t), -4 sin(n_c t)]``, mapped to joints.

    Joint j receives component ``components[j]`` (0, 1 or 2), or nothing for -1.

    Parameters
    ----------
    amplitude : float, optional
        a, in N m. Table 1: 0.01.
    frequency : float, optional
        n_c, in rad/s. Table 1: 0.02.
    components : tuple of int, optional
        The component for each joint; its length must equal ``n_joints``. Design notes section 5.2:
        the first two, (0, 1).

    Raises
    ------
    ValueError
        For a non-finite number or a component outside -1..2 (naming the field); from
        ``evaluate`` naming 'components' when its length differs from ``n_joints``.

    References
    ----------
    Zhang et al. (2015), Table 1; design notes (``docs/design.md``), section 5.2.
    """

    amplitude: float = 0.01
    frequency: float = 0.02
    components: tuple[int, ...] = (0, 1)
    name: ClassVar[str] = "paper"

    def __post_init__(self) -> None:
        set_field(self, "amplitude", _finite("amplitude", self.amplitude))
        set_field(self, "frequency", _finite("frequency", self.frequency))
        set_field(self, "components", _components(self.components))

    @classmethod
    def visible(cls, components: Sequence[int] = (0, 1)) -> PaperDisturbance:
        """The spec's "visible disturbance" (not in the paper): a = 5 N m, n_c = 2 rad/s.

        Parameters
        ----------
        components : sequence of int, optional
            As for the constructor.

        Returns
        -------
        PaperDisturbance

        References
        ----------
        Design notes (``docs/design.md``), section 5.2 (decision).
        """
        return cls(amplitude=5.0, frequency=2.0, components=tuple(components))

    def evaluate(self, t: ArrayLike, n_joints: int) -> Array:
        ts, scalar = times(t)
        n = _n_joints(n_joints)
        if len(self.components) != n:
            raise ValueError(
                f"components: has {len(self.components)} entries but the robot has {n} joints"
            )
        wt = self.frequency * ts
        basis = self.amplitude * np.stack(
            [2.0 * np.sin(wt), np.cos(2.0 * wt), -4.0 * np.sin(wt), np.zeros_like(wt)], axis=-1
        )
        return result(basis[:, list(self.components)], scalar)  # -1 picks the zero column

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'paper', 'amplitude', 'frequency', 'components': [...]}``."""
        return plain(self)


@final
@dataclasses.dataclass(frozen=True)
class Step(Disturbance):
    """A torque step on one joint: ``magnitude`` from ``time`` (inclusive) on, zero before.

    Parameters
    ----------
    joint : int
        Joint index, 0-based.
    time : float
        Onset in s.
    magnitude : float
        Step height in N m.

    Raises
    ------
    ValueError
        For a negative joint or a non-finite number (naming the field); from ``evaluate``
        naming 'joint' when the joint is out of range.
    """

    joint: int
    time: float
    magnitude: float
    name: ClassVar[str] = "step"

    def __post_init__(self) -> None:
        set_field(self, "joint", _index("joint", self.joint))
        set_field(self, "time", _finite("time", self.time))
        set_field(self, "magnitude", _finite("magnitude", self.magnitude))

    def evaluate(self, t: ArrayLike, n_joints: int) -> Array:
        return _one_joint(
            t, n_joints, self.joint, lambda ts: np.where(ts >= self.time, self.magnitude, 0.0)
        )

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'step', 'joint', 'time', 'magnitude'}``."""
        return plain(self)


@final
@dataclasses.dataclass(frozen=True)
class Sinusoid(Disturbance):
    """A sinusoidal torque on one joint: ``amplitude sin(frequency t + phase)``.

    Parameters
    ----------
    joint : int
        Joint index, 0-based.
    amplitude : float
        In N m.
    frequency : float
        In rad/s.
    phase : float, optional
        In rad.

    Raises
    ------
    ValueError
        For a negative joint or a non-finite number (naming the field); from ``evaluate``
        naming 'joint' when the joint is out of range.
    """

    joint: int
    amplitude: float
    frequency: float
    phase: float = 0.0
    name: ClassVar[str] = "sinusoid"

    def __post_init__(self) -> None:
        set_field(self, "joint", _index("joint", self.joint))
        for field in ("amplitude", "frequency", "phase"):
            set_field(self, field, _finite(field, getattr(self, field)))

    def evaluate(self, t: ArrayLike, n_joints: int) -> Array:
        return _one_joint(
            t,
            n_joints,
            self.joint,
            lambda ts: self.amplitude * np.sin(self.frequency * ts + self.phase),
        )

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'sinusoid', 'joint', 'amplitude', 'frequency', 'phase'}``."""
        return plain(self)


@final
@dataclasses.dataclass(frozen=True)
class Noise(Disturbance):
    """Zero-order-held Gaussian torque noise, seeded and independent of the query times.

    Sample k of joint j holds on ``[k T_s, (k+1) T_s)`` for k >= 0 (zero before t = 0). It is
    drawn from ``Generator(PCG64(SeedSequence(seed, spawn_key=(j, k // NOISE_BLOCK))))``, so a
    value depends only on (seed, j, k): any grid of query times sees the same samples, and a
    joint's noise does not change with the number of joints.

    Parameters
    ----------
    std : float or tuple of float
        Standard deviation in N m, for every joint or one per joint (length ``n_joints``).
    sample_time : float, optional
        T_s > 0, the hold time in s.
    seed : int, optional
        Non-negative seed.

    Raises
    ------
    ValueError
        For a negative or non-finite std, a non-positive sample time or a negative seed
        (naming the field); from ``evaluate`` naming 'std' when a per-joint std has the
        wrong length.
    """

    std: float | tuple[float, ...]
    sample_time: float = 0.01
    seed: int = 0
    name: ClassVar[str] = "noise"

    def __post_init__(self) -> None:
        set_field(self, "std", _std(self.std))
        set_field(self, "sample_time", positive("sample_time", self.sample_time, refuse_nan=True))
        set_field(self, "seed", _index("seed", self.seed))

    def evaluate(self, t: ArrayLike, n_joints: int) -> Array:
        ts, scalar = times(t)
        std = self._stds(_n_joints(n_joints))
        k = np.floor(ts / self.sample_time + 1e-12).astype(np.int64)
        out = np.zeros((ts.size, std.size))
        held = k >= 0
        for j, s in enumerate(std):
            out[held, j] = s * self._samples(j, k[held])
        return result(out, scalar)

    def _stds(self, n: int) -> Array:
        if isinstance(self.std, float):
            return np.full(n, self.std)
        if len(self.std) != n:
            raise ValueError(f"std: has {len(self.std)} entries but the robot has {n} joints")
        return np.array(self.std)

    def _samples(self, joint: int, k: NDArray[np.int64]) -> Array:
        """Standard normal samples number ``k`` (>= 0) of one joint's stream."""
        blocks, inverse = np.unique(k // NOISE_BLOCK, return_inverse=True)
        table = np.array([self._block(joint, int(b)) for b in blocks]).reshape(-1, NOISE_BLOCK)
        samples: Array = table[inverse.reshape(-1), k % NOISE_BLOCK]
        return samples

    def _block(self, joint: int, block: int) -> Array:
        seq = np.random.SeedSequence(self.seed, spawn_key=(joint, block))
        return np.random.Generator(np.random.PCG64(seq)).standard_normal(NOISE_BLOCK)

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'noise', 'std', 'sample_time', 'seed'}``."""
        return plain(self)


@final
@dataclasses.dataclass(frozen=True)
class CallableDisturbance(Disturbance):
    """A user function ``fn(t) -> tau_d`` of shape (n_joints,), called once per time.

    Parameters
    ----------
    fn : callable ``(float) -> array_like, shape (n_joints,)``
        The torques in N m.

    Raises
    ------
    ValueError
        For a non-callable ``fn`` (naming 'fn'); from ``evaluate`` naming 'disturbance' when
        ``fn`` returns the wrong shape or a non-finite value.
    """

    fn: Callable[[float], ArrayLike]
    name: ClassVar[str] = "callable"

    def __post_init__(self) -> None:
        if not callable(self.fn):
            raise ValueError(f"fn: expected a callable, got {shown(self.fn)}")

    def evaluate(self, t: ArrayLike, n_joints: int) -> Array:
        ts, scalar = times(t)
        n = _n_joints(n_joints)
        out = np.zeros((ts.size, n))
        for i, ti in enumerate(ts):
            out[i] = called("disturbance", self.fn, float(ti), (n,))
        return result(out, scalar)

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'callable', 'fn': qualified name}``."""
        return {"type": self.name, "fn": getattr(self.fn, "__qualname__", repr(self.fn))}


@final
@dataclasses.dataclass(frozen=True)
class Sum(Disturbance):
    """The sum of several disturbances (zero for none).

    Parameters
    ----------
    terms : tuple of Disturbance

    Raises
    ------
    ValueError
        Naming 'terms' when an entry is not a :class:`Disturbance`.
    """

    terms: tuple[Disturbance, ...]
    name: ClassVar[str] = "sum"

    def __post_init__(self) -> None:
        terms = tuple(self.terms)
        for i, term in enumerate(terms):
            if not isinstance(term, Disturbance):
                raise ValueError(f"terms[{i}]: expected a Disturbance, got {shown(term)}")
        set_field(self, "terms", terms)

    def evaluate(self, t: ArrayLike, n_joints: int) -> Array:
        ts, scalar = times(t)
        out = np.zeros((ts.size, _n_joints(n_joints)))
        for term in self.terms:
            out += term.evaluate(ts, n_joints)
        return result(out, scalar)

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'sum', 'terms': [term.to_dict(), ...]}``."""
        return {"type": self.name, "terms": [term.to_dict() for term in self.terms]}


@final
@dataclasses.dataclass(frozen=True)
class Zero(Disturbance):
    """No disturbance: ``tau_d = 0``."""

    name: ClassVar[str] = "zero"

    def evaluate(self, t: ArrayLike, n_joints: int) -> Array:
        ts, scalar = times(t)
        return result(np.zeros((ts.size, _n_joints(n_joints))), scalar)

    def to_dict(self) -> dict[str, Any]:
        """``{'type': 'zero'}``."""
        return {"type": self.name}


#: Registry: CLI name -> disturbance class (``DISTURBANCES[d["type"]]``).
DISTURBANCES: dict[str, type[Disturbance]] = {
    cls.name: cls
    for cls in (PaperDisturbance, Step, Sinusoid, Noise, CallableDisturbance, Sum, Zero)
}


@final
@dataclasses.dataclass(frozen=True)
class ActuatorFault:
    """An actuator fault on one joint: it applies ``eta tau + b`` on ``[start, end)``.

    Parameters
    ----------
    joint : int
        Joint index, 0-based.
    start : float
        Onset in s (inclusive).
    effectiveness : float, optional
        eta in [0, 1]: 1 is healthy, 0 a dead actuator.
    bias : float, optional
        b, an added torque in N m.
    end : float, optional
        Recovery time in s (exclusive), greater than ``start``; never by default.

    Raises
    ------
    ValueError
        For a negative joint, an effectiveness outside [0, 1], ``end <= start`` or a
        non-finite start or bias; the message names the field.
    """

    joint: int
    start: float
    effectiveness: float = 1.0
    bias: float = 0.0
    end: float = math.inf

    def __post_init__(self) -> None:
        set_field(self, "joint", _index("joint", self.joint))
        for field in ("start", "effectiveness", "bias"):
            set_field(self, field, _finite(field, getattr(self, field)))
        if not 0.0 <= self.effectiveness <= 1.0:
            raise ValueError(f"effectiveness: must lie in [0, 1], got {self.effectiveness}")
        end = number("end", self.end, refuse_nan=True)
        if not end > self.start:
            raise ValueError(f"end: must be later than start = {self.start}, got {end}")
        set_field(self, "end", end)

    def active(self, t: ArrayLike) -> NDArray[np.bool_]:
        """Whether the fault acts at each time, shape of ``t``."""
        ts = np.asarray(t, dtype=np.float64)
        return (ts >= self.start) & (ts < self.end)

    def to_dict(self) -> dict[str, Any]:
        """``{'joint', 'start', 'effectiveness', 'bias', 'end'}`` (end may be ``inf``)."""
        return dataclasses.asdict(self)


def fault_tables(
    faults: Sequence[ActuatorFault], t: ArrayLike, n_joints: int
) -> tuple[Array, Array]:
    """Actuator effectiveness and bias per time and joint: applied torque ``eta tau + b``.

    Several faults on one joint combine: their effectivenesses multiply, their biases add.

    Parameters
    ----------
    faults : sequence of ActuatorFault
    t : float or array_like, shape (T,)
        Times in s.
    n_joints : int
        n, the number of joints.

    Returns
    -------
    eta : ndarray, shape (T, n_joints), or (n_joints,) for a scalar ``t``
        1 where no fault acts.
    bias : ndarray, same shape
        In N m; 0 where no fault acts.

    Raises
    ------
    ValueError
        Naming 'faults' for an entry that is not an ActuatorFault, 'joint' for a joint out of
        range.
    """
    ts, scalar = times(t)
    n = _n_joints(n_joints)
    eta, bias = np.ones((ts.size, n)), np.zeros((ts.size, n))
    for i, fault in enumerate(faults):
        if not isinstance(fault, ActuatorFault):
            raise ValueError(f"faults[{i}]: expected an ActuatorFault, got {shown(fault)}")
        _check_joint(fault.joint, n)
        on = fault.active(ts)
        eta[on, fault.joint] *= fault.effectiveness
        bias[on, fault.joint] += fault.bias
    return result(eta, scalar), result(bias, scalar)


def _one_joint(t: ArrayLike, n_joints: int, joint: int, torque: Callable[[Array], Any]) -> Array:
    """A table, zero but for ``torque(ts)`` on ``joint``, after checking that it exists."""
    ts, scalar = times(t)
    n = _n_joints(n_joints)
    _check_joint(joint, n)
    out = np.zeros((ts.size, n))
    out[:, joint] = torque(ts)
    return result(out, scalar)


def _finite(field: str, value: Any) -> float:
    return finite(field, value, refuse_nan=True)


def _check_joint(joint: int, n: int) -> None:
    if joint >= n:
        raise ValueError(f"joint: index {joint} is out of range for a robot with {n} joints")


def _n_joints(n_joints: int) -> int:
    n = _index("n_joints", n_joints)
    if n < 1:
        raise ValueError(f"n_joints: must be at least 1, got {n}")
    return n


def _index(field: str, value: Any) -> int:
    """A non-negative integer of any type (booleans and floats are refused)."""
    return integer(field, value, minimum=0)


def _components(value: Any) -> tuple[int, ...]:
    try:
        comps = tuple(value)
    except TypeError:
        raise ValueError(
            f"components: expected a sequence of integers, got {shown(value)}"
        ) from None
    for i, c in enumerate(comps):
        try:
            ok = -1 <= integer(f"components[{i}]", c) <= 2
        except ValueError:
            ok = False
        if not ok:
            raise ValueError(f"components[{i}]: expected -1, 0, 1 or 2, got {shown(c)}")
    return tuple(int(c) for c in comps)


def _std(value: Any) -> float | tuple[float, ...]:
    if np.ndim(value) == 0:
        stds: tuple[float, ...] = (_finite("std", value),)
    else:
        stds = tuple(_finite(f"std[{i}]", v) for i, v in enumerate(value))
    if any(s < 0 for s in stds):
        raise ValueError(f"std: must be non-negative, got {shown(value)}")
    return stds[0] if np.ndim(value) == 0 else stds
