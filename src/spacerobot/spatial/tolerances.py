"""The spatial engine's numerical tolerances, one place for the model, the loader and the checks.

Each is relative to the scale of what it tests (the largest entry of an inertia, of a mass
matrix's diagonal), so that a robot of any size is judged alike.
"""

from __future__ import annotations

__all__ = ["PSD_TOL", "ROT_TOL", "SINGULAR_TOL"]

#: Orthonormality of joint origins and frame placements (absolute, on rotation entries).
ROT_TOL = 1e-9
#: Relative tolerance on inertia eigenvalues and symmetry.
PSD_TOL = 1e-12
#: Relative tolerance of the mass-matrix regularity check.
SINGULAR_TOL = 1e-12
