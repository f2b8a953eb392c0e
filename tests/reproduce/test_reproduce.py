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
from spacerobot.reproduce.baselines import TUNED, Tuning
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
    "fig23_rms_vs_period", "fig24_rms_vs_delay",
)  # fmt: skip
#: The claim panels (PNG only), one per claim.
PANELS = tuple(f"claim_{r.id}" for r in RULES)
#: A small verdict plan for the tests (the modes' own: 100 plants full, 30 quick).
SMALL = Plan(
    Population(n=8, n_long=3),
    Tuning(generations=0, population=4, n_train=4),
    n_resamples=999,
    n_seeds=3,
    l2_grid=False,
    implementation_plants=4,
)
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
    for stem in PANELS:
        assert (out / "figures" / f"{stem}.png").stat().st_size > 1000, stem
    assert (out / "figures" / "anim_C1.gif").is_file()
    for case in (*PAPER, *VARIANTS, "montecarlo"):
        for ext in ("parquet", "csv"):
            assert (out / "data" / f"{case}.{ext}").is_file(), case
    for b in TUNED:
        assert (out / "tuning" / f"{b.name}.csv").is_file(), b.name
        assert (out / "tuning" / f"{b.name}.json").is_file(), b.name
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
    for stem in (*FIGURES, *PANELS):
        path = out / "figures" / f"{stem}.png"
        assert path.read_bytes()[:8] == PNG_MAGIC, stem
        with Image.open(path) as im:
            im.verify()
    for stem in FIGURES:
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
    for plan in (FULL.plan, QUICK.plan):
        assert plan.n_resamples >= 10_000 and plan.n_seeds >= 10
    # the asymptotic claim is decided on at least 30 long runs, or not at all (quick)
    assert FULL.plan.population.n_long >= 30 and QUICK.plan.population.n_long in (0, 30)
    assert FULL.plan.l2_grid and FULL.plan.tuning.n_train >= 20


def test_baselines_schema(quick: tuple[Path, dict[str, Any]]) -> None:
    out, summary = quick
    b = summary["baselines"]
    assert set(b["controllers"]) == {"cnn_l2", *(x.name for x in TUNED)}
    train, held = b["training"]["seeds"], b["held_out"]["seeds"]
    assert len(train) == 4 and held == summary["population"]["seeds"]
    assert b["disjoint"] is True and not set(train) & set(held)
    assert train == Population(n=8, n_long=3).training_seeds(4)
    for name, e in b["controllers"].items():
        assert e["gains"] and all(isinstance(v, float) for v in e["gains"].values()), name
        for case in ("C1", "C1_visible", "C1_rest", "MC", "MC_rest"):
            assert {"rms_z1_5_10", "rms_tau", "max_abs_tau"} <= set(e["cases"][case]), name
        for start in ("matched", "rest"):
            h = e["held_out"][start]
            assert {"p95_rms_tau", "p95_max_abs_tau", "within"} <= set(h), name
        assert (
            isinstance(e["budget_held"], bool)
            and e["budget_held"] == e["held_out"]["matched"]["within"]
        )
        if e["tuning"] is not None:
            assert (out / e["tuning"]["files"][0]).is_file()
            if e["tuning"]["feasible"]:  # tuned under the budget on the training plants
                assert e["tuning"]["p95_rms_tau"] <= b["budget"]["rms_tau"]
                assert e["tuning"]["p95_max_abs_tau"] <= b["budget"]["max_abs_tau"]
    paper = b["controllers"]["cnn_l2"]
    assert paper["budget_held"] is True  # the same runs as its reference
    table = pd.read_parquet(out / "data" / "montecarlo.parquet")
    mine = table[table["setting"] == "MC:pd"].sort_values("draw")["rms_tau"].to_numpy()
    order_stat = sorted(mine)[math.ceil(0.95 * len(mine)) - 1]  # the empirical 95 % quantile
    assert b["controllers"]["pd"]["held_out"]["matched"]["p95_rms_tau"] == order_stat
    assert set(b["winners"]) == {"C1", "C1_visible", "C1_rest", "MC", "MC_rest"}


def test_every_part_has_its_margin_and_stability(quick: tuple[Path, dict[str, Any]]) -> None:
    _, summary = quick
    assert summary["run"]["n_resamples"] == 999 and summary["run"]["n_bootstrap_seeds"] == 3
    for c in summary["claims"]:
        for p in c["parts"]:
            assert "flip_threshold" in p and isinstance(p["stable"], bool), (c["id"], p["id"])
            assert (
                len(p["seed_outcomes"]) == 3 and p["seed_outcomes"][0] == p["outcome_recorded_seed"]
            )
            assert p["stable"] == (len(set(p["seed_outcomes"])) == 1)
            if not p["stable"]:
                assert p["outcome"] == "inconclusive"
            f = p["flip_threshold"]
            if f is not None:
                assert f["threshold"] in p["ci95"] and f["outcome"] != p["outcome_recorded_seed"]
                assert c["verdict_at_flip"][p["id"]] == f["claim_verdict"]
        assert set(c["verdict_at_flip"]) == {p["id"] for p in c["parts"]}


def test_one_figure_per_claim(quick: tuple[Path, dict[str, Any]]) -> None:
    out, summary = quick
    for c in summary["claims"]:
        assert c["figure"] == f"figures/claim_{c['id']}.png"
        assert (out / c["figure"]).is_file()


def test_alternative_readings(quick: tuple[Path, dict[str, Any]]) -> None:
    _, summary = quick
    claims = {c["id"]: c for c in summary["claims"]}
    want = {"l2_attenuation": {"k2_only", "worst_case_gain"},
            "fewer_overshoots_without_disturbance": {"count_only"}, "tracking": {"from_rest"}}  # fmt: skip
    for cid, readings in want.items():
        got = claims[cid]["alternative_readings"]
        assert {r["reading"] for r in got} == readings, cid
        for r in got:
            assert r["label"] == "post hoc, added after the data" and r["verdict"] in VERDICTS
            assert verdict_of([g["outcome"] for g in r["groups"]]) == r["verdict"]
    # a reused part keeps its seed: the k2-only reading's estimates are the recorded ones
    l2 = claims["l2_attenuation"]
    k2 = next(r for r in l2["alternative_readings"] if r["reading"] == "k2_only")
    recorded = {p["id"]: p for p in l2["parts"]}
    assert [p["id"] for p in k2["parts"]] == ["k2_z1z2", "k2_z1"]
    for p in k2["parts"]:
        assert (p["estimate"], p["ci95"]) == (
            recorded[p["id"]]["estimate"],
            recorded[p["id"]]["ci95"],
        )
    # the asymptotic claim is not decided on 3 long runs
    asym = claims["asymptotic_without_disturbance"]
    assert asym["decided"] is False and "needs at least 30" in asym["not_decided"]


def test_empirical_l2_gain(quick: tuple[Path, dict[str, Any]]) -> None:
    _, summary = quick
    g = summary["empirical_l2_gain"]
    assert len(g["frequencies"]) >= 12
    assert min(g["frequencies"]) == pytest.approx(0.01) and max(g["frequencies"]) == pytest.approx(
        10.0
    )
    assert any(x.startswith("step") for x in g["disturbances"])
    assert any(x.startswith("noise") for x in g["disturbances"])
    assert {(r["k1"], r["k2"]) for r in g["settings"]} == {(10.0, 5.0), (15.0, 5.0), (10.0, 50.0)}
    for r in g["settings"]:
        for key in ("z1z2", "z1"):
            e = r[key]
            assert e["gain"] == max(e["ratios"].values()) and e["worst"] in g["disturbances"]
            assert e["ratios"][e["worst"]] == e["gain"] and e["worst_disturbance"]["type"]
            assert e["energy_spread"] == pytest.approx(1.0, abs=1e-9)  # equal energies
        assert r["z1"]["gain"] <= r["z1z2"]["gain"]  # a part of the output
        assert r["gamma_star_ls"] is not None  # beside gamma* of the grid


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
    assert page.count("data:image/png;base64,") == len(FIGURES) + len(PANELS)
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


# ---- the report in a browser --------------------------------------------------------------


def _browser() -> str:
    """The headless browser; in CI (CI=true) its absence is a failure, never a skip."""
    import os
    import shutil

    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    if os.environ.get("CI"):
        pytest.fail("chromium not found: .ci/run installs it (apt-get install -y chromium)")
    pytest.skip("chromium not found (apt-get install chromium); CI installs it and runs this")


def _first_tags(page: str, names: tuple[str, ...]) -> list[str]:
    """The names of the given tags in document order."""
    from html.parser import HTMLParser

    seen: list[str] = []

    class Walk(HTMLParser):
        def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
            if tag in names:
                seen.append(tag)

    Walk().feed(page)
    return seen


def test_browser_shows_an_image_before_the_first_table(
    quick: tuple[Path, dict[str, Any]], tmp_path: Path
) -> None:
    """Chromium renders report.html: in its DOM the first image (the first claim's panel)
    comes before the first table, and the first viewport's screenshot is not blank."""
    import subprocess

    out, summary = quick
    exe = _browser()
    flags = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
    url = (out / "report.html").as_uri()
    dom = subprocess.run([*flags, "--dump-dom", url], capture_output=True, text=True,
                         timeout=120, check=True).stdout  # fmt: skip
    order = _first_tags(dom, ("img", "table"))
    assert order and order[0] == "img" and "table" in order
    first = dom.index("<img")
    assert summary["claims"][0]["id"] in dom[first : first + 200_000]
    shot = tmp_path / "first_viewport.png"
    subprocess.run([*flags, "--window-size=1280,900", f"--screenshot={shot}", url],
                   capture_output=True, timeout=120, check=True)  # fmt: skip
    with Image.open(shot) as im:
        assert im.size == (1280, 900)
        gray = im.convert("L")
        dark = sum(gray.histogram()[:128])
    assert dark > 0.005 * 1280 * 900  # text and a figure, not an empty page


def test_implementation_schema(quick: tuple[Path, dict[str, Any]]) -> None:
    """summary.json["implementation"]: per controller (CNN-L2 and the three tuned baselines)
    the rms error against the period (1 to 20 ms) and the delay (0 to 3 periods at 100 Hz),
    the delay margin; the tracking claim at 100 Hz with a one-period delay, by its rule."""
    out, summary = quick
    imp = summary["implementation"]
    assert set(imp["controllers"]) == {"cnn_l2", "pd", "computed_torque", "backstepping"}
    assert imp["n_plants"] == 4 and imp["periods_s"] == [0.001, 0.002, 0.005, 0.01, 0.02]
    for c in imp["controllers"].values():
        assert [r["period_s"] for r in c["rms_vs_period"]] == imp["periods_s"]
        assert [r["delay_periods"] for r in c["rms_vs_delay"]] == [0, 1, 2, 3]
        assert all(r["n"] == 4 for r in c["rms_vs_period"] + c["rms_vs_delay"])
        margins = [m for m in c["delay_margins_s"] if m is not None]
        assert c["delay_margin_s"] == min(margins) and 0 <= c["delay_margin_s"] <= 0.128
        # no delay at 100 Hz is the same runs in both tables
        assert (
            c["rms_vs_delay"][0]["rms_z1_5_10_median"]
            == c["rms_vs_period"][3]["rms_z1_5_10_median"]
        )
    t = imp["tracking_at_100hz_one_period_delay"]
    assert t["verdict"] in (
        "holds",
        "does not hold",
        "inconclusive",
        "holds only under a condition",
    )
    assert {p["id"] for p in t["parts"]} == {"small_error", "minor_overshoot", "converges"}
    report = (out / "report.md").read_text()
    assert "Robustness to implementation" in report and "fig23_rms_vs_period.png" in report
    assert "the paper's tracking claim" in report
