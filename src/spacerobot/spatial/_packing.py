"""The packed layout of a spatial robot, shared by the model (which packs) and the kernels.

:attr:`SpatialRobot.packed` is ``(tree, geom, frames)``: ``tree`` (n+1, 2) holds the parent and
the joint type code (``BASE``, ``REVOLUTE``, ``PRISMATIC``) per body; ``geom`` (n+1,
``G_WIDTH``) the joint origin rotation ``G_R`` (9, row-major) and position ``G_P`` (3), the axis
``G_A`` (3), ``G_K`` = Ro [a]x (9), ``G_B`` = Ro a (3), the mass ``G_M``, the CoM ``G_C`` (3)
and the inertia about it ``G_I`` (9); ``frames`` (n+1+k, 13) the body and placement of every
frame. Pure Python: packing a robot compiles nothing.
"""

BASE = 0
REVOLUTE = 1
PRISMATIC = 2

# geom columns
G_R = 0
G_P = 9
G_A = 12
G_K = 15
G_B = 24
G_M = 27
G_C = 28
G_I = 31
G_WIDTH = 40
