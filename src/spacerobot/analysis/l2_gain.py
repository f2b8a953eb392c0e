"""The empirical L2 gain of a closed loop: the worst ratio ||z||_2 / ||w||_2 over disturbances.

The L2 gain of a system from a disturbance w to an output z is ``sup_w ||z||_2 / ||w||_2``
over every w of finite energy (for a stable linear system, its H-infinity norm). A simulation
can only try a finite set of disturbances, so :func:`empirical_l2_gain` returns the largest
ratio over the set it is given, and the disturbance that attains it: a lower bound of the
true gain over the simulated horizon, which is as tight as the set is rich.

For a nonlinear closed loop with an initial error (a tracking law started off the path), the
output moves without any disturbance too. With ``incremental=True`` the routine also simulates
the zero disturbance and measures each response's departure from that one,
``z_w(t) - z_0(t)``: the part of the output the disturbance causes, which is what a gain
from w to z means there. For a linear system started at rest both readings agree.

Glossary
--------
w      : the disturbance, sampled at the response's times, shape (T, m).
z      : the output, shape (T, p).
||x||_2: ``sqrt(int ||x(t)||^2 dt)`` over the horizon, by the trapezoid rule on the samples.
ratio  : ``||z||_2 / ||w||_2`` of one disturbance.

References
----------
Zhou, Doyle & Glover (1996), Robust and Optimal Control, ch. 4 (the H-infinity norm as the
induced L2 norm); van der Schaft (2017), L2-Gain and Passivity Techniques in Nonlinear
Control, ch. 3.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot._errors import shown

__all__ = ["EmpiricalGain", "GainSample", "Response", "empirical_l2_gain", "l2_norm"]

Array = NDArray[np.float64]
D = TypeVar("D")
#: One simulated response: sample times (T,), output z (T, p) and disturbance w (T, m).
Response = tuple[ArrayLike, ArrayLike, ArrayLike]


def _columns(name: str, x: ArrayLike, n: int) -> Array:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] != n:
        raise ValueError(f"{name}: expected shape ({n}, k), got {a.shape}")
    return a


def l2_norm(t: ArrayLike, x: ArrayLike) -> float:
    """``sqrt(int ||x(t)||^2 dt)`` by the trapezoid rule.

    Parameters
    ----------
    t : array_like, shape (T,)
        Increasing sample times (s).
    x : array_like, shape (T,) or (T, k)
        The signal.

    Returns
    -------
    float
    """
    ts = np.asarray(t, dtype=np.float64).ravel()
    xs = _columns("x", x, ts.size)
    return float(math.sqrt(max(float(np.trapezoid(np.sum(xs**2, axis=1), ts)), 0.0)))


@dataclasses.dataclass(frozen=True)
class GainSample:
    """One disturbance's ratio.

    Attributes
    ----------
    label : str
    ratio : float
        ``||z||_2 / ||w||_2`` (NaN when ||w||_2 is zero or a signal is not finite).
    z_norm, w_norm : float
        The two norms.
    """

    label: str
    ratio: float
    z_norm: float
    w_norm: float


@dataclasses.dataclass(frozen=True)
class EmpiricalGain:
    """The worst ratio over a set of disturbances, and every ratio of the set.

    Attributes
    ----------
    gain : float
        The largest finite ratio (NaN when none is finite).
    worst : int
        Index of the disturbance that attains it (-1 when none).
    samples : tuple of GainSample
        One per disturbance, in the input order.
    incremental : bool
        Whether the zero disturbance's response was subtracted.
    """

    gain: float
    worst: int
    samples: tuple[GainSample, ...]
    incremental: bool

    @property
    def worst_label(self) -> str:
        """The label of the disturbance that attains the gain ("" when none)."""
        return self.samples[self.worst].label if self.worst >= 0 else ""

    def energy_spread(self) -> float:
        """max / min of ||w||_2 over the set (1 for disturbances of exactly equal energy)."""
        w = [s.w_norm for s in self.samples if s.w_norm > 0 and math.isfinite(s.w_norm)]
        return max(w) / min(w) if w else math.nan

    def to_dict(self) -> dict[str, Any]:
        """``gain``, ``worst`` (label), ``incremental``, ``energy_spread`` and ``ratios``
        (label -> ratio)."""
        return {
            "gain": self.gain,
            "worst": self.worst_label,
            "incremental": self.incremental,
            "energy_spread": self.energy_spread(),
            "ratios": {s.label: s.ratio for s in self.samples},
        }


def _sample(label: str, r: Response, z0: Array | None) -> GainSample:
    t = np.asarray(r[0], dtype=np.float64).ravel()
    z = _columns("z", r[1], t.size)
    w = _columns("w", r[2], t.size)
    if z0 is not None:
        if z0.shape != z.shape:
            raise ValueError(
                f"z: the response to {shown(label)} has shape {z.shape}, the zero disturbance's "
                f"{z0.shape}; incremental gains need the same time grid"
            )
        z = z - z0
    zn, wn = l2_norm(t, z), l2_norm(t, w)
    ok = wn > 0 and math.isfinite(zn) and math.isfinite(wn)
    return GainSample(label, zn / wn if ok else math.nan, zn, wn)


def empirical_l2_gain(
    simulate: Callable[[Sequence[D | None]], Sequence[Response]],
    disturbances: Sequence[D],
    *,
    labels: Sequence[str] | None = None,
    incremental: bool = True,
) -> EmpiricalGain:
    """The worst-case ratio ``||z||_2 / ||w||_2`` over a set of disturbances.

    Parameters
    ----------
    simulate : callable
        Takes a sequence of disturbances (``None`` meaning none at all) and returns one
        :data:`Response` ``(t, z, w)`` per entry, in order: the closed loop run with each. All
        entries are passed in one call, so it may batch them.
    disturbances : sequence
        The set, usually of equal energy ``||w||_2`` (see :meth:`EmpiricalGain.energy_spread`).
    labels : sequence of str, optional
        A name per disturbance (default: its index).
    incremental : bool
        Also simulate ``None`` and subtract its output from every response (module docstring).

    Returns
    -------
    EmpiricalGain

    Raises
    ------
    ValueError
        For an empty set, a label count that differs from the set's, a ``simulate`` that
        returns another number of responses, or mismatched shapes.
    """
    items = list(disturbances)
    if not items:
        raise ValueError("disturbances: the set is empty; give at least one disturbance")
    names = [str(i) for i in range(len(items))] if labels is None else [str(x) for x in labels]
    if len(names) != len(items):
        raise ValueError(f"labels: expected {len(items)} (one per disturbance), got {len(names)}")
    asked: list[D | None] = [None, *items] if incremental else list(items)
    responses = list(simulate(asked))
    if len(responses) != len(asked):
        raise ValueError(f"simulate: returned {len(responses)} responses for {len(asked)} inputs")
    z0 = None
    if incremental:
        r0 = responses.pop(0)
        z0 = _columns("z", r0[1], np.asarray(r0[0]).size)
    samples = tuple(_sample(n, r, z0) for n, r in zip(names, responses, strict=True))
    finite = [(s.ratio, i) for i, s in enumerate(samples) if math.isfinite(s.ratio)]
    gain, worst = max(finite) if finite else (math.nan, -1)
    return EmpiricalGain(float(gain), int(worst), samples, incremental)
