"""The reproduction job: files, the schema of summary.json, and verdicts consistent with the numbers.

One quick run (``run(..., quick=True)`` with a small verdict plan: 8 plants, a short tuning)
into a temporary folder is shared by the tests of this module; the claim rules themselves are
checked on synthetic inputs in ``test_claims.py``.
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from PIL import Image

from spacerobot.analysis.bootstrap import bootstrap_estimate, paired_quantity, seed_of
from spacerobot.disturbances import PaperDisturbance
from spacerobot.reproduce import run
from spacerobot.reproduce.baselines import BASELINES, Tuning
from spacerobot.reproduce.claims import RULES
from spacerobot.reproduce.montecarlo import MU_VALUES, Population
from spacerobot.reproduce.progress import Progress
from spacerobot.reproduce.rules import VERDICTS, verdict_of
from spacerobot.reproduce.run import FULL, QUICK
from spacerobot.reproduce.verdicts import Plan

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
    "fig19_asymptotic", "fig20_cnn", "fig21_baselines", "fig22_gamma_grid",
)  # fmt: skip
#: A small verdict plan for the tests (the modes' own: 100 plants full, 30 quick).
SMALL = Plan(Population(n=8, n_long=3), Tuning(generations=1, population=4), n_resamples=999)
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def quick(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """One quick reproduction: its folder and the returned summary."""
    out = tmp_path_factory.mktemp("reproduce") / "paper"
    summary = run(out, quick=True, progress=False, plan=SMALL)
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
    for case in (*PAPER, *VARIANTS, "montecarlo"):
        for ext in ("parquet", "csv"):
            assert (out / "data" / f"{case}.{ext}").is_file(), case
    for b in BASELINES:
        assert (out / "tuning" / b.name / "best.json").is_file(), b.name
        assert (out / "tuning" / f"{b.name}.toml").is_file(), b.name
    assert (out / "studies" / "gamma_grid.toml").is_file()
    for name in ("results.parquet", "report.html"):
        assert (out / "studies" / "gamma_grid" / name).is_file(), name


def test_no_temporary_folder_is_left(quick: tuple[Path, dict[str, Any]]) -> None:
    out, _ = quick
    assert sorted(p.name for p in out.parent.iterdir()) == [out.name]


def test_the_folder_is_marked_as_a_reproduction(quick: tuple[Path, dict[str, Any]]) -> None:
    """Its marker lists every entry, so a later reproduction may replace it (and only it)."""
    from spacerobot.folders import MARKER, read_marker

    out, _ = quick
    marker = read_marker(out)
    assert marker is not None and marker.command == "reproduce" and marker.entries is not None
    written = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p != out / MARKER)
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
    assert [c["id"] for c in claims] == [r.id for r in RULES]
    for c in claims:
        assert {"id", "text", "rule", "metric", "threshold", "verdict", "estimate", "ci95",
                "n"} <= set(c)  # fmt: skip
        assert c["verdict"] in VERDICTS
        assert isinstance(c["text"], str) and c["text"] and c["rule"]
        assert len(c["ci95"]) == 2 and isinstance(c["n"], int) and c["n"] >= 1
        assert all(_number_or_none(x) for x in (c["estimate"], *c["ci95"]))
        assert c["parts"] and all(
            p["outcome"] in ("pass", "fail", "inconclusive") for p in c["parts"]
        )
        assert c["conclusion"] == " ".join(c["sentences"])


def test_verdicts_follow_from_the_numbers(quick: tuple[Path, dict[str, Any]]) -> None:
    """Recompute every part's estimate from data/montecarlo.parquet (the same seeded bootstrap)
    and every verdict from the parts' outcomes."""
    out, summary = quick
    table = pd.read_parquet(out / "data" / "montecarlo.parquet")
    nominal = {cid: c["metrics"] for cid, c in summary["cases"].items()}
    for claim in summary["claims"]:
        for p in claim["parts"]:
            if p["setting"] == "C6_ideal":  # one run, no population: the nominal case's value
                assert p["n"] == 1 and p["ci95"][0] == p["ci95"][1] == p["estimate"]
                assert p["estimate"] == pytest.approx(
                    nominal["C6_ideal"]["rms_z1_last10"] / nominal["C6_ideal"]["rms_z1_5_10"]
                )
                continue
            x = table[table["setting"] == p["setting"]].sort_values("draw")[p["metric"]]
            ref = None
            if p["reference"] is not None:
                r = table[table["setting"] == p["reference"]].sort_values("draw")
                ref = r[p["metric"]].to_numpy()
            q = paired_quantity(x.to_numpy(), ref, p["quantity"])
            e = bootstrap_estimate(q, statistic=p["statistic"], n_resamples=999,
                                   seed=seed_of(f"{claim['id']}.{p['id']}"))  # fmt: skip
            assert (e.value, e.low, e.high, e.n) == pytest.approx(
                (p["estimate"], *p["ci95"], p["n"])
            ), (claim["id"], p["id"])
        assert verdict_of([g["outcome"] for g in claim["groups"]]) == claim["verdict"]


def test_common_random_numbers(quick: tuple[Path, dict[str, Any]]) -> None:
    """Draw j is the same plant (seed) in every setting, the seeds of 'spacerobot study'."""
    out, summary = quick
    table = pd.read_parquet(out / "data" / "montecarlo.parquet")
    seeds = Population(n=8, n_long=3).seeds()
    assert summary["population"]["seeds"] == seeds and len(set(seeds)) == 8
    for setting, part in table.groupby("setting"):
        assert part.sort_values("draw")["seed"].tolist() == seeds[: len(part)], setting
    assert summary["population"]["runs"]["C6_long"] == 3
    from spacerobot.studies import StudySpec, expand

    study = StudySpec(seed=2015, replicates=8)
    assert [r.seed for r in expand(study, {"name": "C1"})] == seeds


def test_modes_size_the_population() -> None:
    assert FULL.plan.population.n >= 100 and QUICK.plan.population.n >= 30
    assert FULL.plan.population.horizon == QUICK.plan.population.horizon == 10.0


def test_baselines_schema(quick: tuple[Path, dict[str, Any]]) -> None:
    _, summary = quick
    b = summary["baselines"]
    assert set(b["controllers"]) == {"cnn_l2", *(x.name for x in BASELINES)}
    for name, e in b["controllers"].items():
        assert e["gains"] and all(isinstance(v, float) for v in e["gains"].values()), name
        for case in ("C1", "C1_visible", "C1_rest", "MC"):
            assert {"rms_z1_5_10", "rms_tau", "max_abs_tau"} <= set(e["cases"][case]), name
        if e["tuning"] is not None and e["tuning"]["feasible"]:
            assert e["within_budget_C1"], name  # tuned under the CNN law's budget on C1
    c1 = summary["cases"]["C1"]["metrics"]
    # the budget is the CNN law's on C1 cut at the Monte Carlo horizon (quick: the whole run)
    assert b["budget"]["rms_tau"] == pytest.approx(c1["rms_tau"])
    assert b["budget"]["max_abs_tau"] == pytest.approx(c1["max_abs_tau"])
    assert set(b["winners"]) == {"C1", "C1_visible", "C1_rest", "MC"}


def test_gamma_sensitivity_and_grid(quick: tuple[Path, dict[str, Any]]) -> None:
    _, summary = quick
    m = summary["gamma_mu_sensitivity"]
    assert m["mu"] == list(MU_VALUES) and m["main_mu"] == 1e-3
    assert len(m["C1"]) == 2 * len(MU_VALUES) and len(m["l2"]) == len(MU_VALUES)
    main = next(r for r in m["C1"] if r["mu"] == 1e-3 and r["t_start"] == 0.0)
    assert main["gamma_star_ls"] == pytest.approx(
        summary["cases"]["C1"]["metrics"]["gamma_star_ls"]
    )
    l2 = next(c for c in summary["claims"] if c["id"] == "l2_attenuation")
    assert next(r for r in m["l2"] if r["mu"] == 1e-3)["verdict"] == l2["verdict"]
    rows = summary["gamma_grid"]["rows"]
    assert len({r["k1"] for r in rows}) >= 4 and len({r["k2"] for r in rows}) >= 4
    assert len(rows) == len({(r["k1"], r["k2"]) for r in rows})
    assert all(r["gamma_min_WM1"] is None for r in rows if r["k1"] == 1.0)  # k1 = lambda1^2


def test_conclusions_read_the_scenarios(quick: tuple[Path, dict[str, Any]]) -> None:
    """The disturbance's amplitude and frequency in the conclusions are the scenario's."""
    _, summary = quick
    visible = PaperDisturbance.visible()
    claim = next(c for c in summary["claims"] if c["id"] == "fewer_overshoots_without_disturbance")
    text = next(g["condition"] for g in claim["groups"] if g["id"] == "visible")
    assert f"a = {visible.amplitude:g} N m, n_c = {visible.frequency:g} rad/s" in text


def test_paper_shape_of_the_results(quick: tuple[Path, dict[str, Any]]) -> None:
    """Banded regression of the spec's qualitative results (section 6) in the quick run."""
    _, summary = quick
    m = {cid: c["metrics"] for cid, c in summary["cases"].items()}
    assert 0.5e-3 < m["C1"]["rms_z1_5_10"] < 3e-3
    # the paper's tau_d is negligible: C1 and C6 agree to about 1 %
    assert math.isclose(m["C1"]["rms_z1_5_10"], m["C6"]["rms_z1_5_10"], rel_tol=0.02)
    assert m["C1"]["momentum_drift"] < 1e-8 and m["C1"]["com_drift"] < 1e-8
    verdict = {c["id"]: c["verdict"] for c in summary["claims"]}
    # the ripple is the same without tau_d, and k2 speeds up the start from rest
    assert verdict["vibration_from_disturbance"] == "does not hold"
    assert verdict["k2_rate"] == "holds only under a condition"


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


# ---- helpers ----------------------------------------------------------------------------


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
