"""The robot parameter model: the paper preset, validation, immutability and scaling.

Provenance: Zhang et al. (2015), Table 1, and spec section 1.1 (b0 = 0.5 m decision). The
validation contract is PlanarRobot's docstring: ValueError whose message names the field.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

import spacerobot as sr

VALID: dict[str, Any] = {
    "base_mass": 40.0,
    "base_inertia": 6.667,
    "b0": 0.5,
    "link_masses": (3.0, 4.0),
    "link_inertias": (0.25, 0.333),
    "a": (0.5, 0.5),
    "b": (0.5, 0.5),
}


def test_paper2015_values() -> None:
    """Table 1 with b0 = 0.5 m (spec 1.1): exact values, n = 2, M = 47 kg, L = (1, 1) m."""
    r = sr.paper2015()
    assert (r.base_mass, r.base_inertia, r.b0, r.mount_angle) == (40.0, 6.667, 0.5, 0.0)
    assert r.link_masses == (3.0, 4.0)
    assert r.link_inertias == (0.25, 0.333)
    assert r.a == (0.5, 0.5)
    assert r.b == (0.5, 0.5)
    assert (r.n_joints, r.n_coordinates) == (2, 5)
    assert r.total_mass == 47.0
    assert r.link_lengths == (1.0, 1.0)
    assert r.name == "paper2015"


def test_paper2015_equals_planar_robot_with_table_values() -> None:
    """planar_robot with the Table 1 numbers builds the same parameters as the preset."""
    assert sr.planar_robot(**VALID, name="paper2015") == sr.paper2015()


def test_packed_layout_and_read_only() -> None:
    """packed = [b0, alpha, m0..mn, I0..In, a1..an, b1..bn] (length 4n + 4), read-only."""
    r = sr.planar_robot(**{**VALID, "a": (0.4, 0.3), "b": (0.6, 0.7)}, mount_angle=0.25)
    expected = [0.5, 0.25, 40.0, 3.0, 4.0, 6.667, 0.25, 0.333, 0.4, 0.3, 0.6, 0.7]
    np.testing.assert_array_equal(r.packed, expected)
    assert r.packed.dtype == np.float64
    with pytest.raises(ValueError, match="read-only"):
        r.packed[0] = 1.0


def test_sequences_are_stored_as_float_tuples() -> None:
    """Lists and numpy arrays become tuples of Python floats (hashable, comparable)."""
    r = sr.planar_robot(**{**VALID, "link_masses": np.array([3, 4]), "a": [0.5, 0.5]})
    assert r.link_masses == (3.0, 4.0)
    assert all(type(v) is float for v in (*r.link_masses, *r.a, r.base_mass))
    assert hash(r) == hash(sr.PlanarRobot(**dataclasses.asdict(r)))


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"base_mass": 0.0}, "base_mass"),
        ({"base_mass": -1.0}, "base_mass"),
        ({"base_inertia": 0.0}, "base_inertia"),
        ({"base_inertia": -2.0}, "base_inertia"),
        ({"link_masses": (3.0, 0.0)}, "link_masses[1]"),
        ({"link_masses": (-3.0, 4.0)}, "link_masses[0]"),
        ({"link_inertias": (0.0, 0.333)}, "link_inertias[0]"),
        ({"link_inertias": (0.25, -1e-9)}, "link_inertias[1]"),
        ({"b0": -0.1}, "b0"),
        ({"a": (0.5, -0.1)}, "a[1]"),
        ({"b": (-0.5, 0.5)}, "b[0]"),
        ({"a": (0.0, 0.5), "b": (0.0, 0.5)}, "a[0]"),
    ],
)
def test_invalid_values_name_the_field(changes: dict[str, Any], field: str) -> None:
    """Non-positive masses and inertias, negative lengths and a zero-length link raise
    ValueError whose message starts with the field name."""
    with pytest.raises(ValueError, match="^" + field.replace("[", r"\[").replace("]", r"\]")):
        sr.planar_robot(**{**VALID, **changes})


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"link_inertias": (0.25,)}, "link_inertias"),
        ({"a": (0.5, 0.5, 0.5)}, "a"),
        ({"b": (0.5,)}, "b"),
        ({"link_masses": (3.0,)}, "link_inertias"),
    ],
)
def test_mismatched_lengths_name_the_field(changes: dict[str, Any], field: str) -> None:
    """Sequences of different lengths raise ValueError naming the first mismatched field
    (the chain length is set by link_masses)."""
    with pytest.raises(ValueError, match=f"^{field}:"):
        sr.planar_robot(**{**VALID, **changes})


def test_empty_chain_is_rejected() -> None:
    """A robot needs at least one link: ValueError naming link_masses."""
    empty = {"link_masses": (), "link_inertias": (), "a": (), "b": ()}
    with pytest.raises(ValueError, match=r"^link_masses:"):
        sr.planar_robot(**{**VALID, **empty})


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize(
    ("field", "index"),
    [
        ("base_mass", None),
        ("base_inertia", None),
        ("b0", None),
        ("mount_angle", None),
        ("link_masses", 1),
        ("link_inertias", 0),
        ("a", 1),
        ("b", 0),
    ],
)
def test_non_finite_values_name_the_field(field: str, index: int | None, bad: float) -> None:
    """NaN and +-inf raise ValueError naming the field (and the index for sequences)."""
    params = {**VALID, "mount_angle": 0.0}
    if index is None:
        params[field] = bad
        expected = f"^{field}:"
    else:
        values = list(params[field])
        values[index] = bad
        params[field] = values
        expected = rf"^{field}\[{index}\]:"
    with pytest.raises(ValueError, match=expected):
        sr.planar_robot(**params)


@pytest.mark.parametrize(
    ("field", "value"),
    [("base_mass", "heavy"), ("b0", None), ("link_masses", 3.0), ("a", ("x", 0.5))],
)
def test_non_numbers_name_the_field(field: str, value: Any) -> None:
    """Values that are not numbers (or not sequences of numbers) raise ValueError naming the
    field (constructed through the dataclass, which does the conversion)."""
    with pytest.raises(ValueError, match=f"^{field}:"):
        sr.PlanarRobot(**{**VALID, field: value})


def test_zero_lengths_are_allowed_when_the_link_has_length() -> None:
    """b0 = 0 and a_i = 0 or b_i = 0 are valid as long as a_i + b_i > 0."""
    r = sr.planar_robot(**{**VALID, "b0": 0.0, "a": (0.0, 0.5), "b": (0.5, 0.0)})
    assert r.link_lengths == (0.5, 0.5)


def test_robot_is_frozen() -> None:
    """Parameters are immutable: assignment raises FrozenInstanceError."""
    r = sr.paper2015()
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.base_mass = 1.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.link_masses = (1.0, 1.0)  # type: ignore[misc]


def test_replace_revalidates() -> None:
    """dataclasses.replace goes through the same validation."""
    with pytest.raises(ValueError, match=r"^base_mass:"):
        dataclasses.replace(sr.paper2015(), base_mass=-1.0)


def test_scaled_multiplies_masses_and_inertias_only() -> None:
    """scaled(mass_factors, inertia_factors), base first: m_i and I_i are multiplied by their
    factors; lengths, b0, mount angle and name are unchanged; the original is untouched."""
    r = sr.planar_robot(**VALID, mount_angle=0.3, name="nominal")
    s = r.scaled([1.1, 0.9, 1.2], [0.8, 1.3, 1.05])
    assert s.base_mass == 40.0 * 1.1
    assert s.base_inertia == 6.667 * 0.8
    assert s.link_masses == (3.0 * 0.9, 4.0 * 1.2)
    assert s.link_inertias == (0.25 * 1.3, 0.333 * 1.05)
    assert (s.a, s.b, s.b0, s.mount_angle, s.name) == (r.a, r.b, r.b0, r.mount_angle, r.name)
    assert r == sr.planar_robot(**VALID, mount_angle=0.3, name="nominal")
    masses = [s.base_mass, *s.link_masses]
    inertias = [s.base_inertia, *s.link_inertias]
    np.testing.assert_array_equal(s.packed, [r.b0, r.mount_angle, *masses, *inertias, *r.a, *r.b])


def test_scaled_by_ones_is_equal() -> None:
    """Unit factors give an equal robot."""
    r = sr.paper2015()
    assert r.scaled([1, 1, 1], [1, 1, 1]) == r


def test_scaled_changes_the_dynamics_as_expected() -> None:
    """Scaling every mass and inertia by the same k scales H by k and leaves J* unchanged
    (J* depends only on mass ratios), to 1e-12."""
    r = sr.paper2015()
    k = 1.7
    s = r.scaled([k] * 3, [k] * 3)
    q = np.array([0.1, -0.2, 0.3, 0.7, 1.9])
    np.testing.assert_allclose(sr.mass_matrix(s, q), k * sr.mass_matrix(r, q), rtol=1e-12)
    np.testing.assert_allclose(
        sr.generalized_jacobian(s, q), sr.generalized_jacobian(r, q), rtol=1e-12, atol=1e-12
    )


@pytest.mark.parametrize(
    ("mass_factors", "inertia_factors"),
    [([1, 1], [1, 1, 1]), ([1, 1, 1], [1, 1, 1, 1]), ([], [])],
)
def test_scaled_needs_one_factor_per_body(mass_factors: list, inertia_factors: list) -> None:
    """Factor lists of the wrong length raise ValueError naming them."""
    with pytest.raises(ValueError, match="mass_factors and inertia_factors"):
        sr.paper2015().scaled(mass_factors, inertia_factors)


@pytest.mark.parametrize("factor", [0.0, -1.0, math.nan])
def test_scaled_revalidates(factor: float) -> None:
    """A zero, negative or NaN factor produces an invalid robot: ValueError naming the field."""
    with pytest.raises(ValueError, match=r"^link_inertias\[1\]:"):
        sr.paper2015().scaled([1, 1, 1], [1, 1, factor])


def test_to_dict_round_trip() -> None:
    """to_dict gives plain numbers and lists, and PlanarRobot(**d) rebuilds an equal robot."""
    r = sr.planar_robot(**VALID, mount_angle=-0.4, name="x")
    d = r.to_dict()
    assert d["link_masses"] == [3.0, 4.0]
    assert d["mount_angle"] == -0.4
    assert sr.PlanarRobot(**d) == r
