"""The spatial engine: 3-D free-floating robots, URDF kinematic trees, compiled dynamics and loop.

The base is a free-floating rigid body with a unit-quaternion attitude; the arms form any tree
of revolute, continuous and prismatic joints. Conventions are Pinocchio's free-flyer ones (see
:mod:`spacerobot.spatial.model`). This package's names are the engine face of
:class:`spacerobot.engines.Engine`, imported on first use; the front reaches them through
:func:`spacerobot.engines.engine_for`. Modules: ``model`` (the robot as data), ``urdf``
(loading), ``build`` (robots from numbers), ``dynamics`` (public functions), ``_kernels``
(compiled), ``closed_form`` (readable kinematics for checks that compile nothing), ``plant``
(open loop), ``checks`` (a scenario's checks and defaults), ``layout`` and ``engine`` (the
closed loop's packing and driver), ``_loop`` (the compiled closed loop). Use them through the
top-level API: ``spacerobot.load_urdf``, ``spacerobot.mass_matrix``, ``spacerobot.simulate``.
"""

from __future__ import annotations

from spacerobot._lazy import lazy

KIND = "spatial"

_FACE: dict[str, str] = {
    "closed_form": "spacerobot.spatial.closed_form",
    "Robot": "spacerobot.spatial.model:SpatialRobot",
    "MIN_LANES": "spacerobot.spatial.engine",
    "METRIC_KEYS": "spacerobot.spatial.engine",
    **{
        name: "spacerobot.spatial.dynamics"
        for name in (
            "end_effector", "end_effector_pose", "end_effector_jacobian", "mass_matrix",
            "nonlinear_terms", "forward_dynamics", "base_actuated_dynamics", "generalized_jacobian", "reduced_inertia",
            "reduced_nonlinear_terms", "zero_momentum_base_velocity", "momentum",
            "center_of_mass", "kinetic_energy", "configuration_derivative",
        )
    },
    "simulate_plant": "spacerobot.spatial.plant",
    "check": "spacerobot.spatial.checks",
    "start": "spacerobot.spatial.checks",
    "metrics": "spacerobot.spatial.engine",
    "simulate": "spacerobot.spatial.engine",
    "simulate_many": "spacerobot.spatial.engine",
    "structure": "spacerobot.spatial.engine",
    "network_size": "spacerobot.spatial.engine",
    "compile_notice": "spacerobot.spatial.engine",
    "lanes": "spacerobot.spatial.engine",
    "stepping": "spacerobot.spatial.stepwise:Plant",
}  # fmt: skip

__all__ = ["KIND", *_FACE]

__getattr__ = lazy(__name__, _FACE)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_FACE))
