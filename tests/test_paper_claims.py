"""The paper's qualitative claims as banded regression tests (spec section 6).

The paper reports no numbers. The reference values are the spec's throw-away prototype's
(option A, default input map, matched IC, default p_true, RK4 at dt = 1e-3); each test names
the claim, the prototype number and the band, and its docstring records the value this
implementation gives (x86-64). Every scenario runs once per module (fixtures below).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from spacerobot import SimulationResult, simulate, simulate_batch
from spacerobot.analysis.metrics import first_crossing, tracking_metrics
from spacerobot.disturbances import PaperDisturbance
from spacerobot.scenarios import PAPER_CASES, paper_scenario

MM = 1e-3
K1_CASES = ("C2", "C5", "C1", "C3")  # k1 = 1, 3, 10, 15 (k2 = 5)


def norm_z1(r: SimulationResult) -> np.ndarray:
    """|z1| per sample, m."""
    return np.linalg.norm(r.z1, axis=1)


def window_rms(r: SimulationResult, a: float, b: float) -> float:
    """rms |z1| over [a, b] s (trapezoid, as the metric ``rms_z1_5_10``)."""
    return tracking_metrics(r.t, r.z1, r.tau, window=(a, b))["rms_z1_5_10"]


def ac_rms(r: SimulationResult, a: float, b: float) -> float:
    """rms of z1 minus its mean over [a, b] s: the size of the ringing, m."""
    z = r.z1[(r.t >= a) & (r.t <= b)]
    return float(np.sqrt(np.mean(np.sum((z - z.mean(axis=0)) ** 2, axis=1))))


def peak_frequency(r: SimulationResult, a: float, b: float, f_min: float = 0.5) -> float:
    """Frequency (Hz) of the largest Hann-windowed spectral peak of z1 above f_min."""
    z = r.z1[(r.t >= a) & (r.t <= b)]
    z = (z - z.mean(axis=0)) * np.hanning(len(z))[:, None]
    n = 16 * len(z)  # zero padding: a finer grid to locate the peak
    f = np.fft.rfftfreq(n, r.t[1] - r.t[0])
    power = np.sum(np.abs(np.fft.rfft(z, n=n, axis=0)) ** 2, axis=1)
    power[f < f_min] = 0.0
    return float(f[np.argmax(power)])


@pytest.fixture(scope="module")
def paper() -> dict[str, SimulationResult]:
    """Cases C1 to C6 as specified (20 s, matched IC), by case name."""
    runs = simulate_batch(paper_scenario(c) for c in PAPER_CASES)
    return {r.scenario.name: r for r in runs}


@pytest.fixture(scope="module")
def short() -> dict[str, SimulationResult]:
    """10-s runs: the prototype's k1 table (C2, C5, C1, C3), the rest IC with k2 = 5 and 50
    and without networks, and C1 with the visible disturbance."""
    scenarios = {f"{c}_10s": paper_scenario(c, t_final=10.0) for c in K1_CASES}
    scenarios |= {
        "C1_rest": paper_scenario("C1", initial_condition="rest", t_final=10.0),
        "C4_rest": paper_scenario("C4", initial_condition="rest", t_final=10.0),
        "C1_rest_no_cnn": paper_scenario(
            "C1", initial_condition="rest", networks=False, t_final=10.0
        ),
        "C1_visible": dataclasses.replace(
            paper_scenario("C1", t_final=10.0), disturbance=PaperDisturbance.visible()
        ),
    }
    runs = simulate_batch(scenarios.values())
    return dict(zip(scenarios, runs, strict=True))


def test_all_runs_succeed(paper, short):
    """Every scenario of this module runs to t_final with status 'success'."""
    for name, r in (paper | short).items():
        assert r.ok, (name, r.message)


def test_c1_tracks_within_3mm(paper):
    """Claim 1 (Figs 1-2): the EE converges from the 0.119 m offset onto the circle with a
    steady error of a few mm. rms |z1| on [5, 10] s < 3 mm, and within 1.4 mm +- 25 % of the
    prototype (measured 1.414 mm); max |z1| after 5 s < 5 mm (measured 3.07 mm). The
    overshoot (worst |z1| once it first fell to 10 % of |z1(0)|) stays under half the initial
    error (measured 36.9 mm, 0.31 |z1(0)|, at t = 0.23 s)."""
    m = paper["C1"].metrics
    e0 = norm_z1(paper["C1"])[0]
    assert e0 == pytest.approx(0.119, abs=5e-4)
    assert m["rms_z1_5_10"] < 3 * MM
    assert m["rms_z1_5_10"] == pytest.approx(1.4 * MM, rel=0.25)
    assert m["max_abs_z1_after_5"] < 5 * MM
    assert m["overshoot"] < 0.5 * e0


def test_c1_weights_bounded(paper):
    """Claim 2 (Figs 4, 12): ||W1_hat||_F and ||W2_hat||_F rise in the transient, then stay
    nearly constant and never diverge. For all six cases: finite and < 5. For C1 and C6 the
    maxima lie in the prototype's ranges 0.05-0.3 and 0.04-1.1 (measured C1: 0.115, 0.283),
    and over the last 5 s each norm varies by less than 25 % of its value there (measured
    C1: 6.7 % and 16.8 %)."""
    for name, r in paper.items():
        for key in ("max_W1_fro", "max_W2_fro"):
            assert np.isfinite(r.metrics[key]) and r.metrics[key] < 5.0, (name, key)
    for name in ("C1", "C6"):
        r = paper[name]
        assert 0.05 <= r.metrics["max_W1_fro"] <= 0.3, name
        assert 0.04 <= r.metrics["max_W2_fro"] <= 1.1, name
        last = r.t >= 15.0
        for key in ("W1_fro", "W2_fro"):
            w = r.data[key][last]
            assert np.ptp(w) < 0.25 * w.max(), (name, key)


def test_settling_time_decreases_with_k1(paper):
    """Claim 3 (Figs 5-8): a larger k1 converges faster. On the 20-s runs, settling_time_5mm
    is strictly decreasing over k1 = 1, 3, 10, 15 (C2, C5, C1, C3). Measured: 17.63, 17.57,
    0.937, 0.524 s. For k1 = 1 and 3 the 20-s value is set by an excursion above 5 mm late in
    the second lap (max |z1| after 10 s: 6.7 and 5.8 mm), so their order there is a narrow
    0.3 %; the 10-s protocol of the prototype is tested separately below."""
    t = [paper[c].metrics["settling_time_5mm"] for c in K1_CASES]
    assert all(v is not None for v in t)
    assert all(a > b for a, b in itertools.pairwise(t)), t


def test_k1_table_matches_prototype(short):
    """Claim 3, the prototype's table (10-s runs): t_settle(5 mm), IAE and rms |z1| on
    [5, 10] s are each strictly decreasing in k1 and each within 10 % of the prototype.

    | k1 | t_settle prototype / measured | IAE            | rms (mm)      |
    |  1 | 5.46 / 5.469 s                | 0.126 / 0.1258 | 2.9 / 2.907   |
    |  3 | 4.72 / 4.721 s                | 0.070 / 0.0695 | 1.8 / 1.837   |
    | 10 | 0.93 / 0.937 s                | 0.028 / 0.0282 | 1.4 / 1.414   |
    | 15 | 0.52 / 0.524 s                | 0.021 / 0.0212 | 1.3 / 1.271   |
    """
    prototype = {
        "settling_time_5mm": (5.46, 4.72, 0.93, 0.52),
        "iae_z1": (0.126, 0.070, 0.028, 0.021),
        "rms_z1_5_10": (2.9 * MM, 1.8 * MM, 1.4 * MM, 1.3 * MM),
    }
    for key, ref in prototype.items():
        got = [short[f"{c}_10s"].metrics[key] for c in K1_CASES]
        assert all(a > b for a, b in itertools.pairwise(got)), (key, got)
        np.testing.assert_allclose(got, ref, rtol=0.10, err_msg=key)


def test_k1_1_rings_at_about_1p6_hz(paper):
    """Claim 3: with k1 = 1, z1 rings lightly damped at about 1.6 Hz (the adaptive loop),
    decaying over several seconds; larger k1 damps it. Peak of the z1 spectrum on
    [0.5, 6.5] s within 1.6 Hz +- 25 % (measured 1.41 Hz); the ringing's rms on [10, 20] s is
    under a quarter of that on [0.5, 6.5] s (measured 2.5 vs 21 mm); with k1 = 10 it is under
    a quarter of k1 = 1's on [1, 7] s (measured 1.4 vs 12.6 mm)."""
    c2, c1 = paper["C2"], paper["C1"]
    assert peak_frequency(c2, 0.5, 6.5) == pytest.approx(1.6, rel=0.25)
    assert ac_rms(c2, 10.0, 20.0) < 0.25 * ac_rms(c2, 0.5, 6.5)
    assert ac_rms(c1, 1.0, 7.0) < 0.25 * ac_rms(c2, 1.0, 7.0)


def test_k2_does_not_change_rate_from_matched_start(paper):
    """Claim 4 (Fig 7): from the matched start, k2 = 50 (C4) converges at the rate of
    k2 = 5 (C1): the time to 10 % of |z1(0)| and the time to 1/e agree within 20 % and match
    the prototype's 0.11 s and 0.07 s within 20 %. Measured: 0.1085 / 0.1100 s (10 %) and
    0.0692 / 0.0697 s (1/e)."""
    for level, ref in ((0.1, 0.11), (1 / np.e, 0.07)):
        t1, t4 = (
            first_crossing(r.t, norm_z1(r), level * norm_z1(r)[0])
            for r in (paper["C1"], paper["C4"])
        )
        assert t4 == pytest.approx(t1, rel=0.2)
        assert t1 == pytest.approx(ref, rel=0.2) and t4 == pytest.approx(ref, rel=0.2)
    m1, m4 = paper["C1"].metrics, paper["C4"].metrics
    assert m4["convergence_time_10pct"] == pytest.approx(m1["convergence_time_10pct"], rel=0.2)


def test_k2_improves_attenuation(paper):
    """Claim 4: k2 improves the attenuation level: gamma*_LS(C4, k2 = 50) < gamma*_LS(C1,
    k2 = 5), by at least a factor 2 (prototype 0.11 vs 0.33, ratio 0.33; measured 0.0765 vs
    0.247, ratio 0.31)."""
    g1, g4 = paper["C1"].metrics["gamma_star_ls"], paper["C4"].metrics["gamma_star_ls"]
    assert 0 < g4 < g1
    assert g4 < 0.5 * g1


def test_k2_speeds_up_from_rest(short, paper):
    """Spec 5.3: from rest the claim of no k2 effect does not hold; k2 = 50 converges
    markedly faster: time to 10 % of |z1(0)| for C4 < 0.5 x C1 (prototype 0.12 vs 0.49 s;
    measured 0.119 vs 0.836 s, ratio 0.14). The initial torques match the prototype within
    10 %: 41 N m (k2 = 5) and 172 N m (k2 = 50) from rest, 12 N m matched (measured 41.2,
    172.2, 12.2 N m)."""
    t1 = short["C1_rest"].metrics["convergence_time_10pct"]
    t4 = short["C4_rest"].metrics["convergence_time_10pct"]
    assert t4 < 0.5 * t1
    assert t4 == pytest.approx(0.12, rel=0.2)
    assert short["C1_rest"].metrics["max_abs_tau"] == pytest.approx(41.0, rel=0.1)
    assert short["C4_rest"].metrics["max_abs_tau"] == pytest.approx(172.0, rel=0.1)
    assert paper["C1"].metrics["max_abs_tau"] == pytest.approx(12.0, rel=0.1)


def test_no_cnn_error_larger(short):
    """Claim 1: without the CNN (W_hat = 0, rest IC) the steady error is about 5x larger:
    rms |z1| on [5, 10] s within 9.6 mm +- 25 % (measured 8.98 mm) and at least 4x the CNN's
    from the same start (measured 1.685 mm, ratio 5.3)."""
    e_off = short["C1_rest_no_cnn"].metrics["rms_z1_5_10"]
    e_on = short["C1_rest"].metrics["rms_z1_5_10"]
    assert e_off == pytest.approx(9.6 * MM, rel=0.25)
    assert e_off > 4.0 * e_on


def test_disturbance_negligible_at_paper_amplitude(paper):
    """Claim 5 / spec 5.2: with a = 0.01 the disturbance is negligible: C1 and C6 (tau_d off)
    agree to 3 significant digits in rms |z1| on [5, 10] s: relative difference < 1e-3
    (measured 4.3e-4: 1.4143 vs 1.4149 mm)."""
    a = paper["C1"].metrics["rms_z1_5_10"]
    b = paper["C6"].metrics["rms_z1_5_10"]
    assert abs(a - b) < 1e-3 * a


def test_visible_disturbance_shows(paper, short):
    """Spec 5.2 (decision): the visible disturbance (a = 5, n_c = 2 rad/s) raises the steady
    error from about 2 mm to about 9 mm: rms |z1| on [5, 10] s within 9 mm +- 25 % (measured
    8.74 mm) and over 4x C1's (measured 6.2x)."""
    e = short["C1_visible"].metrics["rms_z1_5_10"]
    assert e == pytest.approx(9.0 * MM, rel=0.25)
    assert e > 4.0 * paper["C1"].metrics["rms_z1_5_10"]


def test_no_disturbance_ideal_error_keeps_decreasing():
    """Claim 5: with p_true = p_nom and no disturbance, |z1| keeps decreasing, slowly
    (Barbalat). rms |z1| on [50, 60] s < 0.6 x that on [10, 20] s; prototype 0.54 vs 1.3 mm
    (ratio 0.42), measured 0.254 vs 0.619 mm (ratio 0.41). The absolute levels are about half
    the prototype's, so they are not banded; the decrease is not monotone window by window
    (measured [20, 30] s 0.449 mm, [30, 40] s 0.453 mm)."""
    r = simulate(paper_scenario("C6", uncertainty="ideal", t_final=60.0))
    assert r.ok
    assert window_rms(r, 50.0, 60.0) < 0.6 * window_rms(r, 10.0, 20.0)
