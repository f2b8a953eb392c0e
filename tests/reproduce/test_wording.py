"""No sentence of the report that a number can contradict: each is written from the numbers,
and each is tried here on a synthetic summary where the old fixed sentence would be false.
No simulation runs here.
"""

from __future__ import annotations

import copy
from typing import Any

import pytest

from spacerobot.reproduce.report import (
    SECTIONS,
    Section,
    build_blocks,
    readme_block,
    render_markdown,
    transient_sentence,
    verdict_summary,
)
from spacerobot.reproduce.wording import reason, tuning_sentence


def _part(pid: str, name: str, outcome: str, display: str = "1.5 [1.2, 1.8]") -> dict[str, Any]:
    return {"id": pid, "name": name, "outcome": outcome, "display": display,
            "threshold_text": "< 1", "stable": True, "seed_outcomes": [outcome] * 10,
            "flips": [], "flip_threshold": None, "group": "g", "formula": "f", "n": 30,
            "nominal": None, "estimate": 1.5, "ci95": [1.2, 1.8], "threshold": 1.0,
            "statistic": "median"}  # fmt: skip


def _claim(cid: str, verdict: str, parts: list[dict[str, Any]]) -> dict[str, Any]:
    group = "pass" if verdict == "holds" else "fail"
    return {"id": cid, "short": f"claim {cid}", "verdict": verdict, "text": "text", "rule": "r",
            "parts": parts, "groups": [{"id": "g", "label": "g", "condition": "g",
                                        "outcome": group}],
            "sentences": [f"{cid} verdict sentence."], "conclusion": "c", "display": "d",
            "n": 30, "headline": parts[0]["id"], "figure": None, "verdict_at_flip": {}}  # fmt: skip


def _controller(short: str, feasible: bool | None, held: bool) -> dict[str, Any]:
    cases = {c: {"rms_z1_5_10": 1e-3, "rms_tau": 1.0, "max_abs_tau": 5.0, "status": "success"}
             for c in ("C1", "C1_visible", "C1_rest", "MC", "MC_rest")}  # fmt: skip
    tuning = None if feasible is None else {"feasible": feasible, "evaluations": 8,
                                            "value": 1e-3, "p95_rms_tau": 1.0,
                                            "p95_max_abs_tau": 5.0}  # fmt: skip
    h = {"p95_rms_tau": 1.0, "p95_max_abs_tau": 5.0, "within": held}
    return {"label": short, "short": short, "gains": {"k": 1.0}, "cases": cases,
            "tuning": tuning, "held_out": {"matched": h, "rest": h}, "budget_held": held}  # fmt: skip


def _summary(*, tuned_ok: bool = True, whole: float = 0.2474, late: float = 0.2481) -> dict:  # type: ignore[type-arg]
    four_fail = [_part(f"p{i}", f"part {i}", "fail") for i in range(4)]
    claims = [
        _claim("a", "does not hold", [*four_fail, _part("ok", "good part", "pass")]),
        _claim("b", "holds", [_part("q", "the only part", "pass", "2.66 [2.28, 3.09]")]),
    ]
    ctrls = {"cnn_l2": _controller("CNN-L2", None, True),
             "pd": _controller("task-space PD", tuned_ok, tuned_ok),
             "computed_torque": _controller("computed torque", True, True)}  # fmt: skip
    return {
        "run": {
            "mode": "full",
            "t_final": 20.0,
            "t_long": 60.0,
            "version": "x",
            "wall_time_s": 1.0,
            "simulation_time_s": 1.0,
            "n_resamples": 10000,
            "n_bootstrap_seeds": 10,
        },
        "population": {"n": 100, "description": "100 plants"},
        "claims": claims,
        "baselines": {
            "controllers": ctrls,
            "winners": {"C1": "pd", "MC": "cnn_l2"},
            "training": {"n": 20},
        },
        "gamma_mu_sensitivity": {"l2": [{"mu": 1e-3, "verdict": "holds"}], "main_mu": 1e-3},
        "gamma_star": [
            {
                "case": "C1",
                "t_start": 0.0,
                "ls": whole,
                "resid": None,
                "taud": None,
                "ls_z1": None,
                "mu": 1e-3,
            },
            {
                "case": "C1",
                "t_start": 5.0,
                "ls": late,
                "resid": None,
                "taud": None,
                "ls_z1": None,
                "mu": 1e-3,
            },
        ],
    }


def test_transient_sentence_is_computed() -> None:
    """The old text said gamma* over the whole run is dominated by the transient; with C1 at
    0.2474 whole and 0.2481 from 5 s that is false, and the sentence now says so."""
    rows = _summary()["gamma_star"]
    text = transient_sentence(rows)
    assert "0.2474" in text and "0.2481" in text and "does not dominate" in text
    big = transient_sentence(_summary(whole=2.5, late=0.25)["gamma_star"])
    assert "raises it 10-fold" in big and "does not dominate" not in big
    small = transient_sentence(_summary(whole=0.1, late=0.25)["gamma_star"])
    assert "lowers it" in small
    gamma = next(sec for sec in SECTIONS if sec.id == "gamma_star")
    page = render_markdown(gamma.build(_summary(), []))
    assert "dominated by the initial transient" not in page and text in page


def test_tuning_sentence_only_where_tuning_succeeded() -> None:
    ok = tuning_sentence(_summary()["baselines"])
    assert ok.startswith("Every controller, CNN-L2 included, was tuned")
    bad_summary = _summary(tuned_ok=False)
    bad = tuning_sentence(bad_summary["baselines"])
    assert "every" not in bad and "for task-space PD no candidate met the budget" in bad
    assert "not for task-space PD" in bad  # the budget did not hold for it either
    assert bad in verdict_summary(bad_summary) and "every controller" not in verdict_summary(
        bad_summary
    )
    assert "every" not in readme_block(bad_summary).split("**baselines**")[1]


def test_failing_parts_are_never_truncated() -> None:
    s = _summary()
    text = verdict_summary(s) + readme_block(s)
    for i in range(4):
        assert f"part {i} 1.5 [1.2, 1.8] against < 1" in text
    assert "more" not in text


def test_readme_lines_each_carry_their_reason() -> None:
    s = _summary()
    block = readme_block(s)
    for c in s["claims"]:
        assert f'"{c["short"]}" ({reason(c)})' in block
    # the holding claim's reason carries its number
    assert "the only part 2.66 [2.28, 3.09] against < 1" in block
    # a failing claim's reason names what passes too (the error is fine, the overshoot not)
    assert "good part passes" in block


def test_sections_can_be_added() -> None:
    """A new section is one entry in the list: it appears where it is put."""
    s = copy.deepcopy(_summary())
    extra = Section("implementation", lambda summary, figures: [])
    blocks = build_blocks(s, [], sections=[next(x for x in SECTIONS if x.id == "opening"), extra])
    assert blocks and blocks[0].kind == "h2"


@pytest.mark.parametrize(
    "verdict, words",
    [
        ("holds", "survives this implementation."),
        ("does not hold", "does not survive this implementation."),
        ("inconclusive", "is not decided by this implementation (its verdict is inconclusive)."),
    ],
)
def test_the_implementation_sentence_follows_the_verdict(verdict: str, words: str) -> None:
    """The sentence on the tracking claim at 100 Hz with a one-period delay is computed from
    the rule's verdict, for each outcome."""
    from spacerobot.reproduce.report import implementation_sentence

    imp = {"tracking_at_100hz_one_period_delay": {
        "period_s": 0.01, "delay_s": 0.01, "verdict": verdict, "n": 7,
        "parts": [{"name": "small error", "outcome": "pass"},
                  {"name": "minor overshoot", "outcome": "fail"}],
    }}  # fmt: skip
    text = implementation_sentence(imp)
    assert text.endswith(words) and "over 7 plants" in text
    assert "small error: pass; minor overshoot: fail" in text
