"""The docs copy of the reproduction and the README's summary agree with docs' summary.json.

``scripts/update_docs_report.sh`` regenerates all three from one full run; these tests fail when
one of them is edited by hand or left stale. No simulation runs here.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from spacerobot.reproduce.claims import RULES
from spacerobot.reproduce.report import README_BEGIN, README_END, readme_block

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs" / "reproduction"


@pytest.fixture(scope="module")
def summary() -> dict[str, Any]:
    data: dict[str, Any] = json.loads((DOCS / "summary.json").read_text(encoding="utf-8"))
    return data


def test_docs_summary_is_a_full_run_with_the_current_claims(summary: dict[str, Any]) -> None:
    assert summary["run"]["mode"] == "full" and summary["population"]["n"] >= 100
    assert [c["id"] for c in summary["claims"]] == [r.id for r in RULES]
    for c in summary["claims"]:
        assert {"id", "text", "rule", "metric", "threshold", "verdict", "estimate", "ci95",
                "n"} <= set(c)  # fmt: skip
    assert {"baselines", "gamma_mu_sensitivity", "gamma_grid", "empirical_l2_gain"} <= set(summary)
    assert summary["run"]["n_resamples"] >= 10_000 and summary["run"]["n_bootstrap_seeds"] >= 10
    for c in summary["claims"]:
        assert (DOCS / c["figure"]).is_file(), c["id"]
        assert all("flip_threshold" in p and isinstance(p["stable"], bool) for p in c["parts"])
    b = summary["baselines"]
    assert b["disjoint"] and not set(b["training"]["seeds"]) & set(b["held_out"]["seeds"])


def test_docs_report_opens_with_the_claim_panels(summary: dict[str, Any]) -> None:
    """report.md shows every claim's panel figure, in the claims' order, before its first
    table; the first viewport of report.html, as chromium shows it, is saved beside it."""
    report = (DOCS / "report.md").read_text(encoding="utf-8")
    first_table = report.index("\n| ")
    at = [report.index(f"]({c['figure']})") for c in summary["claims"]]
    assert at == sorted(at) and at[-1] < first_table
    from PIL import Image

    with Image.open(DOCS / "report_first_viewport.png") as im:
        assert im.size == (1280, 900)


def test_readme_summary_is_written_from_the_docs_summary(summary: dict[str, Any]) -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    start, end = readme.index(README_BEGIN), readme.index(README_END) + len(README_END)
    assert readme[start:end] == readme_block(summary)


def test_docs_report_shows_the_summary_verdicts(summary: dict[str, Any]) -> None:
    report = (DOCS / "report.md").read_text(encoding="utf-8")
    rows = {
        line.split("|")[1].strip(): line for line in report.splitlines() if line.startswith("| ")
    }
    for c in summary["claims"]:
        assert f"| {c['id']} | {c['verdict']} |" in rows[c["id"]]
        assert f"### {c['id']}: {c['verdict']}" in report
    for f in summary["files"]["figures"]:
        if f.endswith(".png") or f.endswith(".gif"):
            assert (DOCS / "figures" / f).is_file(), f
