"""The planar engine: the paper's free-floating robots in the plane.

Modules: ``model`` (the robot as data), ``dynamics`` (public functions), ``_kernels``
(compiled), ``closed_form`` (readable kinematics for checks that compile nothing), ``plant``
(open loop), ``layout`` and ``engine`` (the closed loop's packing and driver), ``_loop`` and
``_inputs`` (the compiled closed loop and network inputs). Use them through the top-level API:
``spacerobot.paper2015``, ``spacerobot.mass_matrix``, ``spacerobot.simulate``.
"""
