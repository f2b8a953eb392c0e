"""Spatial study bases are read by the one scenario schema (issue 10, class 7 and class 4):
a type error names the field (it used to surface as "dictionary update sequence element #0
has length 1"), and ``true`` is not taken for 1.0 in spatial fields or in waypoints."""

from __future__ import annotations

from typing import Any

import pytest


def _study(base: dict[str, Any], grid: dict[str, Any] | None = None) -> dict[str, Any]:
    return {"name": "s", "base": {"kind": "spatial", "t_final": 0.1, **base},
            "grid": grid or {"controller.k1": [5.0]}}  # fmt: skip


@pytest.mark.parametrize(
    ("base", "field"),
    [
        ({"true_robot": "random"}, "true_robot"),
        ({"controller": ["cnn_l2"]}, "controller"),
        ({"reference": {"type": "circle", "radius": "big"}}, "reference.radius"),
        ({"initial_condition": {"q0": "zero"}}, "initial_condition.q0"),
        ({"disturbance": {"type": "paper"}}, "disturbance"),
        ({"home": 3.0}, "home"),
        ({"true_robot": {"uncertainty": "none", "mass_factors": [1.0, "x"]}},
         "true_robot.mass_factors"),
    ],
)  # fmt: skip
def test_type_errors_name_the_field(base, field, write_study, cli, one_line_error, tmp_path):
    path = write_study(_study(base))
    run = cli("study", path, "--out", tmp_path / "out", "--no-progress")
    one_line_error(run, field)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("base", "field"),
    [
        ({"reference": {"type": "circle", "radius": True}}, "radius"),
        ({"reference": {"type": "point", "position": [1.0, True, 0.0]}}, "position"),
        ({"home": [0.0, 0.7, 0.0, 1.6, 0.0, 0.9, True]}, "home"),
        ({"true_robot": {"uncertainty": "random", "delta": True}}, "delta"),
        ({"controller": {"type": "cnn_l2", "k2": True}}, "k2"),
    ],
)  # fmt: skip
def test_booleans_are_not_numbers_in_spatial_fields(base, field, write_study, cli, one_line_error,
                                                    tmp_path):  # fmt: skip
    path = write_study(_study(base))
    run = cli("study", path, "--out", tmp_path / "out", "--no-progress")
    one_line_error(run, field)


def test_booleans_are_not_numbers_in_waypoints(write_study, cli, one_line_error, tmp_path):
    base = {
        "kind": "planar",
        "t_final": 0.1,
        "reference": {
            "type": "point_to_point",
            "waypoints": [[0.24, 0.97], [0.8, True]],
            "segment_time": 0.05,
        },
    }
    path = write_study({"name": "s", "base": base, "grid": {"controller.k1": [5.0]}})
    run = cli("study", path, "--out", tmp_path / "out", "--no-progress")
    one_line_error(run, "waypoints")


def test_booleans_in_a_grid_of_a_spatial_field(write_study, cli, one_line_error, tmp_path):
    path = write_study(_study({}, grid={"reference.radius": [0.1, True]}))
    run = cli("study", path, "--out", tmp_path / "out", "--no-progress")
    one_line_error(run, "radius")
