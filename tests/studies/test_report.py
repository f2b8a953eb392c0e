"""The study report: figures chosen by what a study varies, medians, summary.json, report.html.

Synthetic results tables stand in for the engine's (one row per run: run_id, index, the varied
fields by dotted path with dict values as JSON strings, seed, status, message, metrics with None
for failed runs, elapsed_s); the medians are recomputed here with numpy, independently of the
report's pandas code. One tiny study runs end to end through ``run_study``. The example study
files are checked to expand as documented, with common random numbers across controllers.
"""

from __future__ import annotations

import itertools
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from spacerobot.studies import StudySpec, expand, load_study, run_study
from spacerobot.studies import figures as rep_figures
from spacerobot.studies import summary as rep
from spacerobot.studies.report import STATUSES, write_study_outputs
from spacerobot.studies.spec import scenario_dict_of

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
METRICS = (
    "rms_z1_5_10", "max_abs_z1_after_5", "settling_time_5mm", "convergence_time_10pct", "iae_z1",
    "overshoot", "rms_tau", "max_abs_tau", "max_W1_fro", "max_W2_fro", "momentum_drift",
    "com_drift", "gamma_star_ls", "gamma_star_resid", "gamma_star_taud",
)  # fmt: skip
FAILURES = ("diverged", "singularity", "torque_limit", "nan")
PNG = b"\x89PNG\r\n\x1a\n"


def _cell(value: Any) -> Any:
    return json.dumps(value, sort_keys=True) if isinstance(value, dict | list) else value


def results(spec: StudySpec, *, failed: set[int] = frozenset(), seed: int = 0) -> pd.DataFrame:
    """A results table shaped like the engine's; runs whose index is in ``failed`` fail."""
    rng = np.random.default_rng(seed)
    points = list(itertools.product(*spec.grid.values())) or [()]
    rows = []
    for p, point in enumerate(points):
        for j in range((spec.random.samples or 1) * spec.replicates):
            i = len(rows)
            row: dict[str, Any] = {"run_id": f"r{i:07d}", "index": i}
            row.update({k: _cell(v) for k, v in zip(spec.grid, point, strict=True)})
            ok = i not in failed
            status = "success" if ok else FAILURES[i % len(FAILURES)]
            row.update(
                seed=1000 + j, status=status, message="finished" if ok else f"stopped ({status})"
            )
            row.update(
                {m: float((p + 1) * rng.lognormal(-4, 0.3)) if ok else None for m in METRICS}
            )
            rows.append({**row, "elapsed_s": 0.1})
    return pd.DataFrame.from_records(rows)


def written(out: Path) -> set[str]:
    names = {p.name for p in out.iterdir()}
    assert not [n for n in names if n.endswith(".tmp")]
    for name in names:
        if name.endswith(".png"):
            assert (out / name).read_bytes()[:8] == PNG
    return names


def summary_of(out: Path) -> dict[str, Any]:
    result: dict[str, Any] = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    return result


def medians(frame: pd.DataFrame, keys: list[str], metric: str) -> dict[tuple[Any, ...], float]:
    """numpy medians of the successful runs per group (NaN where none succeeded)."""
    out = {}
    for key, part in frame.groupby(keys, sort=False):
        ok = part[part["status"] == "success"][metric].to_numpy(dtype=float)
        out[key if isinstance(key, tuple) else (key,)] = float(np.median(ok)) if ok.size else np.nan
    return out


GRID2 = {"name": "g2", "replicates": 5, "overrides": {"t_final": 10.0},
         "grid": {"controller.k1": [1.0, 3.0, 10.0, 15.0], "controller.k2": [5.0, 50.0]}}  # fmt: skip


@pytest.fixture(scope="module", name="grid2")
def grid2_fixture(tmp_path_factory) -> tuple[Path, pd.DataFrame]:
    """The outputs of a 4 x 2 grid with 5 replicates, a few failed runs, and the cell
    (k1 = 10, k2 = 50) where every run fails (written once for the tests that read them)."""
    spec = StudySpec.model_validate(GRID2)
    frame = results(spec, failed={0, 7, 12, *range(25, 30)})
    frame.loc[7, "message"] = "stopped at t = 1.234 s: |z1| > 10 m <diverged>"
    out = tmp_path_factory.mktemp("grid2")
    write_study_outputs(out, spec, frame)
    return out, frame


def test_two_grid_fields_give_heatmaps_of_the_medians(grid2):
    out, frame = grid2
    names = written(out)
    heatmaps = {f"heatmap_{m}.png" for m in ("gamma_star_ls", "iae_z1", "rms_z1_5_10")}
    assert heatmaps | {"status.png", "distributions.png", "summary.json", "report.html"} == names
    summary = summary_of(out)
    for metric in ("gamma_star_ls", "iae_z1", "rms_z1_5_10"):
        h = summary["heatmaps"][metric]
        assert (h["x"], h["y"]) == ("controller.k1", "controller.k2")
        assert h["x_values"] == [1.0, 3.0, 10.0, 15.0] and h["y_values"] == [5.0, 50.0]
        expected = medians(frame, ["controller.k1", "controller.k2"], metric)
        for i, k2 in enumerate(h["y_values"]):
            for j, k1 in enumerate(h["x_values"]):
                want = expected[(k1, k2)]
                got = h["median"][i][j]
                assert got is None if np.isnan(want) else got == pytest.approx(want, rel=1e-12)
    assert summary["heatmaps"]["iae_z1"]["median"][1][2] is None
    assert summary["status_counts"]["success"] == 32 and summary["n_failed"] == 8


def test_the_heatmap_figure_shows_the_medians_in_display_units(tmp_path):
    spec = StudySpec.model_validate(GRID2)
    frame = results(spec, failed={3, 4})
    layout = rep._layout(spec, frame)
    f = rep._prepared(frame, layout)
    figures = {
        fig.name: fig.figure for fig in rep_figures._heatmaps(f, rep._stats(f, layout), layout)
    }
    image = figures["heatmap_iae_z1.png"].axes[0].images[0].get_array()
    expected = medians(frame, ["controller.k1", "controller.k2"], "iae_z1")
    want = [[expected[(k1, k2)] * 1e3 for k1 in (1.0, 3.0, 10.0, 15.0)] for k2 in (5.0, 50.0)]
    np.testing.assert_allclose(np.ma.filled(image, np.nan), want, rtol=1e-12)
    texts = [t.get_text() for t in figures["heatmap_iae_z1.png"].axes[0].texts]
    assert f"{want[0][0]:.3g}\n2 failed" in texts  # the cell of runs 0-4 has two failures


def test_one_numeric_grid_field_gives_median_and_iqr_lines(tmp_path):
    spec = StudySpec.model_validate(
        {"name": "g1", "replicates": 8, "grid": {"controller.k1": [1, 3, 10, 30]}}
    )
    frame = results(spec, failed={1, 9})
    write_study_outputs(tmp_path, spec, frame)
    assert {"lines.png", "distributions.png", "status.png"} <= written(tmp_path)
    assert not any(n.startswith(("heatmap", "comparison")) for n in written(tmp_path))
    groups = summary_of(tmp_path)["groups"]
    assert [g["fields"]["controller.k1"] for g in groups] == [1, 3, 10, 30]
    expected = medians(frame, ["controller.k1"], "rms_tau")
    for g in groups:
        assert g["median"]["rms_tau"] == pytest.approx(expected[(g["fields"]["controller.k1"],)])
        assert g["n_runs"] == 8


CONTROLLERS = [
    {"type": "cnn_l2"},
    {"type": "backstepping"},
    {"type": "pd", "kp": 300.0},
    {"type": "computed_torque"},
]


def test_a_categorical_field_gives_comparison_bars_and_boxes(tmp_path):
    spec = StudySpec.model_validate(
        {"name": "cmp", "replicates": 6, "grid": {"controller": CONTROLLERS}}
    )
    frame = results(spec, failed={2, 13, 14})
    frame.loc[frame["controller"] == _cell(CONTROLLERS[2]), "gamma_star_ls"] = None  # no networks
    write_study_outputs(tmp_path, spec, frame)
    assert {"comparison_bars.png", "comparison_box.png", "distributions.png"} <= written(tmp_path)
    assert "lines.png" not in written(tmp_path)
    summary = summary_of(tmp_path)
    assert [g["label"] for g in summary["groups"]] == [
        "cnn_l2",
        "backstepping",
        "pd (kp=300)",
        "computed_torque",
    ]
    assert [g["fields"]["controller"] for g in summary["groups"]] == CONTROLLERS
    assert [g["n_runs"] - g["status_counts"].get("success", 0) for g in summary["groups"]] == [
        1,
        0,
        2,
        0,
    ]
    assert summary["groups"][2]["median"]["gamma_star_ls"] is None
    assert summary["groups"][2]["n_values"]["gamma_star_ls"] == 0
    expected = medians(frame, ["controller"], "max_abs_tau")
    for g, c in zip(summary["groups"], CONTROLLERS, strict=True):
        assert g["median"]["max_abs_tau"] == pytest.approx(expected[(_cell(c),)])


def test_a_monte_carlo_gives_distributions_and_status_counts(tmp_path):
    spec = StudySpec.model_validate({"name": "mc", "replicates": 60})
    failed = {3, 10, 11, 40, 59}
    frame = results(spec, failed=failed)
    write_study_outputs(tmp_path, spec, frame)
    assert written(tmp_path) == {"status.png", "distributions.png", "summary.json", "report.html"}
    summary = summary_of(tmp_path)
    counts = frame["status"].value_counts().to_dict()
    assert summary["status_counts"] == {s: counts.get(s, 0) for s in STATUSES}
    assert summary["n_runs"] == 60 and summary["n_failed"] == len(failed)
    ok = frame.loc[frame["status"] == "success", "iae_z1"].to_numpy(dtype=float)
    assert summary["overall"]["median"]["iae_z1"] == pytest.approx(np.median(ok))
    assert summary["groups"][0]["label"] == "all runs"


def test_numeric_random_fields_give_scatter_plots(tmp_path):
    spec = StudySpec.model_validate(
        {
            "name": "rnd",
            "random": {
                "samples": 30,
                "controller.k1": {"dist": "uniform", "low": 1.0, "high": 20.0},
            },
        }
    )
    frame = results(spec, failed={4})
    frame.insert(2, "controller.k1", np.linspace(1.0, 20.0, len(frame)))
    write_study_outputs(tmp_path, spec, frame)
    assert {"random_scatter.png", "distributions.png"} <= written(tmp_path)
    assert summary_of(tmp_path)["random"] == ["controller.k1"]


def test_report_html_is_self_contained_with_the_tables(grid2):
    out, _ = grid2
    page = (out / "report.html").read_text(encoding="utf-8")
    sources = re.findall(r"src='([^']*)'", page)
    assert len(sources) == 5 and all(s.startswith("data:image/png;base64,") for s in sources)
    assert "http" not in page.replace("data:image", "")
    assert "<td>controller.k1</td><td>grid</td><td>1, 3, 10, 15</td>" in page
    assert "<td>t_final</td><td>10.0</td>" in page
    assert "Failed runs (8)" in page and "r0000007" in page and "r0000029" in page
    assert "|z1| &gt; 10 m &lt;diverged&gt;" in page  # messages are escaped
    # (head + rows) of: what varies (2 fields, replicates), overrides, grid points, failures
    assert page.count("<tr>") == (1 + 3) + (1 + 1) + (1 + 8) + (1 + 8)


def test_every_run_failed_without_metric_columns(tmp_path):
    """All runs invalid: the engine's table then has no metric columns at all."""
    spec = StudySpec.model_validate(
        {"name": "bad", "replicates": 2, "grid": {"controller.k1": [1.0, 2.0], "dt": [1e-3, 2e-3]}}
    )
    frame = results(spec).drop(columns=list(METRICS))
    frame["status"], frame["message"] = "invalid", "reference: leaves the reachable workspace"
    write_study_outputs(tmp_path, spec, frame)
    assert {"status.png", "heatmap_iae_z1.png", "report.html"} <= written(tmp_path)
    summary = summary_of(tmp_path)
    assert summary["status_counts"]["invalid"] == 8 and summary["n_failed"] == 8
    assert summary["heatmaps"]["gamma_star_ls"]["median"] == [[None, None], [None, None]]


def test_outputs_are_replaced_on_a_second_write(tmp_path):
    spec = StudySpec.model_validate({"name": "one"})
    write_study_outputs(tmp_path, spec, results(spec))
    assert summary_of(tmp_path)["n_failed"] == 0
    write_study_outputs(tmp_path, spec, results(spec, failed={0}))
    assert summary_of(tmp_path)["n_failed"] == 1
    assert written(tmp_path) == {"status.png", "summary.json", "report.html"}


def _examples(name: str) -> tuple[StudySpec, dict[str, Any], list[Any]]:
    spec, base = load_study(EXAMPLES / f"study_{name}.toml")
    return spec, base, expand(spec, base)


def test_the_k1_k2_grid_example_is_the_papers_gains():
    spec, base, runs = _examples("k1_k2_grid")
    assert len(runs) == 8 and spec.replicates == 1
    pairs = [(r.params["controller.k1"], r.params["controller.k2"]) for r in runs]
    assert pairs == list(itertools.product([1.0, 3.0, 10.0, 15.0], [5.0, 50.0]))
    assert base["name"] == "C1" and base["true_robot"]["uncertainty"] == "paper"


def test_the_disturbance_example_sets_the_amplitude_through_the_dotted_list_path():
    _, base, runs = _examples("mc_disturbance")
    assert len(runs) == 3 * 50 and base["t_final"] == 10.0
    for run in runs[::50]:
        d = scenario_dict_of(base, run, validate=True)
        amplitude = run.params["disturbance.0.amplitude"]
        assert d["disturbance"] == [{"type": "paper", "amplitude": amplitude, "frequency": 2.0}]
        assert d["true_robot"] == {"uncertainty": "random", "delta": 0.3, "seed": run.seed}
    assert [r.params["disturbance.0.amplitude"] for r in runs[::50]] == [0.01, 1.0, 5.0]


def test_the_controller_comparison_uses_common_random_numbers():
    _, base, runs = _examples("controller_comparison")
    assert len(runs) == 4 * 200 and base["disturbance"] == [{"type": "visible"}]
    table = pd.DataFrame({"controller": [r.params["controller"]["type"] for r in runs],
                          "position": [r.index % 200 for r in runs], "seed": [r.seed for r in runs]})  # fmt: skip
    seeds = table.pivot(index="position", columns="controller", values="seed")
    assert list(seeds.columns) == sorted(["cnn_l2", "backstepping", "pd", "computed_torque"])
    assert (seeds.nunique(axis=1) == 1).all()  # draw j: the same seed for every controller
    assert seeds["cnn_l2"].is_unique  # and 200 different draws
    d = scenario_dict_of(base, runs[-1], validate=True)
    assert (
        d["controller"] == {"type": "computed_torque"} and d["true_robot"]["seed"] == runs[199].seed
    )


def test_a_tiny_study_runs_end_to_end_into_a_report(write_study, tmp_path):
    path = write_study({
        "name": "tiny", "base": "C1", "seed": 7, "replicates": 2,
        "overrides": {"t_final": 0.5, "true_robot.uncertainty": "random"},
        "grid": {"controller.k1": [5.0, 10.0]},
    })  # fmt: skip
    out = tmp_path / "out"
    frame = run_study(path, out, workers=1, progress=False)
    assert len(frame) == 4
    assert {
        "report.html",
        "summary.json",
        "status.png",
        "lines.png",
        "distributions.png",
    } <= written(out)
    summary = summary_of(out)
    assert summary["n_runs"] == 4 and sum(summary["status_counts"].values()) == 4
    assert [g["fields"]["controller.k1"] for g in summary["groups"]] == [5.0, 10.0]
    assert "Study tiny" in (out / "report.html").read_text(encoding="utf-8")


def test_a_study_sweeping_the_delay_runs_and_reports(write_study, tmp_path):
    """Issue 16: ``sampling.delay`` over 4 values x 8 plants (the shipped study_delay.toml's
    grid and replicates, shortened to 1 s) runs and reports, each run at its own delay."""
    spec, _ = load_study(EXAMPLES / "study_delay.toml")
    delays = spec.grid["sampling.delay"]
    assert len(delays) == 4 and spec.replicates == 8
    path = write_study({
        "name": "delay", "base": str(EXAMPLES / "sampled_C1.toml"), "seed": 2015,
        "replicates": spec.replicates,
        "overrides": {"t_final": 1.0, "true_robot.uncertainty": "random"},
        "grid": {"sampling.delay": list(delays)},
    })  # fmt: skip
    out = tmp_path / "out"
    frame = run_study(path, out, workers=1, progress=False)
    assert len(frame) == 32 and set(frame["status"]) == {"success"}
    assert sorted(set(frame["sampling.delay"])) == sorted(delays)
    summary = summary_of(out)
    assert [g["fields"]["sampling.delay"] for g in summary["groups"]] == list(delays)
    assert "sampling.delay" in (out / "report.html").read_text(encoding="utf-8")
    # the delay reached the runs: the rms torque differs between the delays of one plant
    rms = frame.pivot_table(index=frame["index"] % 8, columns="sampling.delay", values="rms_tau")
    assert (rms.nunique(axis=1) == 4).all()


def _paired_frame(spec: StudySpec, factors: dict[str, float], offsets: dict[str, float]):
    """Draw j has a base value shared by every level (its plant): rms = base_j x factor of the
    level, iae = base_j + offset of the level; other metrics independent noise."""
    frame = results(spec, seed=4)
    n = spec.replicates
    base = np.random.default_rng(9).lognormal(-6, 0.5, n)
    draw = frame["index"].to_numpy() % n
    levels = frame["controller"].map(lambda v: json.loads(v)["type"])
    frame["rms_z1_5_10"] = base[draw] * levels.map(factors).to_numpy()
    frame["iae_z1"] = base[draw] + levels.map(offsets).to_numpy()
    return frame


def test_a_categorical_field_gives_paired_differences_to_its_first_level(tmp_path):
    """Paired by draw: the difference is exact where the level only shifts the draw's value,
    and a failed run drops its draw from that level's pairs."""
    spec = StudySpec.model_validate(
        {"name": "cmp", "replicates": 15, "grid": {"controller": CONTROLLERS}}
    )
    factors = {"cnn_l2": 1.0, "backstepping": 3.0, "pd": 0.5, "computed_torque": 1.0}
    offsets = {"cnn_l2": 0.0, "backstepping": 0.01, "pd": -0.002, "computed_torque": 0.0}
    frame = _paired_frame(spec, factors, offsets)
    frame.loc[frame["index"] == 15 + 4, "status"] = "diverged"  # backstepping, draw 4
    write_study_outputs(tmp_path, spec, frame)
    paired = summary_of(tmp_path)["paired"]
    by = {(r["level"]["type"], r["metric"]): r for r in paired}
    assert {r["reference"]["type"] for r in paired} == {"cnn_l2"}
    assert {r["level"]["type"] for r in paired} == {"backstepping", "pd", "computed_torque"}
    # a pure offset: every draw's difference is the offset, so is the interval
    pd_iae = by[("pd", "iae_z1")]
    assert pd_iae["median_difference"] == pytest.approx(-0.002, abs=1e-15)
    assert pd_iae["ci95"] == pytest.approx([-0.002, -0.002], abs=1e-15) and pd_iae["n"] == 15
    # a factor: the differences are (factor - 1) base_j, recomputed here with numpy
    n = spec.replicates
    base = frame["rms_z1_5_10"].to_numpy()[:n]  # the reference level's runs are draws 0..n-1
    bs = by[("backstepping", "rms_z1_5_10")]
    kept = np.delete(2.0 * base, 4)
    assert bs["n"] == 14 and bs["n_dropped"] == 1
    assert bs["median_difference"] == pytest.approx(float(np.median(kept)))
    assert kept.min() <= bs["ci95"][0] <= bs["median_difference"] <= bs["ci95"][1] <= kept.max()
    ct = by[("computed_torque", "rms_z1_5_10")]
    assert ct["median_difference"] == 0.0 and ct["ci95"] == [0.0, 0.0]
    page = (tmp_path / "report.html").read_text()
    assert "Paired differences to the reference level" in page


def test_paired_differences_are_taken_at_each_value_of_the_other_grid_fields(tmp_path):
    spec = StudySpec.model_validate(
        {"name": "cmp2", "replicates": 5,
         "grid": {"controller": CONTROLLERS[:2], "controller_gain": [1.0, 2.0]}}
    )  # fmt: skip
    frame = results(spec, seed=2)
    write_study_outputs(tmp_path, spec, frame)
    paired = summary_of(tmp_path)["paired"]
    ats = {r["at"]["controller_gain"] for r in paired if r["metric"] == "iae_z1"}
    assert ats == {1.0, 2.0}
    for r in paired:
        if r["metric"] != "iae_z1":
            continue
        sel = frame[frame["controller_gain"] == r["at"]["controller_gain"]]
        a = sel[sel["controller"] == _cell(CONTROLLERS[1])]["iae_z1"].to_numpy()
        b = sel[sel["controller"] == _cell(CONTROLLERS[0])]["iae_z1"].to_numpy()
        assert r["median_difference"] == pytest.approx(float(np.median(a - b)))


def test_no_categorical_field_gives_no_paired_differences(grid2):
    assert summary_of(grid2[0])["paired"] == []
