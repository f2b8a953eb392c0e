"""Tests of the controller and input-map dataclasses: defaults and validation.

The controllers are pure data, the same for planar and spatial robots; each engine packs them
(its layout is tested in ``tests/planar/test_layout.py`` and ``tests/spatial/test_layout.py``).
Provenance: the gains of Table 1 (spec section 2.1) and the scalings of spec section 2.3.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from spacerobot.control.controllers import (
    CONTROLLERS,
    Backstepping,
    CNNL2Controller,
    ComputedTorque,
    TaskSpacePD,
)
from spacerobot.control.inputs import InputMap


def test_defaults_are_table_1():
    """The default gains are Table 1's: k1 10, k2 5, eta 0.5/0.7, xi 0.3/0.5, rho1 2.2, N 3."""
    c = CNNL2Controller()
    assert (c.k1, c.k2, c.eta1, c.eta2, c.xi1, c.xi2, c.rho1, c.order) == (
        10.0, 5.0, 0.5, 0.7, 0.3, 0.5, 2.2, 3,
    )  # fmt: skip
    assert c.networks and c.derivative == "analytic" and c.filter_time == 0.01
    assert c.input_map == InputMap()


@pytest.mark.parametrize("field", ["k1", "k2", "xi1", "xi2", "filter_time"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_positive_gains_validated(field, value):
    """k1, k2, xi1, xi2 and tau_f must be positive and finite; the message names the field."""
    with pytest.raises(ValueError, match=rf"controller\.{field}: must be a positive number"):
        CNNL2Controller(**{field: value})


@pytest.mark.parametrize("field", ["eta1", "eta2", "rho1"])
@pytest.mark.parametrize("value", [-0.1, math.nan])
def test_non_negative_gains_validated(field, value):
    """eta1, eta2 and rho1 may be 0 (no leakage, no extra damping) but not negative or NaN."""
    CNNL2Controller(**{field: 0.0})
    with pytest.raises(ValueError, match=rf"controller\.{field}: must be a non-negative"):
        CNNL2Controller(**{field: value})


@pytest.mark.parametrize("order", [0, 2.5, True])
def test_order_validated(order):
    """The Chebyshev order is an integer >= 1 (not 0, a float or a bool), naming the field."""
    with pytest.raises(ValueError, match=r"controller\.order"):
        CNNL2Controller(order=order)


def test_derivative_validated():
    """An unknown dq_bar/dt option is rejected, naming 'controller.derivative'."""
    with pytest.raises(ValueError, match=r"controller\.derivative: unknown 'exact'"):
        CNNL2Controller(derivative="exact")


def test_velocity_map_needs_filter():
    """The velocity-including map needs option B (spec 2.3): with 'analytic' it is an error
    that names 'controller.input_map.kind'; with 'filter' it is accepted."""
    vmap = InputMap(kind="velocity")
    with pytest.raises(ValueError, match=r"controller\.input_map\.kind"):
        CNNL2Controller(input_map=vmap)
    assert CNNL2Controller(input_map=vmap, derivative="filter").input_map.kind == "velocity"


@pytest.mark.parametrize("cls", [TaskSpacePD, ComputedTorque])
@pytest.mark.parametrize("field", ["kp", "kd"])
def test_baseline_gains_validated(cls, field):
    """The baselines' kp and kd must be positive; the message names the field."""
    with pytest.raises(ValueError, match=rf"controller\.{field}"):
        cls(**{field: 0.0})


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"kind": "acceleration"}, "kind"),
        ({"z1_scale": 0.0}, "z1_scale"),
        ({"qd_scale": -1.0}, "qd_scale"),
        ({"z1d_scale": math.nan}, "z1d_scale"),
        ({"radius": 0.0}, "radius"),
        ({"speed": -2.0}, "speed"),
    ],
)
def test_input_map_validated(kwargs, field):
    """Input-map kinds and scales are checked, the message naming 'input_map.<field>'."""
    with pytest.raises(ValueError, match=rf"input_map\.{field}"):
        InputMap(**kwargs)


def test_to_dict_round_trip():
    """``to_dict`` names the registry entry, and the registry rebuilds an equal controller."""
    ctrl = CNNL2Controller(k1=3.0, eta2=0.1, input_map=InputMap(z1_scale=0.05))
    d = ctrl.to_dict()
    assert d.pop("type") == "cnn_l2"
    d["input_map"] = InputMap(**d["input_map"])
    assert CONTROLLERS["cnn_l2"](**d) == ctrl
    for base in (TaskSpacePD(kp=5.0), ComputedTorque(kd=7.0)):
        bd = base.to_dict()
        assert CONTROLLERS[bd.pop("type")](**bd) == base
    bd = Backstepping(k1=3.0).to_dict()
    assert bd.pop("type") == "backstepping" and "networks" not in bd
    bd["input_map"] = InputMap(**bd["input_map"])
    assert CONTROLLERS["backstepping"](**bd) == Backstepping(k1=3.0)


def test_backstepping_is_the_law_without_networks():
    """``Backstepping`` is the CNN law with W_hat held at zero: it refuses networks = True, and
    its gains are those of ``CNNL2Controller(networks=False)``."""
    b = Backstepping(k1=3.0, k2=7.0)
    assert not b.networks and b.name == "backstepping"
    assert dataclasses.asdict(b) == dataclasses.asdict(
        CNNL2Controller(k1=3.0, k2=7.0, networks=False)
    )
    with pytest.raises(ValueError, match=r"controller\.networks"):
        Backstepping(networks=True)


@pytest.mark.parametrize(
    ("cls", "field"),
    [(CNNL2Controller, "k_null"), (CNNL2Controller, "fd_step"), (TaskSpacePD, "null_damping"),
     (ComputedTorque, "null_stiffness")],
)  # fmt: skip
def test_spatial_fields_default_to_none(cls, field):
    """The spatial-only fields are None by default (the spatial engine's default applies) and
    validated when given."""
    assert getattr(cls(), field) is None
    assert getattr(cls(**{field: 0.5}), field) == 0.5
    with pytest.raises(ValueError, match=rf"controller\.{field}"):
        cls(**{field: -1.0})


def test_controllers_are_frozen():
    """Gains are immutable data (style: parameters are frozen dataclasses)."""
    with pytest.raises(dataclasses.FrozenInstanceError):
        CNNL2Controller().k1 = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("field", ["k1", "eta1"])
def test_boolean_gain_rejected(field):
    """A boolean is not a gain (Python would read True as 1): ValueError naming the field."""
    with pytest.raises(ValueError, match=f"controller.{field}"):
        CNNL2Controller(**{field: True})
