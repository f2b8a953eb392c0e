"""The empirical L2 gain on linear systems whose H-infinity norm is known in closed form.

The systems are simulated exactly (``scipy.signal.lsim``, a state-space model, the input
linear between samples); the disturbances are the project's own classes. A causal linear
system started at rest never exceeds its H-infinity norm over a finite horizon, and a
sinusoid near the resonance comes within a few per cent of it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest
from scipy import signal

from spacerobot.analysis.l2_gain import EmpiricalGain, empirical_l2_gain, l2_norm
from spacerobot.disturbances import Disturbance, Noise, Sinusoid, Step, Sum

T = np.linspace(0.0, 100.0, 2001)


def _second_order(wn: float, zeta: float) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of wn^2 / (s^2 + 2 zeta wn s + wn^2)."""
    A = np.array([[0.0, 1.0], [-(wn**2), -2.0 * zeta * wn]])
    return A, np.array([[0.0], [wn**2]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))


def _peak(zeta: float) -> float:
    """The H-infinity norm of the second-order lag (closed form, zeta < 1 / sqrt 2)."""
    return 1.0 / (2.0 * zeta * math.sqrt(1.0 - zeta**2))


def _diagonal(*blocks: tuple[np.ndarray, ...]) -> signal.StateSpace:
    from scipy.linalg import block_diag

    return signal.StateSpace(*(block_diag(*m) for m in zip(*blocks, strict=True)))


def _simulator(sys: signal.StateSpace, x0: np.ndarray | None = None):  # type: ignore[no-untyped-def]
    m = sys.B.shape[1]

    def simulate(ds: Sequence[Disturbance | None]) -> list[tuple[np.ndarray, ...]]:
        out = []
        for d in ds:
            w = np.zeros((T.size, m)) if d is None else d.evaluate(T, m)
            _, y, _ = signal.lsim(sys, w, T, X0=x0)
            out.append((T, np.reshape(y, (T.size, -1)), w))
        return out

    return simulate


def _sweep(joints: int, freqs: np.ndarray, amplitude: float = 1.0) -> list[Disturbance]:
    return [Sinusoid(j, amplitude, float(f)) for j in range(joints) for f in freqs]


def _hinf_by_sweep(sys: signal.StateSpace) -> float:
    """An independent H-infinity norm: sigma_max of the frequency response, dense sweep."""
    w = np.linspace(0.01, 10.0, 20000)
    n = sys.A.shape[0]
    M = 1j * w[:, None, None] * np.eye(n) - sys.A
    G = sys.C @ np.linalg.solve(M, np.broadcast_to(sys.B, (w.size, *sys.B.shape))) + sys.D
    return float(np.linalg.svd(G, compute_uv=False)[:, 0].max())


def test_second_order_lag_within_five_percent() -> None:
    sys = signal.StateSpace(*_second_order(2.0, 0.2))
    known = _peak(0.2)
    assert _hinf_by_sweep(sys) == pytest.approx(known, rel=1e-4)
    freqs = np.geomspace(0.01, 10.0, 90)
    res = empirical_l2_gain(_simulator(sys), _sweep(1, freqs), incremental=False)
    assert abs(res.gain - known) <= 0.05 * known
    assert res.gain <= known * (1 + 1e-3)  # causality: no finite horizon beats the norm
    # the worst sinusoid is the one nearest the resonant frequency wn sqrt(1 - 2 zeta^2)
    resonance = 2.0 * math.sqrt(1 - 2 * 0.2**2)
    best = freqs[np.argmin(np.abs(np.log(freqs / resonance)))]
    assert res.worst == int(np.argmin(np.abs(freqs - best)))


def test_two_inputs_the_worse_channel_is_found() -> None:
    """diag(G1, G2): the norm is the larger peak, attained on the second input."""
    sys = _diagonal(_second_order(1.0, 0.5), _second_order(3.0, 0.15))
    known = max(_peak(0.5), _peak(0.15))
    assert _hinf_by_sweep(sys) == pytest.approx(known, rel=1e-3)
    freqs = np.geomspace(0.01, 10.0, 90)
    ds = _sweep(2, freqs)
    labels = [f"joint {d.joint} at {d.frequency:.3g} rad/s" for d in ds]  # type: ignore[attr-defined]
    res = empirical_l2_gain(_simulator(sys), ds, labels=labels, incremental=False)
    assert abs(res.gain - known) <= 0.05 * known
    assert res.worst_label.startswith("joint 1")
    assert res.to_dict()["worst"] == res.worst_label


def test_incremental_removes_the_free_response() -> None:
    """Started away from rest, the output moves without any w; subtracting the zero
    disturbance's response recovers the gain from rest."""
    sys = signal.StateSpace(*_second_order(2.0, 0.2))
    ds = _sweep(1, np.geomspace(0.3, 5.0, 40), amplitude=0.1)
    rest = empirical_l2_gain(_simulator(sys), ds, incremental=False)
    x0 = np.array([5.0, -3.0])
    moved = empirical_l2_gain(_simulator(sys, x0), ds, incremental=False)
    inc = empirical_l2_gain(_simulator(sys, x0), ds, incremental=True)
    assert inc.gain == pytest.approx(rest.gain, rel=1e-9)
    assert inc.worst == rest.worst
    assert moved.gain > 1.05 * rest.gain  # without the subtraction the free motion counts


def test_equal_energy_and_mixed_sets() -> None:
    """Steps, noise and sums are disturbances too; the energy spread is reported."""
    sys = signal.StateSpace(*_second_order(2.0, 0.2))
    ds: list[Disturbance] = [
        Step(0, 0.0, 0.1),
        Noise(0.1, sample_time=0.5, seed=3),
        Sum((Sinusoid(0, 0.1, 1.9), Sinusoid(0, 0.1, 0.5))),
    ]
    res = empirical_l2_gain(_simulator(sys), ds, incremental=False)
    assert isinstance(res, EmpiricalGain) and len(res.samples) == 3
    assert all(math.isfinite(s.ratio) and s.ratio > 0 for s in res.samples)
    assert res.gain == max(s.ratio for s in res.samples) and res.gain <= _peak(0.2)
    assert res.samples[0].w_norm == pytest.approx(1.0, rel=1e-6)  # 0.1 N m for 100 s
    spread = max(s.w_norm for s in res.samples) / min(s.w_norm for s in res.samples)
    assert res.energy_spread() == pytest.approx(spread)


def test_norm_and_bad_input() -> None:
    t = np.linspace(0.0, 2.0 * math.pi, 100001)
    assert l2_norm(t, np.sin(t)) == pytest.approx(math.sqrt(math.pi), rel=1e-8)
    assert l2_norm(t, np.stack([np.sin(t), np.cos(t)], 1)) == pytest.approx(
        math.sqrt(2 * math.pi), rel=1e-8
    )
    sim = _simulator(signal.StateSpace(*_second_order(2.0, 0.2)))
    with pytest.raises(ValueError, match="disturbances"):
        empirical_l2_gain(sim, [])
    with pytest.raises(ValueError, match="labels"):
        empirical_l2_gain(sim, [Sinusoid(0, 1.0, 1.0)], labels=["a", "b"])
    with pytest.raises(ValueError, match="simulate"):
        empirical_l2_gain(lambda ds: [], [Sinusoid(0, 1.0, 1.0)])
    zero = empirical_l2_gain(sim, [Sinusoid(0, 0.0, 1.0)], incremental=False)
    assert math.isnan(zero.gain) and zero.worst == -1 and zero.worst_label == ""
