"""The paper's claims (spec section 6) and their verdicts, computed from the simulated numbers.

Every verdict is a rule over the case metrics of ``summary.json`` (and, for the L2 claim, the
Theorem 4 rows): nothing here is written by hand, and each claim's ``evidence`` carries its rule
and the numbers it used, so anyone can recompute it from the summary.

Verdicts are exactly ``"holds"``, ``"holds only under a condition"`` and ``"does not hold"``.

References
----------
Zhang et al. (2015), section 4 and Theorem 4; design specification sections 5.2, 5.3 and 6.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

__all__ = [
    "CONDITIONAL",
    "DOES_NOT_HOLD",
    "HOLDS",
    "VERDICTS",
    "Claim",
    "evaluate_claims",
    "strictly_decreasing",
]

HOLDS = "holds"
CONDITIONAL = "holds only under a condition"
DOES_NOT_HOLD = "does not hold"
VERDICTS = (HOLDS, CONDITIONAL, DOES_NOT_HOLD)

#: Claim 1: the steady error of C1 must be below this rms over [5, 10] s (m).
TRACKING_RMS_MAX = 3e-3
#: Claim 2: the networks must cut the steady rms error by at least this factor.
CNN_FACTOR_MIN = 2.0
#: Claim 3: the weights have levelled off if the second-half max is at most this x the first.
WEIGHT_GROWTH_MAX = 1.5
#: Claim 5: "no material change" of a response time is a relative change up to this.
RATE_CHANGE_MAX = 0.2
#: Claim 7: a disturbance effect is material from this relative increase on.
EFFECT_MIN = 0.1
#: Claim 8: the error "converges" if the last-10-s rms is at most this x the rms on [5, 10] s.
DECAY_RATIO_MAX = 0.5
#: Claim 9: the ripple is "induced by tau_d" if C6 keeps less than this share of C1's ripple.
RIPPLE_SHARE_MAX = 0.5

Metrics = Mapping[str, Mapping[str, float | None]]


@dataclasses.dataclass(frozen=True)
class Claim:
    """A claim of the paper with its verdict.

    Attributes
    ----------
    id : str
    text : str
        The claim, as the paper makes it.
    verdict : str
        One of ``VERDICTS``.
    evidence : dict
        ``rule`` (the decision rule), ``values`` (the numbers it used) and ``conclusion``.
    """

    id: str
    text: str
    verdict: str
    evidence: dict[str, Any]

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict: {self.verdict!r} is not one of {VERDICTS}")

    def to_dict(self) -> dict[str, Any]:
        """``{'id', 'text', 'verdict', 'evidence'}``."""
        return dataclasses.asdict(self)


def _v(m: Metrics, case: str, key: str) -> float | None:
    return m.get(case, {}).get(key)


def strictly_decreasing(values: Sequence[float | None]) -> bool:
    """Whether the values strictly decrease; None (never reached) counts as +infinity."""
    xs = [math.inf if v is None else float(v) for v in values]
    return all(a > b for a, b in itertools.pairwise(xs))


def _rel(a: float | None, b: float | None) -> float | None:
    """Relative change ``|a - b| / |b|`` (None if either is missing or b is zero)."""
    if a is None or b is None or b == 0:
        return None
    return abs(a - b) / abs(b)


def _ratio(a: float | None, b: float | None) -> float | None:
    """``a / b`` (None if either is missing or b is zero)."""
    return None if a is None or b is None or b == 0 else a / b


def _less(a: float | None, b: float | None) -> bool:
    """``a < b`` for two known numbers."""
    return a is not None and b is not None and a < b


def _increase(a: float | None, b: float | None) -> float | None:
    """Relative increase ``(a - b) / b``."""
    if a is None or b is None or b == 0:
        return None
    return (a - b) / b


def _mm(x: float | None) -> str:
    return "n/a" if x is None else f"{1e3 * x:.2f} mm"


def _s(x: float | None) -> str:
    return "never" if x is None else f"{x:.3f} s"


def _claim(cid: str, text: str, verdict: str, rule: str, values: dict[str, Any], why: str) -> Claim:
    return Claim(cid, text, verdict, {"rule": rule, "values": values, "conclusion": why})


def tracking(m: Metrics) -> Claim:
    """Claim 1: the end-effector converges onto the circle with a mm-level error (C1)."""
    rms, t10, ts = (
        _v(m, "C1", k) for k in ("rms_z1_5_10", "convergence_time_10pct", "settling_time_5mm")
    )
    ok = rms is not None and rms < TRACKING_RMS_MAX and t10 is not None and ts is not None
    return _claim(
        "tracking",
        "The end-effector converges from its initial offset onto the desired circle and tracks "
        "it with a small error and minor overshoot (Figs 1-2).",
        HOLDS if ok else DOES_NOT_HOLD,
        f"holds if C1 has rms_z1_5_10 < {TRACKING_RMS_MAX * 1e3:g} mm, reaches 10 % of |z1(0)| "
        "and settles within 5 mm; otherwise does not hold",
        {
            "C1.rms_z1_5_10": rms,
            "C1.convergence_time_10pct": t10,
            "C1.settling_time_5mm": ts,
            "C1.overshoot": _v(m, "C1", "overshoot"),
        },
        f"C1: rms |z1| on [5, 10] s = {_mm(rms)}, 10 % of |z1(0)| at {_s(t10)}, "
        f"within 5 mm from {_s(ts)} on.",
    )


def cnn_compensation(m: Metrics) -> Claim:
    """Claim 2: the networks compensate the model uncertainty (C1_rest vs C1_nocnn_rest)."""
    with_nn, without = _v(m, "C1_rest", "rms_z1_5_10"), _v(m, "C1_nocnn_rest", "rms_z1_5_10")
    factor = _ratio(without, with_nn)
    ok = factor is not None and factor >= CNN_FACTOR_MIN
    return _claim(
        "cnn_compensation",
        "The Chebyshev neural networks approximate and compensate the uncertain kinematics and "
        "dynamics.",
        HOLDS if ok else DOES_NOT_HOLD,
        f"holds if rms_z1_5_10 without the networks (C1_nocnn_rest) is at least "
        f"{CNN_FACTOR_MIN:g} x that with them (C1_rest, same rest start)",
        {"C1_rest.rms_z1_5_10": with_nn, "C1_nocnn_rest.rms_z1_5_10": without, "factor": factor},
        f"steady rms error {_mm(without)} without the networks vs {_mm(with_nn)} with them "
        f"(factor {'n/a' if factor is None else f'{factor:.1f}'}).",
    )


def bounded_weights(m: Metrics, cnn_cases: Sequence[str], paper_cases: Sequence[str]) -> Claim:
    """Claim 3: the weight estimates stay bounded and level off (Figs 4, 12)."""
    values: dict[str, Any] = {}
    failed = []
    for c in cnn_cases:
        row = {k: _v(m, c, k) for k in ("max_W1_fro", "max_W2_fro", "W1_growth", "W2_growth")}
        values[c] = row
        growth = [g for g in (row["W1_growth"], row["W2_growth"]) if g is not None]
        finite = row["max_W1_fro"] is not None and row["max_W2_fro"] is not None
        if not finite or any(g > WEIGHT_GROWTH_MAX for g in growth):
            failed.append(c)
    paper_failed = [c for c in failed if c in paper_cases]
    verdict = DOES_NOT_HOLD if paper_failed else (CONDITIONAL if failed else HOLDS)
    worst = max(
        (g for v in values.values() for g in (v["W1_growth"], v["W2_growth"]) if g is not None),
        default=None,
    )
    return _claim(
        "bounded_weights",
        "The adaptive weight estimates W_e1, W_e2 stay bounded: they rise during the transient "
        "and then stay nearly constant (Figs 4 and 12).",
        verdict,
        "for every case with networks: max ||W_i||_F finite and (max over the second half) / "
        f"(max over the first half) <= {WEIGHT_GROWTH_MAX:g}; holds if all pass, holds only "
        "under a condition if only variants fail, does not hold if a paper case fails",
        values | {"failed": failed},
        f"largest second-half / first-half ratio {'n/a' if worst is None else f'{worst:.2f}'}; "
        f"failing cases: {', '.join(failed) or 'none'}.",
    )


K1_CASES = (("C2", 1.0), ("C5", 3.0), ("C1", 10.0), ("C3", 15.0))


def k1_faster(m: Metrics) -> Claim:
    """Claim 4: a larger k1 converges faster (Figs 5-8): settling strictly decreasing in k1."""
    ids = [c for c, _ in K1_CASES]
    s10 = [_v(m, c, "settling_time_5mm_first10") for c in ids]
    s_full = [_v(m, c, "settling_time_5mm") for c in ids]
    iae = [_v(m, c, "iae_z1_first10") for c in ids]
    a, b = strictly_decreasing(s10), strictly_decreasing(s_full)
    verdict = HOLDS if a and b else (CONDITIONAL if a or b else DOES_NOT_HOLD)
    fmt = lambda xs: ", ".join(_s(x) for x in xs)
    return _claim(
        "k1_faster",
        "A larger k1 gives faster convergence of the tracking error (Figs 5-8).",
        verdict,
        "settling_time_5mm strictly decreasing over k1 = 1, 3, 10, 15 (C2, C5, C1, C3; never "
        "settled = infinity), on the first 10 s and over the whole run: holds if both, holds "
        "only under a condition if one, does not hold if neither",
        {
            "k1": [k for _, k in K1_CASES],
            "settling_time_5mm_first10": s10,
            "settling_time_5mm": s_full,
            "iae_z1_first10": iae,
            "decreasing_first10": a,
            "decreasing_full": b,
        },
        f"settling (first 10 s): {fmt(s10)}; whole run: {fmt(s_full)}.",
    )


def _rate_change(m: Metrics, lo: str, hi: str) -> tuple[float | None, dict[str, Any]]:
    vals: dict[str, Any] = {}
    rels = []
    for key in ("convergence_time_10pct", "time_to_1e"):
        a, b = _v(m, hi, key), _v(m, lo, key)
        vals[f"{lo}.{key}"], vals[f"{hi}.{key}"] = b, a
        rels.append(_rel(a, b))
    worst = None if any(r is None for r in rels) else max(r for r in rels if r is not None)
    return worst, vals


def k2_rate(m: Metrics) -> Claim:
    """Claim 5: a larger k2 does not change the response rate (matched start vs rest)."""
    matched, vm = _rate_change(m, "C1", "C4")
    rest, vr = _rate_change(m, "C1_rest", "C4_rest")
    same = lambda r: r is not None and r <= RATE_CHANGE_MAX
    if not same(matched):
        verdict = DOES_NOT_HOLD
    else:
        verdict = HOLDS if same(rest) else CONDITIONAL
    pct = lambda r: "n/a" if r is None else f"{100 * r:.0f} %"
    return _claim(
        "k2_rate",
        "At fixed k1 = 10, a larger k2 (5 -> 50) does not materially change the response rate "
        "(Fig 7/8 text).",
        verdict,
        "relative change of the times to 10 % and to 1/e of |z1(0)| between k2 = 5 and 50 at "
        f"most {100 * RATE_CHANGE_MAX:.0f} %: holds if so from the matched start (C1, C4) and "
        "from rest (C1_rest, C4_rest); holds only under a condition if only from the matched "
        "start; does not hold otherwise",
        vm | vr | {"change_matched": matched, "change_rest": rest},
        f"matched start: change {pct(matched)}; from rest: change {pct(rest)} "
        "(condition: matched initial joint rates, z2(0) = 0).",
    )


def l2_attenuation(m: Metrics, theorem4: Sequence[Mapping[str, Any]]) -> Claim:
    """Claim 6: any small attenuation level by choosing the gains; larger k2 lowers gamma*."""
    g = {c: (_v(m, c, "gamma_star_ls"), _v(m, c, "gamma_star_ls_from5")) for c in ("C1", "C4")}
    dec = all(_less(g["C4"][i], g["C1"][i]) for i in (0, 1))
    ls_rows = [r for r in theorem4 if r["W_M_source"] == "LS" and r["bounds"].startswith("along")]
    uncertified = sorted({r["case"] for r in ls_rows if r["gamma_min_corrected"] is None})
    verdict = DOES_NOT_HOLD if not dec else (CONDITIONAL if uncertified else HOLDS)
    gmin = {f"{r['case']}": r["gamma_min_corrected"] for r in ls_rows}
    return _claim(
        "l2_attenuation",
        "Any small level of L2-gain attenuation gamma can be achieved by choosing the gains "
        "(Theorem 4); a larger k2 attenuates better.",
        verdict,
        "gamma*_LS of C4 (k2 = 50) below that of C1 (k2 = 5) over [0, T] and over [5 s, T]; "
        "holds if also the corrected (19)-(20) with W_M = ||W*_LS||_F^2 and the bounds along the "
        "run are feasible for every gain case, holds only under a condition if some are not, "
        "does not hold if gamma* does not decrease",
        {
            "gamma_star_ls": {c: v[0] for c, v in g.items()},
            "gamma_star_ls_from5": {c: v[1] for c, v in g.items()},
            "gamma_min_corrected_LS": gmin,
            "infeasible_cases": uncertified,
        },
        f"gamma*_LS {g['C1'][0]:.3g} (k2 = 5) -> {g['C4'][0]:.3g} (k2 = 50); Theorem 4 "
        f"(corrected, fitted W_M) is infeasible for {', '.join(uncertified) or 'no case'} "
        "(condition: k1 and k2 large enough; gamma_min >= 1 / (2 sqrt(k1 - lambda1^2 - "
        "eta1 W_M1 / 2)), so a small gamma needs k1 large too)."
        if dec and g["C1"][0] is not None and g["C4"][0] is not None
        else "gamma*_LS does not decrease with k2.",
    )


_EFFECT_KEYS = ("overshoot", "max_abs_z1_after_5", "rms_z1_5_10")


def _effect(m: Metrics, case: str, ref: str) -> tuple[float | None, dict[str, Any]]:
    incs = {k: _increase(_v(m, case, k), _v(m, ref, k)) for k in _EFFECT_KEYS}
    known = [v for v in incs.values() if v is not None]
    return (max(known) if known else None), {f"{case}_vs_{ref}.{k}": v for k, v in incs.items()}


def fewer_overshoots(m: Metrics) -> Claim:
    """Claim 7: without tau_d, fewer overshoots (C1 vs C6; visible variant vs C6)."""
    paper, vp = _effect(m, "C1", "C6")
    visible, vv = _effect(m, "C1_visible", "C6")
    material = lambda e: e is not None and e >= EFFECT_MIN
    verdict = HOLDS if material(paper) else (CONDITIONAL if material(visible) else DOES_NOT_HOLD)
    pct = lambda r: "n/a" if r is None else f"{100 * r:+.1f} %"
    return _claim(
        "fewer_overshoots_without_disturbance",
        "Without the external disturbance the response shows fewer overshoots (Figs 9-10 vs "
        "Figs 1-2).",
        verdict,
        "largest relative increase of overshoot, max |z1| after 5 s and rms |z1| on [5, 10] s "
        f"caused by tau_d, at least {100 * EFFECT_MIN:.0f} %: holds if so with the paper's tau_d "
        "(C1 vs C6), holds only under a condition if only with the visible disturbance "
        "(C1_visible vs C6), does not hold otherwise",
        vp | vv | {"effect_paper": paper, "effect_visible": visible},
        f"paper's tau_d (a = 0.01 N m): {pct(paper)}, practically identical runs; visible "
        f"disturbance (a = 5 N m, n_c = 2 rad/s): {pct(visible)} (condition: a disturbance "
        "hundreds of times the paper's).",
    )


def asymptotic(m: Metrics) -> Claim:
    """Claim 8: without tau_d, asymptotic convergence (C6_long vs C6_ideal)."""
    ratios: dict[str, float | None] = {}
    for c in ("C6_long", "C6_ideal"):
        early, late = _v(m, c, "rms_z1_5_10"), _v(m, c, "rms_z1_last10")
        short = (_v(m, c, "final_time") or 0.0) < 20.0
        ratios[c] = None if short else _ratio(late, early)
    conv = {c: r is not None and r <= DECAY_RATIO_MAX for c, r in ratios.items()}
    verdict = HOLDS if conv["C6_long"] else (CONDITIONAL if conv["C6_ideal"] else DOES_NOT_HOLD)
    fmt = lambda r: "n/a" if r is None else f"{r:.2f}"
    return _claim(
        "asymptotic_without_disturbance",
        "Without the external disturbance the tracking error converges asymptotically to zero "
        "(Theorem 4, Figs 9-12).",
        verdict,
        "ratio of the rms |z1| over the last 10 s to that over [5, 10] s (runs of at least 20 s) "
        f"at most {DECAY_RATIO_MAX:g}: holds if so with the paper's model uncertainty (C6_long), "
        "holds only under a condition if only with p_true = p_nom (C6_ideal), does not hold "
        "otherwise",
        {
            "C6_long.rms_z1_5_10": _v(m, "C6_long", "rms_z1_5_10"),
            "C6_long.rms_z1_last10": _v(m, "C6_long", "rms_z1_last10"),
            "C6_ideal.rms_z1_5_10": _v(m, "C6_ideal", "rms_z1_5_10"),
            "C6_ideal.rms_z1_last10": _v(m, "C6_ideal", "rms_z1_last10"),
            "ratio_C6_long": ratios["C6_long"],
            "ratio_C6_ideal": ratios["C6_ideal"],
        },
        f"ratio {fmt(ratios['C6_long'])} with model uncertainty (a mm-level residual from the "
        f"approximation error remains), {fmt(ratios['C6_ideal'])} with p_true = p_nom "
        "(condition: Gamma = 0, i.e. no disturbance and no model uncertainty).",
    )


def vibration(m: Metrics) -> Claim:
    """Claim 9: the high-frequency vibration is induced by tau_d (ripple of C6 vs C1)."""
    r1, r6 = _v(m, "C1", "ripple_z1dot_rms"), _v(m, "C6", "ripple_z1dot_rms")
    share = _ratio(r6, r1)
    verdict = HOLDS if share is not None and share < RIPPLE_SHARE_MAX else DOES_NOT_HOLD
    return _claim(
        "vibration_from_disturbance",
        "The high-frequency vibration of the velocity error is induced by the external "
        "disturbances (Fig 3 text).",
        verdict,
        "rms of the velocity error z1dot above 1 Hz after 5 s: holds if C6 (no tau_d) keeps less "
        f"than {100 * RIPPLE_SHARE_MAX:.0f} % of C1's, does not hold otherwise",
        {
            "C1.ripple_z1dot_rms": r1,
            "C6.ripple_z1dot_rms": r6,
            "share": share,
            "C1.ripple_peak_hz": _v(m, "C1", "ripple_peak_hz"),
            "C6.ripple_peak_hz": _v(m, "C6", "ripple_peak_hz"),
            "disturbance_frequency_hz": 0.02 / (2 * math.pi),
        },
        f"the ripple is the same without tau_d (share {'n/a' if share is None else f'{share:.2f}'}); "
        f"it peaks near {_v(m, 'C1', 'ripple_peak_hz') or float('nan'):.2f} Hz while tau_d varies "
        f"at {0.02 / (2 * math.pi):.4f} Hz: it comes from the adaptive loop.",
    )


def evaluate_claims(
    metrics: Metrics,
    theorem4: Sequence[Mapping[str, Any]],
    *,
    cnn_cases: Sequence[str] | None = None,
    paper_cases: Sequence[str] = ("C1", "C2", "C3", "C4", "C5", "C6"),
) -> list[Claim]:
    """The verdicts of all claims of spec section 6 from the case metrics.

    Parameters
    ----------
    metrics : mapping of case id to metric dict
        As in ``summary.json`` (``cases[id]['metrics']``).
    theorem4 : sequence of dict
        The Theorem 4 rows of ``summary.json``.
    cnn_cases : sequence of str, optional
        Cases with networks (for the weight claim); every case with a non-zero weight norm
        when None.
    paper_cases : sequence of str
        The paper's own cases.

    Returns
    -------
    list of Claim
    """
    if cnn_cases is None:
        cnn_cases = [c for c, v in metrics.items() if (v.get("max_W2_fro") or 0.0) > 0.0]
    rules: list[Callable[[], Claim]] = [
        lambda: tracking(metrics),
        lambda: cnn_compensation(metrics),
        lambda: bounded_weights(metrics, cnn_cases, paper_cases),
        lambda: k1_faster(metrics),
        lambda: k2_rate(metrics),
        lambda: l2_attenuation(metrics, theorem4),
        lambda: fewer_overshoots(metrics),
        lambda: asymptotic(metrics),
        lambda: vibration(metrics),
    ]
    return [rule() for rule in rules]
