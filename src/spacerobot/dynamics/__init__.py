"""Planar free-floating dynamics (compiled kernels and their public wrappers)."""

from spacerobot.dynamics.planar import (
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

__all__ = [
    "center_of_mass",
    "end_effector",
    "end_effector_jacobian",
    "forward_dynamics",
    "generalized_jacobian",
    "kinetic_energy",
    "mass_matrix",
    "momentum",
    "nonlinear_terms",
    "reduced_inertia",
    "reduced_nonlinear_terms",
    "zero_momentum_base_velocity",
]
