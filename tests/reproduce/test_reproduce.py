"""The reproduction job: files, the schema of summary.json, and verdicts consistent with the numbers.

One quick run (``run(..., quick=True)``) into a temporary folder is shared by the tests of this
module; the claim rules are also checked on hand-made metrics.
"""

from __future__ import annotations

import io
import itertools
import json
import math
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from PIL import Image

from spacerobot.reproduce import run
from spacerobot.reproduce.claims import (
    CONDITIONAL,
    DOES_NOT_HOLD,
    HOLDS,
    VERDICTS,
    Claim,
    k1_faster,
    k2_rate,
    strictly_decreasing,
)
from spacerobot.reproduce.progress import Progress

PAPER = ("C1", "C2", "C3", "C4", "C5", "C6")
VARIANTS = ("C1_visible", "C1_rest", "C4_rest", "C1_nocnn_rest", "C6_long", "C6_ideal")
GAINS = ("k1", "k2", "eta1", "eta2", "xi1", "xi2", "rho1")
METRICS = (
    "rms_z1_5_10", "max_abs_z1_after_5", "settling_time_5mm", "convergence_time_10pct",
    "iae_z1", "overshoot", "max_abs_tau", "max_W1_fro", "max_W2_fro", "gamma_star_ls",
    "gamma_star_resid", "gamma_star_taud", "momentum_drift", "com_drift",
)  # fmt: skip
FIGURES = (
    "fig01_C1_trajectory", "fig02_C1_position_error", "fig03_C1_velocity_error",
    "fig04_C1_weights", "fig04_C1_weight_norms", "fig05_C2_position_error",
    "fig06_C3_position_error", "fig07_C4_position_error", "fig08_C5_position_error",
    "fig09_C6_trajectory", "fig10_C6_position_error", "fig11_C6_velocity_error",
    "fig12_C6_weights", "fig12_C6_weight_norms", "fig13_k1_overlay", "fig14_k2_overlay",
    "fig15_C1_theta0", "fig16_C1_invariants", "fig17_torques", "fig18_disturbance",
    "fig19_asymptotic", "fig20_cnn",
)  # fmt: skip
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def quick(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """One quick reproduction: its folder and the returned summary."""
    out = tmp_path_factory.mktemp("reproduce") / "paper"
    summary = run(out, quick=True, progress=False)
    return out, summary


def _number_or_none(x: Any) -> bool:
    return x is None or (isinstance(x, float) and math.isfinite(x))


def test_every_expected_file_exists(quick: tuple[Path, dict[str, Any]]) -> None:
    out, _ = quick
    for name in ("summary.json", "report.md", "report.html"):
        assert (out / name).is_file(), name
    for stem in FIGURES:
        for ext in ("png", "pdf"):
            assert (out / "figures" / f"{stem}.{ext}").stat().st_size > 1000, stem
    assert (out / "figures" / "anim_C1.gif").is_file()
    for case in PAPER + VARIANTS:
        for ext in ("parquet", "csv"):
            assert (out / "data" / f"{case}.{ext}").is_file(), case


def test_no_temporary_folder_is_left(quick: tuple[Path, dict[str, Any]]) -> None:
    out, _ = quick
    assert sorted(p.name for p in out.parent.iterdir()) == [out.name]


def test_the_folder_is_marked_as_a_reproduction(quick: tuple[Path, dict[str, Any]]) -> None:
    """Its marker lists every entry, so a later reproduction may replace it (and only it)."""
    from spacerobot.folders import MARKER, read_marker

    out, _ = quick
    marker = read_marker(out)
    assert marker is not None and marker.command == "reproduce" and marker.entries is not None
    written = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.name != MARKER)
    assert list(marker.entries) == written


def test_figures_are_valid_images(quick: tuple[Path, dict[str, Any]]) -> None:
    out, _ = quick
    for stem in FIGURES:
        path = out / "figures" / f"{stem}.png"
        assert path.read_bytes()[:8] == PNG_MAGIC, stem
        with Image.open(path) as im:
            im.verify()
        assert (out / "figures" / f"{stem}.pdf").read_bytes()[:5] == b"%PDF-"
    with Image.open(out / "figures" / "anim_C1.gif") as gif:
        assert gif.format == "GIF"
        assert getattr(gif, "n_frames", 1) > 1


def test_summary_file_is_the_returned_dict(quick: tuple[Path, dict[str, Any]]) -> None:
    out, summary = quick
    assert json.loads((out / "summary.json").read_text()) == summary


def test_summary_cases_schema(quick: tuple[Path, dict[str, Any]]) -> None:
    _, summary = quick
    cases = summary["cases"]
    assert set(PAPER + VARIANTS) <= set(cases)
    for cid, case in cases.items():
        assert set(GAINS) <= set(case["gains"]), cid
        assert all(isinstance(case["gains"][g], float) for g in GAINS), cid
        assert isinstance(case["disturbance"], bool), cid
        assert case["initial_condition"] in ("matched", "rest"), cid
        assert set(METRICS) <= set(case["metrics"]), cid
        assert all(_number_or_none(v) for v in case["metrics"].values()), cid
    assert cases["C6"]["disturbance"] is False and cases["C1"]["disturbance"] is True
    assert cases["C1_rest"]["initial_condition"] == "rest"
    assert cases["C4"]["gains"]["k2"] == 50.0 and cases["C2"]["gains"]["k1"] == 1.0


def test_summary_theorem4_and_gamma_schema(quick: tuple[Path, dict[str, Any]]) -> None:
    _, summary = quick
    rows = summary["theorem4"]
    assert rows
    for r in rows:
        assert {"k1", "k2", "gamma_min_printed", "gamma_min_corrected"} <= set(r)
        assert _number_or_none(r["gamma_min_printed"]) and _number_or_none(r["gamma_min_corrected"])
    assert {(r["k1"], r["k2"]) for r in rows} >= {(10.0, 5.0), (1.0, 5.0), (10.0, 50.0)}
    # spec section 4: k1 = 1 is infeasible with lambda1 = 1, for either form of (20)
    k1_one = [r for r in rows if r["k1"] == 1.0]
    assert all(r["gamma_min_corrected"] is None for r in k1_one)
    variants = {(r["case"], r["t_start"]) for r in summary["gamma_star"]}
    assert ("C1", 0.0) in variants and ("C1", 5.0) in variants


def test_summary_claims_schema(quick: tuple[Path, dict[str, Any]]) -> None:
    _, summary = quick
    claims = summary["claims"]
    ids = [c["id"] for c in claims]
    assert len(ids) == len(set(ids)) >= 7
    for c in claims:
        assert set(c) == {"id", "text", "verdict", "evidence"}
        assert c["verdict"] in VERDICTS
        assert isinstance(c["text"], str) and c["text"]
        assert {"rule", "values", "conclusion"} <= set(c["evidence"])


def _claim(summary: dict[str, Any], cid: str) -> dict[str, Any]:
    return next(c for c in summary["claims"] if c["id"] == cid)


def test_verdicts_follow_from_the_numbers(quick: tuple[Path, dict[str, Any]]) -> None:
    """Recompute three rules from the metrics in summary.json."""
    _, summary = quick
    m = {cid: c["metrics"] for cid, c in summary["cases"].items()}
    c1 = m["C1"]
    tracking = (
        c1["rms_z1_5_10"] is not None
        and c1["rms_z1_5_10"] < 3e-3
        and c1["convergence_time_10pct"] is not None
        and c1["settling_time_5mm"] is not None
    )
    assert _claim(summary, "tracking")["verdict"] == (HOLDS if tracking else DOES_NOT_HOLD)

    def dec(key: str) -> bool:
        xs = [math.inf if m[c][key] is None else m[c][key] for c in ("C2", "C5", "C1", "C3")]
        return all(a > b for a, b in itertools.pairwise(xs))

    a, b = dec("settling_time_5mm_first10"), dec("settling_time_5mm")
    expected = HOLDS if a and b else (CONDITIONAL if a or b else DOES_NOT_HOLD)
    assert _claim(summary, "k1_faster")["verdict"] == expected

    r6, r1 = m["C6"]["ripple_z1dot_rms"], m["C1"]["ripple_z1dot_rms"]
    vib = HOLDS if r6 / r1 < 0.5 else DOES_NOT_HOLD
    assert _claim(summary, "vibration_from_disturbance")["verdict"] == vib


def test_paper_shape_of_the_results(quick: tuple[Path, dict[str, Any]]) -> None:
    """Banded regression of the spec's qualitative results (section 6) in the quick run."""
    _, summary = quick
    m = {cid: c["metrics"] for cid, c in summary["cases"].items()}
    assert 0.5e-3 < m["C1"]["rms_z1_5_10"] < 3e-3
    # the paper's tau_d is negligible: C1 and C6 agree to about 1 %
    assert math.isclose(m["C1"]["rms_z1_5_10"], m["C6"]["rms_z1_5_10"], rel_tol=0.02)
    assert m["C1"]["momentum_drift"] < 1e-8 and m["C1"]["com_drift"] < 1e-8
    assert _claim(summary, "vibration_from_disturbance")["verdict"] == DOES_NOT_HOLD
    assert _claim(summary, "k2_rate")["verdict"] == CONDITIONAL


def test_tables_match_the_runs(quick: tuple[Path, dict[str, Any]]) -> None:
    out, summary = quick
    pq = pd.read_parquet(out / "data" / "C1.parquet")
    csv = pd.read_csv(out / "data" / "C1.csv")
    assert list(pq.columns) == list(csv.columns)
    assert {"t", "z1_x", "z1_y", "z1_norm", "tau_1", "q_theta0"} <= set(pq.columns)
    assert len(pq) == len(csv) == round(summary["cases"]["C1"]["t_final"] / 0.01) + 1
    assert (pq.to_numpy() == csv.to_numpy()).all()


def test_html_report_is_self_contained(quick: tuple[Path, dict[str, Any]]) -> None:
    out, summary = quick
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == len(FIGURES)
    assert 'src="figures/' not in page
    md = (out / "report.md").read_text()
    for c in summary["claims"]:
        assert c["id"] in md and c["id"] in page
    assert "gamma_min corrected" in md and "Parameters and their source" in md


# ---- rules and helpers on hand-made numbers (no simulation) ------------------------------


def test_strictly_decreasing_treats_none_as_never() -> None:
    assert strictly_decreasing([None, 4.0, 1.0, 0.5])
    assert not strictly_decreasing([None, None, 1.0])
    assert not strictly_decreasing([1.0, 1.0])


def test_k1_rule_on_hand_made_metrics() -> None:
    def metrics(first10: list[float | None], full: list[float | None]) -> dict[str, Any]:
        ids = ("C2", "C5", "C1", "C3")
        return {
            c: {"settling_time_5mm_first10": a, "settling_time_5mm": b, "iae_z1_first10": 0.1}
            for c, a, b in zip(ids, first10, full, strict=True)
        }

    assert k1_faster(metrics([5, 4, 1, 0.5], [6, 5, 1, 0.5])).verdict == HOLDS
    assert k1_faster(metrics([5, 4, 1, 0.5], [6, 7, 1, 0.5])).verdict == CONDITIONAL
    assert k1_faster(metrics([5, 6, 1, 0.5], [None, None, 1, 0.5])).verdict == DOES_NOT_HOLD


def test_k2_rule_needs_the_matched_start() -> None:
    def case(t10: float, t1e: float) -> dict[str, float]:
        return {"convergence_time_10pct": t10, "time_to_1e": t1e}

    m = {"C1": case(0.11, 0.07), "C4": case(0.11, 0.07), "C1_rest": case(0.8, 0.13),
         "C4_rest": case(0.12, 0.08)}  # fmt: skip
    assert k2_rate(m).verdict == CONDITIONAL
    m["C4_rest"] = case(0.8, 0.13)
    assert k2_rate(m).verdict == HOLDS
    m["C4"] = case(0.05, 0.03)
    assert k2_rate(m).verdict == DOES_NOT_HOLD


def test_claim_rejects_an_unknown_verdict() -> None:
    with pytest.raises(ValueError, match="verdict"):
        Claim("x", "text", "maybe", {})


def test_progress_line() -> None:
    buf = io.StringIO()
    bar = Progress(3, stream=buf)
    bar.step("simulating C1")
    bar.step("drawing")
    bar.finish("done")
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("[1/3] simulating C1") and lines[1].startswith("[2/3] drawing")
    assert lines[-1].startswith("done")
    silent = io.StringIO()
    Progress(1, enabled=False, stream=silent).step("x")
    assert silent.getvalue() == ""
