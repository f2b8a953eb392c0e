"""Tests of the spatial engine's packed layouts (``spacerobot.spatial.layout``).

Every gain lands in its slot, the controllers' *spatial* fields take the spatial defaults
(k_null 1, fd_step 1e-6; PD null damping 1 and stiffness 0; computed torque 2 and 1) when None,
and the planar-only "velocity" map is refused.
"""

from __future__ import annotations

import numpy as np
import pytest

import spacerobot as sr
from spacerobot.spatial import layout as L


def test_cnn_pack_layout_and_spatial_defaults():
    c = sr.CNNL2Controller(k1=1.5, k2=2.5, eta1=3.5, eta2=4.5, xi1=5.5, xi2=6.5, rho1=7.5,
                           order=4, derivative="filter", filter_time=0.02)  # fmt: skip
    cp = L.pack_controller(c)
    assert cp.shape == (L.CP_SIZE,)
    expected = {
        L.CP_KIND: L.KIND_CNN, L.CP_K1: 1.5, L.CP_K2: 2.5, L.CP_ETA1: 3.5, L.CP_ETA2: 4.5,
        L.CP_XI1: 5.5, L.CP_XI2: 6.5, L.CP_RHO1: 7.5, L.CP_NETWORKS: 1.0, L.CP_FILTER: 1.0,
        L.CP_TAU_F: 0.02, L.CP_ORDER: 4.0, L.CP_K_NULL: 1.0, L.CP_FD_STEP: 1e-6,
    }  # fmt: skip
    for slot, value in expected.items():
        assert cp[slot] == value, slot
    own = L.pack_controller(sr.CNNL2Controller(k_null=0.0, fd_step=1e-5))
    assert (own[L.CP_K_NULL], own[L.CP_FD_STEP]) == (0.0, 1e-5)


@pytest.mark.parametrize(
    ("cls", "kind", "damping", "stiffness"),
    [(sr.TaskSpacePD, L.KIND_PD, 1.0, 0.0), (sr.ComputedTorque, L.KIND_CT, 2.0, 1.0)],
)
def test_baseline_pack_layout(cls, kind, damping, stiffness):
    cp = L.pack_controller(cls(kp=12.0, kd=3.0))
    assert (cp[L.CP_KIND], cp[L.CP_KP], cp[L.CP_KD]) == (kind, 12.0, 3.0)
    assert (cp[L.CP_NULL_KD], cp[L.CP_NULL_KP], cp[L.CP_FD_STEP]) == (damping, stiffness, 1e-6)
    cp = L.pack_controller(cls(null_damping=0.5, null_stiffness=0.25))
    assert (cp[L.CP_NULL_KD], cp[L.CP_NULL_KP]) == (0.5, 0.25)


def test_network_size_of_the_7_joint_arm():
    """p = 2n + m + 9 = 26 channels for n = 7, m = 3, so L = 1 + 3 x 26 = 79."""
    c = sr.CNNL2Controller()
    assert L.n_inputs(c.input_map, 7, 3) == 26 and L.network_size(c, 7, 3) == 79
    assert L.n_states(c, 7, 3) == 79 * 10
    assert L.network_size(sr.TaskSpacePD(), 7, 3) == 0


def test_input_map_pack_layout():
    scale = (np.array([1.0, 2.0, 3.0]), 0.5, 0.25)
    ip = L.pack_inputs(sr.InputMap(z1_scale=0.2), scale)
    assert list(ip) == [0.2, 1.0, 2.0, 3.0, 0.5, 0.25]
    own = L.pack_inputs(sr.InputMap(centre=(0.0, 0.0, 1.0), radius=2.0, speed=3.0), scale)
    assert list(own) == [0.1, 0.0, 0.0, 1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match=r"input_map\.centre: a spatial robot needs 3 values"):
        L.pack_inputs(sr.InputMap(centre=(0.0, 1.0)), scale)


def test_velocity_map_refused():
    c = sr.CNNL2Controller(input_map=sr.InputMap(kind="velocity"), derivative="filter")
    with pytest.raises(ValueError, match=r"controller\.input_map\.kind: spatial robots use"):
        L.check_controller(c)
