"""The studies engine: expansion, seeds, failed runs, determinism, bad input, the CLI.

Reference values: the seeds are ``numpy.random.SeedSequence(seed).spawn(n_draws)`` computed
here independently of ``spacerobot.studies.spec``; the random fields are drawn here from
``numpy.random.default_rng(child)`` in the order the study lists them. The failure cases come
from the paper circle: |det J_G0| starts at 0.433 and falls to about 0.26 near t = 5 s (first
below 0.4 at t = 4.37 s), and the C1 torques reach several N m in the first step.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import tomli_w

from spacerobot.cli import main
from spacerobot.config import InputError
from spacerobot.studies import expand, load_study, run_study
from spacerobot.studies.spec import scenario_dict_of

K1 = [1.0, 3.0]
K2 = [5.0, 50.0, 500.0]
DELTA = {"dist": "uniform", "low": 0.1, "high": 0.3}
ETA1 = {"dist": "normal", "mean": 10.0, "std": 1.0}


def _crossed(seed: int = 2015) -> dict:
    """grid 2 x 3, 2 random samples of two fields, 3 replicates: 36 runs."""
    return {
        "name": "crossed",
        "base": "C1",
        "seed": seed,
        "replicates": 3,
        "grid": {"controller.k1": K1, "controller.k2": K2},
        "random": {"samples": 2, "true_robot.delta": DELTA, "controller.eta1": ETA1},
    }


def _small(replicates: int = 3, t_final: float = 1.0) -> dict:
    """A Monte Carlo over plant uncertainty at two gains: 2 x replicates runs of t_final s."""
    return {
        "name": "small",
        "base": "C1",
        "seed": 11,
        "replicates": replicates,
        "overrides": {"t_final": t_final, "true_robot.uncertainty": "random"},
        "grid": {"controller.k1": [5.0, 10.0]},
    }


# --------------------------------------------------------------------------- expansion


def test_expand_counts_and_order(write_study):
    spec, base = load_study(write_study(_crossed()))
    runs = expand(spec, base)
    assert len(runs) == 2 * 3 * 2 * 3
    assert [r.index for r in runs] == list(range(36))
    assert [r.run_id for r in runs] == [f"r{i:07d}" for i in range(36)]
    for i, run in enumerate(runs):  # grid (first key outermost), then samples x replicates
        assert run.params["controller.k1"] == K1[i // 18]
        assert run.params["controller.k2"] == K2[(i // 6) % 3]
        assert set(run.params) == {
            "controller.k1",
            "controller.k2",
            "true_robot.delta",
            "controller.eta1",
        }
    assert expand(spec, base) == runs  # a fixed order


def test_zip_varies_fields_together_crossed_with_grid(write_study):
    table = {"base": "C1", "replicates": 2, "grid": {"controller.k1": K1},
             "zip": {"controller.k2": [5.0, 50.0, 500.0], "controller.eta1": [0.1, 0.2, 0.3]}}  # fmt: skip
    spec, base = load_study(write_study(table))
    runs = expand(spec, base)
    assert len(runs) == 2 * 3 * 2
    pairs = [
        (r.params["controller.k1"], r.params["controller.k2"], r.params["controller.eta1"])
        for r in runs
    ]
    assert pairs[:6] == [(1.0, 5.0, 0.1)] * 2 + [(1.0, 50.0, 0.2)] * 2 + [(1.0, 500.0, 0.3)] * 2
    assert pairs[6:] == [(3.0, k2, e) for _, k2, e in pairs[:6]]


def test_seeds_are_spawned_and_shared_across_grid_points(write_study):
    """Common random numbers: draw j has the seed of child j at every grid point."""
    spec, base = load_study(write_study(_crossed(seed=2015)))
    runs = expand(spec, base)
    children = np.random.SeedSequence(2015).spawn(2 * 3)
    expected = [int(c.generate_state(1, dtype=np.uint32)[0]) for c in children]
    assert [r.seed for r in runs] == expected * 6
    assert len(set(expected)) == 6
    for j in range(6):
        draws = [
            {k: r.params[k] for k in ("true_robot.delta", "controller.eta1")} for r in runs[j::6]
        ]
        assert all(d == draws[0] for d in draws)


def test_random_fields_are_drawn_from_the_run_seed(write_study):
    spec, base = load_study(write_study(_crossed(seed=7)))
    runs = expand(spec, base)
    for j, child in enumerate(np.random.SeedSequence(7).spawn(6)):
        rng = np.random.default_rng(child)  # fields in the order the study lists them
        assert runs[j].params["true_robot.delta"] == rng.uniform(0.1, 0.3)
        assert runs[j].params["controller.eta1"] == rng.normal(10.0, 1.0)
    again = expand(*load_study(write_study(_crossed(seed=7), name="again.toml")))
    assert [r.params for r in again] == [r.params for r in runs]
    other = expand(*load_study(write_study(_crossed(seed=8), name="other.toml")))
    assert [r.params for r in other] != [r.params for r in runs]


def test_distributions_stay_in_their_support(write_study):
    table = {"base": "C1", "random": {"samples": 200,
             "controller.k1": {"dist": "loguniform", "low": 1.0, "high": 20.0},
             "controller.order": {"dist": "choice", "values": [2, 3, 4]}}}  # fmt: skip
    runs = expand(*load_study(write_study(table)))
    k1 = np.array([r.params["controller.k1"] for r in runs])
    assert np.all((k1 >= 1.0) & (k1 < 20.0))
    assert np.median(k1) == pytest.approx(np.sqrt(20.0), rel=0.2)  # log-uniform: median sqrt(lo hi)
    assert {r.params["controller.order"] for r in runs} == {2, 3, 4}


def test_run_seed_reaches_the_plant_and_the_noise(write_study, scenario_file):
    spec, base = load_study(write_study({"base": scenario_file.name, "replicates": 2}))
    runs = expand(spec, base)
    for run in runs:
        d = scenario_dict_of(base, run, validate=True)
        assert d["true_robot"]["seed"] == run.seed
        assert d["disturbance"][1]["seed"] == run.seed
        assert "seed" not in d["disturbance"][0]  # the paper's tau_d has no seed
    assert base["disturbance"][1].get("seed") is None  # the base is not modified


def test_seed_set_in_overrides_is_kept(write_study):
    """The module docstring: the run seed goes into true_robot.seed 'unless the study sets it'."""
    table = {
        "base": "C1",
        "replicates": 2,
        "overrides": {"true_robot.uncertainty": "random", "true_robot.seed": 5},
    }
    spec, base = load_study(write_study(table))
    assert [scenario_dict_of(base, r)["true_robot"]["seed"] for r in expand(spec, base)] == [5, 5]


def test_seeds_set_by_the_base_or_a_grid_are_kept(write_study, scenario_file):
    scenario = tomllib.loads(scenario_file.read_text(encoding="utf-8"))
    scenario["disturbance"][1]["seed"] = 9
    scenario_file.write_text(tomli_w.dumps(scenario), encoding="utf-8")
    table = {"base": scenario_file.name, "replicates": 2, "grid": {"true_robot.seed": [1, 2]}}
    spec, base = load_study(write_study(table))
    dicts = [scenario_dict_of(base, r, validate=True) for r in expand(spec, base)]
    assert [d["true_robot"]["seed"] for d in dicts] == [1, 1, 2, 2]
    assert [d["disturbance"][1]["seed"] for d in dicts] == [9, 9, 9, 9]


# --------------------------------------------------------------------------- failed runs


def test_failed_runs_are_stored_with_their_status(write_study, stored_rows, tmp_path):
    """A singularity and an aborting torque limit are rows of the table; the study completes."""
    table = {
        "name": "failures", "base": "C1", "overrides": {"t_final": 4.6},
        "zip": {
            "limits.singularity_threshold": [1e-3, 0.4, 1e-3],
            "limits.torque_limit": [1e3, 1e3, 0.5],
            "limits.torque_limit_mode": ["saturate", "saturate", "abort"],
        },
    }  # fmt: skip
    out = tmp_path / "out"
    frame = run_study(write_study(table), out, workers=1, progress=False)
    assert list(frame["status"]) == ["success", "singularity", "torque_limit"]
    assert frame["message"][0] == "finished at t = 4.600 s"
    assert "|det J_G0| fell below 0.4" in frame["message"][1]
    assert (
        frame["message"][2] == "stopped at t = 0.000 s: a joint torque exceeded the limit 0.5 N m"
    )
    assert 4.3 < frame["final_time"][1] < 4.5  # first below 0.4 at t = 4.37 s
    assert [(r[1], r[2]) for r in stored_rows(out / "store.sqlite")] == list(
        zip(frame["status"], frame["message"], strict=True)
    )
    params = ["limits.singularity_threshold", "limits.torque_limit", "limits.torque_limit_mode"]
    assert list(frame.columns[:7]) == ["run_id", "index", *params, "seed", "status"]
    assert frame.columns[7] == "message" and frame.columns[-1] == "elapsed_s"
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet"), frame)


def test_an_invalid_random_draw_is_a_row_not_an_error(write_study, tmp_path):
    """Only the first draw is validated up front; a later out-of-range draw is status 'invalid'."""
    # seed 1: the choices of the four draws are values[0, 1, 0, 0]
    table = {"base": "C1", "seed": 1, "overrides": {"t_final": 0.5, "true_robot.uncertainty": "random"},
             "random": {"samples": 4, "true_robot.delta": {"dist": "choice", "values": [0.3, 1.5]}}}  # fmt: skip
    frame = run_study(write_study(table), tmp_path / "out", workers=1, progress=False)
    assert list(frame["status"]) == ["success", "invalid", "success", "success"]
    assert "true_robot.delta" in frame["message"][1]
    assert "\n" not in frame["message"][1]


# --------------------------------------------------------------------------- determinism


def test_results_do_not_depend_on_the_number_of_workers(write_study, assert_same_results, tmp_path):
    study = write_study(_small(replicates=4))
    one = run_study(study, tmp_path / "w1", workers=1, progress=False)
    two = run_study(study, tmp_path / "w2", workers=2, progress=False)
    assert len(one) == 8 and set(one["status"]) == {"success"}
    assert one["rms_tau"].nunique() == 8  # every run differs (gains or plant)
    assert_same_results(two, one)
    assert_same_results(pd.read_parquet(tmp_path / "w2" / "results.parquet"), one)


def test_inline_base_table_equals_the_scenario_file(
    write_study, scenario_file, assert_same_results, tmp_path
):
    inline = tomllib.loads(scenario_file.read_text(encoding="utf-8"))
    by_file = run_study(
        write_study({"base": scenario_file.name, "replicates": 2}, "a.toml"),
        tmp_path / "a",
        workers=1,
        progress=False,
    )
    by_table = run_study(
        write_study({"base": inline, "replicates": 2}, "b.toml"),
        tmp_path / "b",
        workers=1,
        progress=False,
    )
    assert_same_results(by_table, by_file)


# --------------------------------------------------------------------------- bad input


BAD = {
    "unknown key": ({"base": "C1", "replicate": 3}, "replicate"),
    "unknown scenario field": ({"base": "C1", "grid": {"controller.kk1": [1.0]}}, "controller.kk1"),
    "path through a number": ({"base": "C1", "grid": {"controller.k1.x": [1.0]}}, "controller.k1 is not a table"),
    "index out of range": ({"base": "C1", "grid": {"disturbance.3.amplitude": [1.0]}}, "disturbance.3.amplitude"),
    "empty grid list": ({"base": "C1", "grid": {"controller.k1": []}}, "grid.controller.k1: needs at least one value"),
    "grid value not a list": ({"base": "C1", "grid": {"controller.k1": 1.0}}, "grid.controller.k1"),
    "random field without samples": ({"base": "C1", "random": {"controller.k1": DELTA}}, "random.samples"),
    "bad distribution": ({"base": "C1", "random": {"samples": 2, "controller.k1": {"dist": "uniform", "low": 2.0, "high": 1.0}}}, "low < high"),
    "invalid value deep in a later run": ({"base": "C1", "grid": {"controller.input_map.z1_scale": [0.1, 0.2, -0.1]}}, "controller.input_map.z1_scale"),
    "invalid override": ({"base": "C1", "overrides": {"limits.divergence_limit": -1.0}}, "limits.divergence_limit"),
    "zip lengths differ": ({"base": "C1", "zip": {"controller.k1": [1.0, 2.0], "controller.k2": [5.0]}}, "same length"),
    "missing base file": ({"base": "nowhere.toml"}, "nowhere.toml"),
    "negative seed": ({"base": "C1", "seed": -1}, "seed"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD))
def test_bad_study_files_raise_one_line(case, write_study, tmp_path):
    table, needle = BAD[case]
    path = write_study(table)
    with pytest.raises(InputError) as info:
        load_study(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    assert needle in message
    with pytest.raises(InputError):
        run_study(path, tmp_path / "out", workers=1, progress=False)
    assert not (tmp_path / "out").exists()  # nothing written


def test_malformed_toml_and_missing_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("seed = [\n", encoding="utf-8")
    for path, needle in ((bad, "malformed TOML"), (tmp_path / "missing.toml", "no such file")):
        with pytest.raises(InputError, match=needle) as info:
            load_study(path)
        assert "\n" not in str(info.value)


def test_unknown_study_key_names_the_study_keys(write_study):
    with pytest.raises(InputError) as info:
        load_study(write_study({"base": "C1", "replicate": 3}))
    assert "replicates" in str(info.value)
    assert "controller" not in str(info.value)


def test_invalid_zip_value_fails_before_running(write_study):
    with pytest.raises(InputError, match=r"controller\.k1"):
        load_study(write_study({"base": "C1", "zip": {"controller.k1": [10.0, -1.0]}}))


def test_bad_distribution_message_has_no_empty_field(write_study):
    table = {
        "base": "C1",
        "random": {"samples": 2, "controller.k1": {"dist": "uniform", "low": 2.0, "high": 1.0}},
    }
    with pytest.raises(InputError) as info:
        load_study(write_study(table))
    assert ": :" not in str(info.value)


# --------------------------------------------------------------------------- the store


def test_resuming_a_changed_study_is_refused(write_study, scenario_file, stored_rows, tmp_path):
    table = {"base": scenario_file.name, "replicates": 2, "overrides": {"t_final": 0.5}}
    study = write_study(table)
    out = tmp_path / "out"
    run_study(study, out, workers=1, progress=False)
    before = stored_rows(out / "store.sqlite")
    write_study({**table, "overrides": {"t_final": 0.6}})
    with pytest.raises(InputError, match="different study") as info:
        run_study(study, out, workers=1, resume=True, progress=False)
    assert "\n" not in str(info.value)
    write_study(table)  # the study file back as it was, but its base scenario changed
    scenario_file.write_text(
        scenario_file.read_text(encoding="utf-8").replace("k2 = 5.0", "k2 = 6.0"), encoding="utf-8"
    )
    with pytest.raises(InputError, match="different study"):
        run_study(study, out, workers=1, resume=True, progress=False)
    assert stored_rows(out / "store.sqlite") == before


def test_an_existing_store_needs_resume(write_study, stored_rows, assert_same_results, tmp_path):
    study = write_study(_small(replicates=1, t_final=0.5))
    out = tmp_path / "out"
    first = run_study(study, out, workers=1, progress=False)
    before = stored_rows(out / "store.sqlite")
    with pytest.raises(InputError, match="--resume"):
        run_study(study, out, workers=1, progress=False)
    again = run_study(study, out, workers=1, resume=True, progress=False)
    assert stored_rows(out / "store.sqlite") == before  # nothing ran again
    assert_same_results(again, first)


def test_resume_reads_the_stored_ids_once(write_study, tmp_path, monkeypatch):
    """A cost budget, not a timing: resuming 6 stored runs reads the set of stored ids once."""
    from spacerobot.studies.store import ResultStore

    study = write_study(_small(replicates=3, t_final=0.2))
    run_study(study, tmp_path / "out", workers=1, progress=False)
    calls = []
    real = ResultStore.done
    monkeypatch.setattr(ResultStore, "done", lambda self: calls.append(1) or real(self))
    run_study(study, tmp_path / "out", workers=1, resume=True, progress=False)
    assert len(calls) <= 1


# --------------------------------------------------------------------------- CLI


def test_cli_exit_codes(write_study, tmp_path, capsys):
    study = write_study(_small(replicates=1, t_final=0.5))
    out = tmp_path / "out"
    argv = ["study", str(study), "--out", str(out), "--workers", "1", "--no-progress"]
    assert main(argv) == 0
    assert "small: 2 runs, 0 not successful" in capsys.readouterr().out
    assert len(pd.read_parquet(out / "results.parquet")) == 2
    assert main(argv) == 2  # the store exists: needs --resume
    err = capsys.readouterr().err
    assert err.startswith("spacerobot study: --out:") and err.count("\n") == 1
    assert main([*argv, "--resume"]) == 0
    capsys.readouterr()
    bad = write_study({"base": "C1", "grid": {"controller.k1": []}}, "bad.toml")
    for args in (["study", str(bad), "--out", str(tmp_path / "bad")],
                 ["study", str(tmp_path / "missing.toml")],
                 ["study", str(study), "--out", str(tmp_path / "w0"), "--workers", "0"]):  # fmt: skip
        assert main(args) == 2
        err = capsys.readouterr().err
        assert err.startswith("spacerobot study: ") and err.count("\n") == 1
    assert not (tmp_path / "bad").exists() and not (tmp_path / "w0").exists()


def test_cli_failed_runs_are_not_fatal(write_study, tmp_path, capsys):
    table = {"name": "limit", "base": "C1", "overrides": {"t_final": 0.5, "limits.torque_limit_mode": "abort"},
             "grid": {"limits.torque_limit": [0.5, 1e3]}}  # fmt: skip
    out = tmp_path / "out"
    assert (
        main(
            ["study", str(write_study(table)), "--out", str(out), "--workers", "1", "--no-progress"]
        )
        == 0
    )
    assert "limit: 2 runs, 1 not successful" in capsys.readouterr().out
    frame = pd.read_parquet(out / "results.parquet")
    assert list(frame["status"]) == ["torque_limit", "success"]
    assert frame["final_time"][0] == 0.0 and frame["final_time"][1] == 0.5


def test_example_study_small_is_a_64_run_monte_carlo():
    path = Path(__file__).parents[2] / "examples" / "study_small.toml"
    spec, base = load_study(path)
    runs = expand(spec, base)
    assert len(runs) == 64
    assert len({r.seed for r in runs}) == 64
    assert base["true_robot"]["uncertainty"] == "random"
