"""The planar engine: the paper's free-floating robots in the plane.

This package's names are the engine face of :class:`spacerobot.engines.Engine`, imported on
first use; the front reaches them through :func:`spacerobot.engines.engine_for`. Modules:
``model`` (the robot as data), ``dynamics`` (public functions), ``_kernels`` (compiled),
``closed_form`` (readable kinematics for checks that compile nothing), ``plant`` (open loop),
``checks`` (a scenario's checks and defaults), ``layout`` and ``engine`` (the closed loop's
packing and driver), ``_loop``, ``_lockstep`` and ``_inputs`` (the compiled closed loop, its
lockstep batch and the network inputs), ``precompile`` (compiling the lockstep kernels in a
child process). Use them through the top-level API: ``spacerobot.paper2015``,
``spacerobot.mass_matrix``, ``spacerobot.simulate``.
"""

from __future__ import annotations

from spacerobot._lazy import lazy

KIND = "planar"

_FACE: dict[str, str] = {
    "closed_form": "spacerobot.planar.closed_form",
    "Robot": "spacerobot.planar.model:PlanarRobot",
    "MIN_LANES": "spacerobot.planar.engine",
    "METRIC_KEYS": "spacerobot.planar.engine",
    **{
        name: "spacerobot.planar.dynamics"
        for name in (
            "end_effector", "end_effector_pose", "end_effector_jacobian", "mass_matrix",
            "nonlinear_terms", "forward_dynamics", "base_actuated_dynamics", "generalized_jacobian", "reduced_inertia",
            "reduced_nonlinear_terms", "zero_momentum_base_velocity", "momentum",
            "center_of_mass", "kinetic_energy", "configuration_derivative",
        )
    },
    "simulate_plant": "spacerobot.planar.plant",
    "check": "spacerobot.planar.checks",
    "start": "spacerobot.planar.checks",
    "metrics": "spacerobot.planar.engine",
    "simulate": "spacerobot.planar.engine",
    "simulate_many": "spacerobot.planar.engine",
    "structure": "spacerobot.planar.engine",
    "network_size": "spacerobot.planar.engine",
    "compile_notice": "spacerobot.planar.engine",
    "lanes": "spacerobot.planar.engine",
    "stepping": "spacerobot.planar.stepwise:Plant",
}  # fmt: skip

__all__ = ["KIND", *_FACE]

__getattr__ = lazy(__name__, _FACE)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_FACE))
