"""The single-state fast path of the spatial forward dynamics: after its first call the kernel
compiles no other version, and every other kind of input (another dtype or byte order, a list,
a read-only or strided view, a batch) is refused by the dispatcher and takes the general path,
with the same numbers as the native float64 call (the float32 one up to its rounding)."""

from __future__ import annotations

import numpy as np
import pytest

import spacerobot as sr
from spacerobot.spatial import _kernels
from spacerobot.spatial import dynamics as sd


def test_other_inputs_take_the_general_path_with_the_same_numbers() -> None:
    robot = sr.load_urdf(sr.model_path("satellite_7dof"))
    q = robot.neutral_configuration()
    q[7:] = np.linspace(-0.4, 0.6, robot.n_joints)
    v = np.linspace(-0.2, 0.3, robot.nv)
    tau = np.linspace(1.0, -1.0, robot.n_joints)
    a = sd.forward_dynamics(robot, q, v, tau)
    assert sd._ABA_ONE_READY and len(_kernels.aba_one.signatures) == 1
    ro = q.copy()
    ro.flags.writeable = False
    strided = np.repeat(q, 2)[::2]
    for other in (q.astype(">f8"), list(q), ro, strided, q[None, :]):
        assert np.array_equal(np.ravel(sd.forward_dynamics(robot, other, v, tau)), a)
    q32 = q.astype(np.float32)
    assert np.array_equal(
        sd.forward_dynamics(robot, q32, v, tau),
        sd.forward_dynamics(robot, q32.astype(float), v, tau),
    )
    assert len(_kernels.aba_one.signatures) == 1  # nothing else was compiled
    with pytest.raises(ValueError, match="q: expected real numbers, got complex numbers"):
        sd.forward_dynamics(robot, q.astype(complex), v, tau)
    with pytest.raises(ValueError, match="qd: expected shape"):
        sd.forward_dynamics(robot, q, v[:-1], tau)
