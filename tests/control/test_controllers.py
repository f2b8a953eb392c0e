"""Tests of the controller and input-map dataclasses: validation and the packed layouts.

The compiled closed loop reads the gains only through ``Controller.pack()`` (layout ``CP_*``)
and the input map through ``InputMap.pack()`` (layout ``IP_*``), so a field landing in the
wrong slot would silently change the control law; these tests pin every slot. Provenance:
the gains of Table 1 (spec section 2.1) and the scalings of spec section 2.3.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from spacerobot.control import controllers as C
from spacerobot.control import inputs as I
from spacerobot.control.controllers import (
    CONTROLLERS,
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


def test_cnn_pack_layout():
    """Every CNN gain lands in its ``CP_*`` slot (distinct values, so no two slots swap)."""
    c = CNNL2Controller(
        k1=1.5, k2=2.5, eta1=3.5, eta2=4.5, xi1=5.5, xi2=6.5, rho1=7.5, order=4,
        derivative="filter", filter_time=0.02,
    )  # fmt: skip
    cp = c.pack()
    assert cp.shape == (C.CP_SIZE,) and cp.dtype == np.float64
    expected = {
        C.CP_KIND: C.KIND_CNN, C.CP_K1: 1.5, C.CP_K2: 2.5, C.CP_ETA1: 3.5, C.CP_ETA2: 4.5,
        C.CP_XI1: 5.5, C.CP_XI2: 6.5, C.CP_RHO1: 7.5, C.CP_NETWORKS: 1.0, C.CP_FILTER: 1.0,
        C.CP_TAU_F: 0.02, C.CP_ORDER: 4.0, C.CP_KP: 0.0, C.CP_KD: 0.0,
    }  # fmt: skip
    for slot, value in expected.items():
        assert cp[slot] == value, slot
    flags = CNNL2Controller(networks=False).pack()
    assert flags[C.CP_NETWORKS] == 0.0 and flags[C.CP_FILTER] == 0.0


@pytest.mark.parametrize(("cls", "kind"), [(TaskSpacePD, C.KIND_PD), (ComputedTorque, C.KIND_CT)])
def test_baseline_pack_layout(cls, kind):
    """The baselines pack their kind, kp and kd and nothing else."""
    cp = cls(kp=12.0, kd=3.0).pack()
    assert cp.shape == (C.CP_SIZE,)
    assert (cp[C.CP_KIND], cp[C.CP_KP], cp[C.CP_KD]) == (kind, 12.0, 3.0)
    rest = np.delete(cp, [C.CP_KIND, C.CP_KP, C.CP_KD])
    assert np.all(rest == 0.0)
    assert cls().network_size(2) == 0 and cls().n_states(2) == 0


def test_input_map_pack_layout():
    """``InputMap.pack`` stores the scales and the reference's (c, R, R omega) in its slots;
    explicit centre/radius/speed override the reference's; the acceleration scale is
    (R omega)^2 / R = R omega^2 (spec 2.3)."""
    scale = (np.array([0.1, -0.2]), 2.0, 3.0)
    ip = InputMap(kind="velocity", z1_scale=0.2, qd_scale=1.5, z1d_scale=0.7).pack(scale)
    assert ip.shape == (I.IP_SIZE,)
    expected = {
        I.IP_KIND: 1.0, I.IP_Z1: 0.2, I.IP_CX: 0.1, I.IP_CY: -0.2, I.IP_R: 2.0, I.IP_V: 3.0,
        I.IP_A: 4.5, I.IP_QD: 1.5, I.IP_Z1D: 0.7,
    }  # fmt: skip
    for slot, value in expected.items():
        assert ip[slot] == value, slot
    own = InputMap(centre=(1.0, 2.0), radius=0.5, speed=0.25).pack(scale)
    assert (own[I.IP_KIND], own[I.IP_CX], own[I.IP_CY]) == (0.0, 1.0, 2.0)
    assert (own[I.IP_R], own[I.IP_V], own[I.IP_A]) == (0.5, 0.25, 0.125)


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
    assert CONTROLLERS["backstepping"]() == CNNL2Controller(networks=False)


def test_controllers_are_frozen():
    """Gains are immutable data (style: parameters are frozen dataclasses)."""
    with pytest.raises(dataclasses.FrozenInstanceError):
        CNNL2Controller().k1 = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("field", ["k1", "eta1"])
def test_boolean_gain_rejected(field):
    """A boolean is not a gain (Python would read True as 1): ValueError naming the field."""
    with pytest.raises(ValueError, match=f"controller.{field}"):
        CNNL2Controller(**{field: True})
