"""Spatial (3-D) free-floating robots: URDF kinematic trees, compiled dynamics, simulation.

The base is a free-floating rigid body with a unit-quaternion attitude; the arms form any tree
of revolute, continuous and prismatic joints. Conventions are Pinocchio's free-flyer ones (see
:mod:`spacerobot.spatial.model`); names and batching follow the planar functions of
:mod:`spacerobot.dynamics`, and :func:`from_planar` makes a planar robot a special case.

The public API of this subpackage is exactly what this module re-exports.
"""

from spacerobot.spatial.closed_loop import (
    SpatialCircle,
    SpatialClosedLoopResult,
    SpatialInitialCondition,
    SpatialScenario,
    circle_scenario,
    simulate_closed_loop,
    spatial_true_robot,
)
from spacerobot.spatial.control import (
    SpatialCNNL2Controller,
    SpatialComputedTorque,
    SpatialTaskSpacePD,
)
from spacerobot.spatial.dynamics import (
    center_of_mass,
    configuration_derivative,
    end_effector,
    end_effector_jacobian,
    end_effector_pose,
    forward_dynamics,
    generalized_jacobian,
    kinetic_energy,
    mass_matrix,
    momentum,
    nonlinear_terms,
    reduced_inertia,
    reduced_nonlinear_terms,
    zero_momentum_base_velocity,
)
from spacerobot.spatial.model import (
    JOINT_TYPES,
    LoadReport,
    SingularMassMatrixError,
    SpatialRobot,
    from_planar,
    random_spatial_robot,
    spatial_robot,
)
from spacerobot.spatial.simulation import SpatialResult, SpatialTorqueFunction, simulate_spatial
from spacerobot.spatial.urdf import (
    MIMIC_MODES,
    load_urdf,
    model_path,
    satellite_7dof,
    satellite_two_arms,
)

__all__ = [
    "JOINT_TYPES",
    "MIMIC_MODES",
    "LoadReport",
    "SingularMassMatrixError",
    "SpatialCNNL2Controller",
    "SpatialCircle",
    "SpatialClosedLoopResult",
    "SpatialComputedTorque",
    "SpatialInitialCondition",
    "SpatialResult",
    "SpatialRobot",
    "SpatialScenario",
    "SpatialTaskSpacePD",
    "SpatialTorqueFunction",
    "center_of_mass",
    "circle_scenario",
    "configuration_derivative",
    "end_effector",
    "end_effector_jacobian",
    "end_effector_pose",
    "forward_dynamics",
    "from_planar",
    "generalized_jacobian",
    "kinetic_energy",
    "load_urdf",
    "mass_matrix",
    "model_path",
    "momentum",
    "nonlinear_terms",
    "random_spatial_robot",
    "reduced_inertia",
    "reduced_nonlinear_terms",
    "satellite_7dof",
    "satellite_two_arms",
    "simulate_closed_loop",
    "simulate_spatial",
    "spatial_robot",
    "spatial_true_robot",
    "zero_momentum_base_velocity",
]
