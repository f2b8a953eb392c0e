"""Bad study and tuning files: one line naming the field and the fix, exit 2, nothing written.

Issue 10, defect classes of the studies: a study too large is refused from the lengths of its
lists before anything is built (1); fields of the wrong type, booleans where numbers belong,
bases that are folders or binary files, random ranges that overflow the sampler, tuned fields
through a number or 1500 tables deep (4); and objectives or constraints that name no metric (5). Every file is
written here; each is run through the CLI in-process (``spacerobot study|tune FILE --out DIR``).
"""

from __future__ import annotations

import math
import tracemalloc

import pytest
import tomli_w

from spacerobot import circle_scenario, simulate
from spacerobot.analysis.metrics import METRIC_KEYS
from spacerobot.config import InputError
from spacerobot.simulation.result import metric_names as run_metric_names
from spacerobot.studies.spec import MAX_RUNS, load_study, run_count
from spacerobot.studies.tune import MAX_EVALUATIONS, MAX_PARAMETERS, load_tune, metric_names

METRIC_NAMES = tuple(n for n in run_metric_names("planar") if n != "status")
SPATIAL_METRIC_NAMES = tuple(n for n in run_metric_names("spatial") if n != "status")
HUGE = 1.7e308  # near the largest double: high - low overflows
DEEP = ".".join(["a"] * 1500)  # a dotted field 1500 tables deep (RecursionError once)
TOO_DEEP = "a field of 1500 dotted parts is too deep (at most 32)"


@pytest.fixture(name="files")
def files_fixture(tmp_path):
    """``files(table, name)``: a TOML file in tmp_path; also a folder and a binary file."""
    (tmp_path / "a_folder").mkdir()
    (tmp_path / "binary.toml").write_bytes(bytes(range(256)) * 4)

    def write(table, name="file.toml"):
        path = tmp_path / name
        path.write_text(tomli_w.dumps(table), encoding="utf-8")
        return path

    return write


def _refused(cli, one_line_error, command, path, *needles):
    out = path.parent / "out"
    line = one_line_error(cli(command, path, "--out", out, "--workers", "1", "--no-progress"),
                          str(path), *needles)  # fmt: skip
    assert not out.exists(), "bad input wrote its results folder"
    return line


# --------------------------------------------------------------------------- class 1: size


def test_a_huge_grid_is_refused_from_its_lengths_before_it_is_built(files, cli, one_line_error):
    """Five lists of 100 values (100**5 = 1e10 runs) in a file of under 4 KB: refused with the
    count and the limit, and without building the grid (the peak of traced memory stays far
    below the gigabytes 1e10 points would need)."""
    grid = {f"controller.{k}": list(range(1, 101))
            for k in ("k1", "k2", "eta1", "eta2", "rho1")}  # fmt: skip
    path = files({"base": "C1", "grid": grid})
    assert path.stat().st_size <= 4096  # a 4 KB file
    tracemalloc.start()
    try:
        with pytest.raises(InputError):
            load_study(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20e6, f"{peak / 1e6:.0f} MB traced while refusing the study"
    line = _refused(cli, one_line_error, "study", path, "grid:", "10,000,000,000 runs",
                    f"{MAX_RUNS:,}")  # fmt: skip
    assert "split the study" in line


def test_run_count_multiplies_every_list(files):
    table = {"base": "C1", "replicates": 3, "grid": {"controller.k1": [1.0, 2.0]},
             "zip": {"controller.k2": [5.0, 6.0, 7.0], "controller.eta1": [0.1, 0.2, 0.3]},
             "random": {"samples": 4, "controller.rho1": {"dist": "uniform", "low": 1.0, "high": 3.0}}}  # fmt: skip
    spec, _ = load_study(files(table))
    assert run_count(spec) == 2 * 3 * 4 * 3


def test_the_run_limit_counts_samples_and_replicates(files, cli, one_line_error):
    table = {"base": "C1", "replicates": 1_000_000, "grid": {"controller.k1": [1.0] * 11}}
    _refused(cli, one_line_error, "study", files(table), "11,000,000 runs")


def _tune(parameters, **top):
    return {"base": "C1", "overrides": {"t_final": 0.2}, **top, "parameters": parameters}


def test_tune_search_size_is_bounded(files, cli, one_line_error):
    many = {f"controller.k{i}": {"low": 1.0, "high": 2.0} for i in range(MAX_PARAMETERS + 1)}
    _refused(cli, one_line_error, "tune", files(_tune(many)), "parameters:", "too many")
    ten = {f"controller.k{i}": {"low": 1.0, "high": 2.0} for i in range(10)}
    table = _tune(ten, generations=1000, population=100)  # 100 x 10 x 1001 evaluations
    assert 100 * 10 * 1001 > MAX_EVALUATIONS
    _refused(cli, one_line_error, "tune", files(table), "generations:", "1,001,000 evaluations")


# --------------------------------------------------------------------------- class 4: fields

DIST = {"dist": "uniform", "low": 1.0, "high": 20.0}

BAD_STUDIES = {
    "grid value a number": ({"grid": {"controller.k1": 3.0}}, "grid.controller.k1"),
    "zip value a number": ({"zip": {"controller.k1": 3.0}}, "zip.controller.k1"),
    "random field a number": ({"random": {"samples": 2, "controller.k1": 3.0}}, "random.controller.k1"),
    "overrides a number": ({"overrides": 3.0}, "overrides"),
    "empty zip list": ({"zip": {"controller.k1": []}}, "zip.controller.k1: needs at least one value"),
    "override through a number": ({"overrides": {"controller.k1.x": 1.0}}, "overrides.controller.k1.x"),
    "grid through a number": ({"grid": {"controller.k1.x": [1.0]}}, "grid.controller.k1.x"),
    "base a folder": ({"base": "a_folder"}, "is a folder"),
    "base a binary file": ({"base": "binary.toml"}, "is a binary file"),
    "uniform over +-1.7e308": ({"random": {"samples": 2, "controller.k1": {**DIST, "low": -HUGE, "high": HUGE}}}, "random.controller.k1: low"),
    "loguniform to 1.7e308": ({"random": {"samples": 2, "controller.k1": {**DIST, "dist": "loguniform", "high": HUGE}}}, "random.controller.k1: high"),
    "normal of std 1.7e308": ({"random": {"samples": 2, "controller.k1": {"dist": "normal", "mean": 1.0, "std": HUGE}}}, "random.controller.k1: std"),
    "seed true": ({"seed": True}, "seed"),
    "replicates true": ({"replicates": True}, "replicates"),
    "replicates 2.0": ({"replicates": 2.0}, "replicates"),
    "samples true": ({"random": {"samples": True, "controller.k1": DIST}}, "random.samples"),
    "low true": ({"random": {"samples": 2, "controller.k1": {**DIST, "low": True}}}, "random.controller.k1: low"),
    "std false": ({"random": {"samples": 2, "controller.k1": {"dist": "normal", "mean": 1.0, "std": False}}}, "std"),
    "grid value true": ({"grid": {"controller.k1": [10.0, True]}}, "controller.k1"),
    "seed 3.0": ({"seed": 3.0}, "seed"),
    "override 1500 parts deep": ({"overrides": {DEEP: 1.0}}, f"overrides.{DEEP[:57]}...: {TOO_DEEP}"),
    "grid field 1500 parts deep": ({"grid": {DEEP: [1.0]}}, f"grid.{DEEP[:57]}...: {TOO_DEEP}"),
    # issue 19: a table or list of the scenario overridden by a number (was a TypeError)
    "disturbance overridden by a number": ({"overrides": {"disturbance": 5}}, "disturbance: input should be a valid list"),
    "true_robot overridden by a number": ({"overrides": {"true_robot": 5}}, "true_robot: input should be"),
    "disturbance term a number": ({"overrides": {"disturbance": [5]}}, "disturbance[0]"),
    "disturbance a number in the grid": ({"grid": {"disturbance": [5]}}, "disturbance: input should be a valid list"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD_STUDIES))
def test_bad_study_fields_are_one_line(case, files, cli, one_line_error):
    table, field = BAD_STUDIES[case]
    _refused(cli, one_line_error, "study", files({"base": "C1", **table}), field)


K1 = {"low": 1.0, "high": 20.0}
BAD_TUNES = {
    "disturbance overridden by a number": (_tune({"controller.k1": K1}, overrides={"disturbance": 5}), "disturbance: input should be a valid list"),
    "parameter through a number": (_tune({"controller.k1.x": K1}), "parameters.controller.k1.x: controller.k1 is not a table"),
    "unknown parameter": (_tune({"controller.kk": K1}), "controller.kk: unknown key"),
    "an end outside the field's range": (_tune({"controller.k1": {"low": -5.0, "high": 20.0}}), "controller.k1.low = -5.0"),
    "parameters a number": ({"base": "C1", "parameters": 3}, "parameters"),
    "parameter range +-1.7e308": (_tune({"controller.k1": {"low": -HUGE, "high": HUGE}}), "parameters.controller.k1.low"),
    "low true": (_tune({"controller.k1": {"low": True, "high": 20.0}}), "parameters.controller.k1.low"),
    "log 1": (_tune({"controller.k1": {**K1, "log": 1}}), "parameters.controller.k1.log"),
    "seed true": (_tune({"controller.k1": K1}, seed=True), "seed"),
    "seed above 2**32": (_tune({"controller.k1": K1}, seed=2**32), "seed"),
    "generations true": (_tune({"controller.k1": K1}, generations=True), "generations"),
    "population 2.5": (_tune({"controller.k1": K1}, population=2.5), "population"),
    "q2 range of booleans": (_tune({"controller.k1": K1}, constraints={"q2_range_deg": [True, 90.0]}), "constraints.q2_range_deg[0]"),
    "q2 range reversed": (_tune({"controller.k1": K1}, constraints={"q2_range_deg": [146.0, 70.0]}), "constraints.q2_range_deg: needs low < high"),
    "q2 range of 1e300 degrees": (_tune({"controller.k1": K1}, constraints={"q2_range_deg": [-1e300, 1e300]}), "constraints.q2_range_deg[0]"),
    "constraint bound true": (_tune({"controller.k1": K1}, constraints={"max_abs_tau": True}), "constraints.max_abs_tau"),
    "base a folder": (_tune({"controller.k1": K1}, base="a_folder"), "is a folder"),
    "base a binary file": (_tune({"controller.k1": K1}, base="binary.toml"), "is a binary file"),
    "parameter 1500 parts deep": (_tune({DEEP: K1}), f"parameters.{DEEP[:57]}...: {TOO_DEEP}"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD_TUNES))
def test_bad_tune_fields_are_one_line(case, files, cli, one_line_error):
    table, field = BAD_TUNES[case]
    _refused(cli, one_line_error, "tune", files(table), field)


def test_an_unreadable_tune_file_is_one_line(tmp_path, cli, one_line_error):
    (tmp_path / "folder.toml").mkdir()
    (tmp_path / "binary.toml").write_bytes(b"\xff\xfe\x00" * 100)
    for path, needle in ((tmp_path / "folder.toml", "is a folder"),
                         (tmp_path / "binary.toml", "not UTF-8")):  # fmt: skip
        _refused(cli, one_line_error, "tune", path, needle)


def test_strict_fields_still_take_integers_for_numbers(files):
    """``low = 1`` is a number (TOML integers are fine); only booleans and text are refused."""
    spec, _ = load_tune(files(_tune({"controller.k1": {"low": 1, "high": 20}})))
    assert spec.parameters["controller.k1"].low == 1.0
    table = {"base": "C1", "random": {"samples": 2, "controller.k1": {**DIST, "low": 1}}}
    assert load_study(files(table, "study.toml"))[0].random.fields()["controller.k1"].low == 1.0


# --------------------------------------------------------------------------- class 5: metrics


def test_a_misspelt_constraint_is_refused_with_a_suggestion(files, cli, one_line_error):
    table = _tune({"controller.k1": K1}, constraints={"max_abs_taux": 30.0})
    line = _refused(cli, one_line_error, "tune", files(table), "constraints.max_abs_taux",
                    "unknown metric 'max_abs_taux'", "did you mean 'max_abs_tau'?")  # fmt: skip
    assert all(name in line for name in METRIC_NAMES)


def test_a_misspelt_constraint_option_is_suggested_too(files, cli, one_line_error):
    table = _tune({"controller.k1": K1}, constraints={"theorem_4": "corrected"})
    _refused(cli, one_line_error, "tune", files(table), "did you mean 'theorem4'?")


def test_a_misspelt_objective_is_refused_with_a_suggestion(files, cli, one_line_error):
    table = _tune({"controller.k1": K1}, objective="iae_z")
    _refused(cli, one_line_error, "tune", files(table), "objective: unknown metric 'iae_z'",
             "did you mean 'iae_z1'?")  # fmt: skip


def test_planar_metric_names_are_what_a_run_produces(files):
    """The list tuning checks against is the simulator's: a short planar run's metrics."""
    from spacerobot.config import scenario_from_dict

    scenario = scenario_from_dict({"t_final": 0.2})
    metrics = simulate(scenario).metrics
    assert set(metrics) - {"status"} == set(METRIC_NAMES)
    assert set(METRIC_KEYS) <= set(METRIC_NAMES)
    spec, base = load_tune(files(_tune({"controller.k1": K1}, objective="gamma_star_ls")))
    assert metric_names(base) == METRIC_NAMES and spec.objective == "gamma_star_ls"


def test_spatial_metric_names_are_what_a_run_produces():
    result = simulate(circle_scenario(t_final=0.05))
    assert set(result.metrics) - {"status"} == set(SPATIAL_METRIC_NAMES)
    assert metric_names({"kind": "spatial"}) == SPATIAL_METRIC_NAMES
    assert math.isfinite(result.metrics["quaternion_norm_drift"])
