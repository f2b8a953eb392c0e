"""Tests of the planar engine's packed layouts (``spacerobot.planar.layout``).

The compiled closed loop reads the gains only through ``pack_controller`` (layout ``CP_*``) and
the input map through ``pack_inputs`` (layout ``IP_*``), so a field landing in the wrong slot
would silently change the control law; these tests pin every slot. Provenance: the gains of
Table 1 (spec section 2.1) and the scalings of spec section 2.3.
"""

from __future__ import annotations

import numpy as np
import pytest

from spacerobot.control.controllers import (
    Backstepping,
    CNNL2Controller,
    ComputedTorque,
    TaskSpacePD,
)
from spacerobot.control.inputs import InputMap
from spacerobot.planar import layout as C


def test_cnn_pack_layout():
    """Every CNN gain lands in its ``CP_*`` slot (distinct values, so no two slots swap)."""
    c = CNNL2Controller(
        k1=1.5, k2=2.5, eta1=3.5, eta2=4.5, xi1=5.5, xi2=6.5, rho1=7.5, order=4,
        derivative="filter", filter_time=0.02,
    )  # fmt: skip
    cp = C.pack_controller(c)
    assert cp.shape == (C.CP_SIZE,) and cp.dtype == np.float64
    expected = {
        C.CP_KIND: C.KIND_CNN, C.CP_K1: 1.5, C.CP_K2: 2.5, C.CP_ETA1: 3.5, C.CP_ETA2: 4.5,
        C.CP_XI1: 5.5, C.CP_XI2: 6.5, C.CP_RHO1: 7.5, C.CP_NETWORKS: 1.0, C.CP_FILTER: 1.0,
        C.CP_TAU_F: 0.02, C.CP_ORDER: 4.0, C.CP_KP: 0.0, C.CP_KD: 0.0,
    }  # fmt: skip
    for slot, value in expected.items():
        assert cp[slot] == value, slot
    flags = C.pack_controller(CNNL2Controller(networks=False))
    assert flags[C.CP_NETWORKS] == 0.0 and flags[C.CP_FILTER] == 0.0
    assert np.array_equal(C.pack_controller(Backstepping()), flags)


@pytest.mark.parametrize(("cls", "kind"), [(TaskSpacePD, C.KIND_PD), (ComputedTorque, C.KIND_CT)])
def test_baseline_pack_layout(cls, kind):
    """The baselines pack their kind, kp and kd and nothing else."""
    cp = C.pack_controller(cls(kp=12.0, kd=3.0))
    assert cp.shape == (C.CP_SIZE,)
    assert (cp[C.CP_KIND], cp[C.CP_KP], cp[C.CP_KD]) == (kind, 12.0, 3.0)
    rest = np.delete(cp, [C.CP_KIND, C.CP_KP, C.CP_KD])
    assert np.all(rest == 0.0)
    assert C.network_size(cls(), 2) == 0 and C.n_states(cls(), 2) == 0


def test_network_size_of_the_paper_robot():
    """The velocity-free map has 18 channels for n = 2, so L = 1 + 3 x 18 = 55 (Table 1) and
    the controller integrates L (2 + n) = 220 weights (plus n filter states with option B)."""
    c = CNNL2Controller()
    assert C.n_inputs(c.input_map, 2) == 18 and C.network_size(c, 2) == 55
    assert C.n_states(c, 2) == 220
    assert C.n_states(CNNL2Controller(derivative="filter"), 2) == 222


def test_input_map_pack_layout():
    """``pack_inputs`` stores the scales and the reference's (c, R, R omega) in its slots;
    explicit centre/radius/speed override the reference's; the acceleration scale is
    (R omega)^2 / R = R omega^2 (spec 2.3)."""
    scale = (np.array([0.1, -0.2]), 2.0, 3.0)
    ip = C.pack_inputs(InputMap(kind="velocity", z1_scale=0.2, qd_scale=1.5, z1d_scale=0.7), scale)
    assert ip.shape == (C.IP_SIZE,)
    expected = {
        C.IP_KIND: 1.0, C.IP_Z1: 0.2, C.IP_CX: 0.1, C.IP_CY: -0.2, C.IP_R: 2.0, C.IP_V: 3.0,
        C.IP_A: 4.5, C.IP_QD: 1.5, C.IP_Z1D: 0.7,
    }  # fmt: skip
    for slot, value in expected.items():
        assert ip[slot] == value, slot
    own = C.pack_inputs(InputMap(centre=(1.0, 2.0), radius=0.5, speed=0.25), scale)
    assert (own[C.IP_KIND], own[C.IP_CX], own[C.IP_CY]) == (0.0, 1.0, 2.0)
    assert (own[C.IP_R], own[C.IP_V], own[C.IP_A]) == (0.5, 0.25, 0.125)


def test_input_map_centre_must_be_planar():
    """A 3-D centre cannot scale a planar robot's inputs: the message names the field."""
    with pytest.raises(ValueError, match=r"input_map\.centre: a planar robot needs 2 values"):
        C.pack_inputs(InputMap(centre=(1.0, 2.0, 3.0)), (np.zeros(2), 1.0, 1.0))


@pytest.mark.parametrize(
    "controller",
    [CNNL2Controller(k_null=1.0), CNNL2Controller(fd_step=1e-5), TaskSpacePD(null_damping=2.0),
     ComputedTorque(null_stiffness=1.0)],
)  # fmt: skip
def test_spatial_fields_refused(controller):
    """The planar law has no null-space term: a spatial-only field is refused by name."""
    with pytest.raises(ValueError, match=r"controller\.\w+: acts on spatial robots only"):
        C.check_controller(controller)
