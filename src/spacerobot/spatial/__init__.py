"""The spatial engine: 3-D free-floating robots, URDF kinematic trees, compiled dynamics and loop.

The base is a free-floating rigid body with a unit-quaternion attitude; the arms form any tree
of revolute, continuous and prismatic joints. Conventions are Pinocchio's free-flyer ones (see
:mod:`spacerobot.spatial.model`). Modules: ``model`` (the robot as data), ``urdf`` (loading),
``dynamics`` (public functions), ``_kernels`` (compiled), ``plant`` (open loop), ``layout`` and
``engine`` (the closed loop's packing and driver), ``_loop`` (the compiled closed loop). Use
them through the top-level API: ``spacerobot.load_urdf``, ``spacerobot.mass_matrix``,
``spacerobot.simulate``.
"""
