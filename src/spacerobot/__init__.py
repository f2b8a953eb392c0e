"""spacerobot: free-floating space robots, verified dynamics and the CNN L2-gain controller.

The public API is exactly what this module re-exports.
"""

from spacerobot.dynamics import (
    center_of_mass,
    end_effector,
    end_effector_jacobian,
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
from spacerobot.robot import PlanarRobot, paper2015, planar_robot
from spacerobot.simulation import PlantResult, simulate_plant

__version__ = "0.1.0"

__all__ = [
    "PlanarRobot",
    "PlantResult",
    "__version__",
    "center_of_mass",
    "end_effector",
    "end_effector_jacobian",
    "forward_dynamics",
    "generalized_jacobian",
    "kinetic_energy",
    "mass_matrix",
    "momentum",
    "nonlinear_terms",
    "paper2015",
    "planar_robot",
    "reduced_inertia",
    "reduced_nonlinear_terms",
    "simulate_plant",
    "zero_momentum_base_velocity",
]
