"""Theorem 4: model bounds (spec 1.11) and the gain conditions (19)-(20) (spec section 4).

Provenance: the bounds are the spec's prototype values (section 1.11, printed to 3-4 decimals);
the gamma_min table is the spec's section 4 table (3 decimals) and, to 1e-12, the spec's
formulas evaluated by hand with the bounds printed there.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable

import numpy as np
import pytest

import spacerobot as sr
from spacerobot import PlanarRobot
from spacerobot.analysis import Bounds, bounds_along, check_gains, format_gain_table, model_bounds

PIW = (math.radians(70.0), math.radians(146.0))
Q0 = np.array([0.0, 0.0, 0.0, math.pi / 4, 2 * math.pi / 3])  # spec 5.3
J_Q0 = np.array([[-0.573928, -0.276993], [-0.343230, -0.920637]])  # spec 8.10
SPEC_BOUNDS = Bounds(
    delta_J=1.2925, sigma_J=0.2091, delta_Minv=1.7307, min_abs_det=None,
    region="spec section 4 example", n_samples=0,
)  # fmt: skip

# (k1, k2): (corrected gamma_min, printed gamma_min), None = infeasible.
SPEC_TABLE = {
    (10, 5): (0.516, 0.369),
    (3, 5): (0.516, 0.378),
    (15, 5): (0.516, 0.369),
    (10, 50): (0.169, 0.169),
    (1, 5): (None, None),
}
# The same, by hand from the section 4 formulas: 1/(2 sqrt(k1 - 1.25)) for (19) and
# sqrt((1 + 1.7307^2) / (4 (k2 + 2.2 X^2 - 1.35))) for (20), X = 0.2091 or 1.2925.
HAND_TABLE = {
    (10, 5): (0.5163581232529072, 0.36926273064385984),
    (3, 5): (0.5163581232529072, 0.3779644730092272),
    (15, 5): (0.5163581232529072, 0.36926273064385984),
    (10, 50): (0.1690308509457033, 0.1690308509457033),
}


@pytest.fixture(scope="module", name="robot")
def robot_fixture() -> PlanarRobot:
    return sr.paper2015()


def test_bounds_whole_torus(robot: PlanarRobot) -> None:
    b = model_bounds(robot)
    assert b.delta_J == pytest.approx(1.297, abs=5e-4)
    assert b.delta_Minv == pytest.approx(4.629, abs=5e-4)
    assert b.sigma_J < 1e-6  # the singular set lies in the torus
    assert b.min_abs_det is not None and b.min_abs_det < 1e-6


def test_bounds_piw(robot: PlanarRobot) -> None:
    b = model_bounds(robot, q2_range=PIW)
    assert b.delta_J == pytest.approx(1.2925, abs=2e-4)
    assert b.sigma_J == pytest.approx(0.2091, abs=2e-4)
    assert b.delta_Minv == pytest.approx(1.7307, abs=2e-4)
    assert "70.0, 146.0" in b.region and b.n_samples == 121 * 121


def test_refinement_from_a_coarse_grid_matches_a_fine_grid(robot: PlanarRobot) -> None:
    coarse = model_bounds(robot, q2_range=PIW, samples=11)
    fine = model_bounds(robot, q2_range=PIW, samples=481, refine=False)
    assert coarse.delta_J == pytest.approx(fine.delta_J, abs=1e-4)
    assert coarse.sigma_J == pytest.approx(fine.sigma_J, abs=1e-4)
    assert coarse.delta_Minv == pytest.approx(fine.delta_Minv, abs=1e-4)
    # refinement never makes a bound less conservative than its grid
    raw = model_bounds(robot, q2_range=PIW, samples=11, refine=False)
    assert coarse.delta_J >= raw.delta_J and coarse.sigma_J <= raw.sigma_J
    assert coarse.delta_Minv >= raw.delta_Minv


def test_det_bound_away_from_the_singular_curve(robot: PlanarRobot) -> None:
    # spec 1.11: for |q2| in [30, 150] deg, |det J*| >= 0.10
    for rng in [(math.radians(30), math.radians(150)), (-math.radians(150), -math.radians(30))]:
        b = model_bounds(robot, q2_range=rng, samples=61)
        assert b.min_abs_det is not None and b.min_abs_det >= 0.10


def test_bounds_along_reference_state(robot: PlanarRobot) -> None:
    b = bounds_along(robot, Q0[None, :])
    s = np.linalg.svd(J_Q0, compute_uv=False)
    assert b.min_abs_det == pytest.approx(0.43331, abs=1e-5)
    assert b.delta_J == pytest.approx(s[0], abs=2e-6)
    assert b.sigma_J == pytest.approx(s[1], abs=2e-6)
    assert b.n_samples == 1


def test_bounds_along_invariant_to_base_pose_and_equal_to_grid(robot: PlanarRobot) -> None:
    rng = np.random.default_rng(11)
    q = np.column_stack([rng.uniform(-2, 2, (50, 2)), rng.uniform(-np.pi, np.pi, (50, 3))])
    moved = q.copy()
    moved[:, :3] = rng.uniform(-3.0, 3.0, (50, 3))
    a, b = bounds_along(robot, q), bounds_along(robot, moved)
    for name in ("delta_J", "sigma_J", "delta_Minv", "min_abs_det"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-12)
    q1, q2 = np.linspace(-np.pi, np.pi, 9), np.linspace(*PIW, 7)
    grid = np.zeros((63, 5))
    grid[:, 3], grid[:, 4] = np.repeat(q1, 7), np.tile(q2, 9)
    g = model_bounds(robot, q2_range=PIW, samples=(9, 7), refine=False)
    assert bounds_along(robot, grid).to_dict() | {"region": "", "n_samples": 0} == (
        g.to_dict() | {"region": "", "n_samples": 0}
    )


def test_bounds_other_joint_counts(
    random_robot: Callable[[np.random.Generator, int], PlanarRobot],
) -> None:
    robot3 = random_robot(np.random.default_rng(5), 3)
    with pytest.raises(ValueError, match="two-joint"):
        model_bounds(robot3)
    b = bounds_along(robot3, np.random.default_rng(6).uniform(-1, 1, (20, 6)))
    assert b.min_abs_det is None and b.delta_J >= b.sigma_J > 0


@pytest.mark.parametrize("gains", list(SPEC_TABLE))
def test_gamma_min_spec_table(gains: tuple[int, int]) -> None:
    rep = check_gains(*gains, bounds=SPEC_BOUNDS)
    corrected, printed = SPEC_TABLE[gains]
    if corrected is None:
        assert rep.gamma_min_corrected is None and rep.gamma_min_printed is None
        assert rep.gamma is None and rep.gamma_source == "none" and rep.margin_19 is None
        return
    assert rep.gamma_min_corrected == pytest.approx(corrected, abs=5e-4)
    assert rep.gamma_min_printed == pytest.approx(printed, abs=5e-4)
    hand = HAND_TABLE[gains]
    assert rep.gamma_min_corrected == pytest.approx(hand[0], rel=1e-12)
    assert rep.gamma_min_printed == pytest.approx(hand[1], rel=1e-12)


def test_margins_at_given_gamma() -> None:
    rep = check_gains(10, 5, gamma=1.0, bounds=SPEC_BOUNDS)
    coef = (1 + 1.7307**2) / 4
    assert rep.rhs_19 == pytest.approx(1.0 + 0.25 + 0.25, rel=1e-14)
    assert rep.rhs_20_corrected == pytest.approx(1 + coef - 2.2 * 0.2091**2 + 0.35, rel=1e-14)
    assert rep.rhs_20_printed == pytest.approx(1 + coef - 2.2 * 1.2925**2 + 0.35, rel=1e-14)
    assert rep.margin_19 == pytest.approx(8.5, rel=1e-14)
    rhs_corrected = 1 + coef - 2.2 * 0.2091**2 + 0.35
    assert rep.margin_20_corrected == pytest.approx(5 - rhs_corrected, rel=1e-13)
    assert rep.feasible_printed and rep.feasible_corrected and rep.gamma_source == "given"
    tight = check_gains(10, 5, gamma=0.4, bounds=SPEC_BOUNDS)  # between the two gamma_min
    assert tight.ok_19 and tight.ok_20_printed and not tight.ok_20_corrected
    assert tight.feasible_printed and not tight.feasible_corrected
    with pytest.raises(ValueError, match="gamma"):
        check_gains(10, 5, gamma=0.0, bounds=SPEC_BOUNDS)


def test_default_gamma_is_corrected_gamma_min_with_a_binding_margin() -> None:
    rep = check_gains(10, 5, bounds=SPEC_BOUNDS)
    assert rep.gamma == rep.gamma_min_corrected and rep.gamma_source == "gamma_min_corrected"
    assert rep.feasible_corrected and rep.feasible_printed
    assert rep.margin_20_corrected == pytest.approx(0.0, abs=1e-12)
    # corrected infeasible for every gamma, printed feasible: fall back to printed gamma_min
    fallback = check_gains(10, 1.2, bounds=SPEC_BOUNDS)
    assert fallback.gamma_min_corrected is None and fallback.gamma_min_printed is not None
    assert fallback.gamma_source == "gamma_min_printed" and fallback.feasible_printed
    assert fallback.feasible_corrected is False


def test_large_W_M2_makes_corrected_20_infeasible_for_k2_5() -> None:
    # corrected (20) radicand k2 + rho1 sigma_J^2 - lambda2^2 - eta2 W_M2/2 > 0
    # iff W_M2 < 2 (5 + 2.2 * 0.2091^2 - 1) / 0.7 = 11.70
    limit = 2 * (5 + 2.2 * 0.2091**2 - 1) / 0.7
    assert check_gains(10, 5, W_M2=limit - 0.01, bounds=SPEC_BOUNDS).gamma_min_corrected
    assert check_gains(10, 5, W_M2=limit + 0.01, bounds=SPEC_BOUNDS).gamma_min_corrected is None
    assert check_gains(10, 5, W_M2=14.0, bounds=SPEC_BOUNDS).gamma_min_printed is not None


def test_report_serialises_and_formats() -> None:
    reports = [check_gains(*g, bounds=SPEC_BOUNDS) for g in SPEC_TABLE]
    for rep in reports:
        d = rep.to_dict()
        assert json.loads(json.dumps(d))["bounds"]["delta_J"] == 1.2925
        text = rep.format_table()
        assert "(19)" in text and "(20) printed" in text and "(20) corrected" in text
    assert "0.5164" in reports[0].format_table()
    table = format_gain_table(reports).splitlines()
    assert len(table) == 6
    assert table[1].split() == ["10", "5", "0.516", "0.369"]
    assert table[4].split() == ["10", "50", "0.169", "0.169"]
    assert table[5].split() == ["1", "5", "infeasible", "infeasible"]
