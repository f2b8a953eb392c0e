"""spacerobot: free-floating space robots, verified dynamics and the CNN L2-gain controller.

One API for planar and spatial robots: the type of the robot picks the compiled engine.

>>> import spacerobot as sr
>>> result = sr.simulate(sr.paper_scenario("C1"))                 # planar, the paper's case C1
>>> result = sr.simulate(sr.circle_scenario("satellite_7dof"))    # spatial, a 3-D circle

The public API is exactly what this module exports (``__all__``). Its names are imported on
first use (PEP 562), so ``import spacerobot`` stays fast and compiles nothing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from spacerobot._lazy import lazy

__version__ = "0.3.0"

# public name -> module that defines it
_EXPORTS: dict[str, str] = {
    # simulating
    "simulate": "spacerobot.simulation.runner",
    "simulate_batch": "spacerobot.simulation.runner",
    "Scenario": "spacerobot.simulation.scenario",
    "InitialCondition": "spacerobot.simulation.scenario",
    "SimulationResult": "spacerobot.simulation.result",
    "simulate_plant": "spacerobot.plant",
    "PlantResult": "spacerobot.simulation.result",
    # named scenarios, files, uncertainty
    "paper_scenario": "spacerobot.scenarios",
    "circle_scenario": "spacerobot.scenarios",
    "PAPER_CASES": "spacerobot.scenarios",
    "ROBOT_PRESETS": "spacerobot.scenarios",
    "load_scenario": "spacerobot.config",
    "load_scenario_file": "spacerobot.config",
    "InputError": "spacerobot.config.errors",
    "true_robot": "spacerobot.uncertainty",
    # robots
    "PlanarRobot": "spacerobot.planar.model",
    "planar_robot": "spacerobot.planar.model",
    "PAPER_Q0": "spacerobot.planar.model",
    "paper2015": "spacerobot.planar.model",
    "SpatialRobot": "spacerobot.spatial.model",
    "spatial_robot": "spacerobot.spatial.build",
    "random_spatial_robot": "spacerobot.spatial.build",
    "from_planar": "spacerobot.spatial.build",
    "load_urdf": "spacerobot.spatial.urdf",
    "model_path": "spacerobot.spatial.urdf",
    "satellite_7dof": "spacerobot.spatial.urdf",
    "satellite_two_arms": "spacerobot.spatial.urdf",
    "Spacecraft": "spacerobot.spatial.mount",
    "Mount": "spacerobot.spatial.mount",
    "mount": "spacerobot.spatial.mount:mount",
    # base actuation and base control (data; the engines act on them where wired)
    "FreeFloating": "spacerobot.actuation",
    "BaseWrench": "spacerobot.actuation",
    "ReactionWheels": "spacerobot.actuation",
    "Thrusters": "spacerobot.actuation",
    "AttitudeHold": "spacerobot.actuation",
    "PoseHold": "spacerobot.actuation",
    # controllers
    "CNNL2Controller": "spacerobot.control.controllers",
    "Backstepping": "spacerobot.control.controllers",
    "TaskSpacePD": "spacerobot.control.controllers",
    "ComputedTorque": "spacerobot.control.controllers",
    "InputMap": "spacerobot.control.inputs",
    "PythonController": "spacerobot.control.user",
    "CompiledController": "spacerobot.control.user",
    "compiled_controller": "spacerobot.control.user",
    # sampled-data control
    "Sampling": "spacerobot.simulation.sampling",
    "Measurement": "spacerobot.simulation.sampling",
    "Stepper": "spacerobot.simulation.stepper",
    # references and disturbances
    "Circle": "spacerobot.references",
    "Line": "spacerobot.references",
    "PointToPoint": "spacerobot.references",
    "Lissajous": "spacerobot.references",
    "CallableReference": "spacerobot.references",
    "Circle3D": "spacerobot.references",
    "Point3D": "spacerobot.references",
    "PaperDisturbance": "spacerobot.disturbances",
    "Step": "spacerobot.disturbances",
    "Sinusoid": "spacerobot.disturbances",
    "Noise": "spacerobot.disturbances",
    "Sum": "spacerobot.disturbances",
    "CallableDisturbance": "spacerobot.disturbances",
    "ActuatorFault": "spacerobot.disturbances",
    # dynamics of either robot kind
    "center_of_mass": "spacerobot.dynamics",
    "configuration_derivative": "spacerobot.dynamics",
    "end_effector": "spacerobot.dynamics",
    "end_effector_jacobian": "spacerobot.dynamics",
    "end_effector_pose": "spacerobot.dynamics",
    "forward_dynamics": "spacerobot.dynamics",
    "base_actuated_dynamics": "spacerobot.dynamics",
    "generalized_jacobian": "spacerobot.dynamics",
    "kinetic_energy": "spacerobot.dynamics",
    "mass_matrix": "spacerobot.dynamics",
    "momentum": "spacerobot.dynamics",
    "nonlinear_terms": "spacerobot.dynamics",
    "reduced_inertia": "spacerobot.dynamics",
    "reduced_nonlinear_terms": "spacerobot.dynamics",
    "zero_momentum_base_velocity": "spacerobot.dynamics",
}

__all__ = ["__version__", *sorted(_EXPORTS)]


__getattr__ = lazy(__name__, _EXPORTS)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


if TYPE_CHECKING:  # for type checkers and IDEs: the same names, imported eagerly
    from spacerobot.actuation import (
        AttitudeHold,
        BaseWrench,
        FreeFloating,
        PoseHold,
        ReactionWheels,
        Thrusters,
    )
    from spacerobot.config import load_scenario, load_scenario_file
    from spacerobot.config.errors import InputError
    from spacerobot.control.controllers import (
        Backstepping,
        CNNL2Controller,
        ComputedTorque,
        TaskSpacePD,
    )
    from spacerobot.control.inputs import InputMap
    from spacerobot.control.user import CompiledController, PythonController, compiled_controller
    from spacerobot.disturbances import (
        ActuatorFault,
        CallableDisturbance,
        Noise,
        PaperDisturbance,
        Sinusoid,
        Step,
        Sum,
    )
    from spacerobot.dynamics import (
        base_actuated_dynamics,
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
    from spacerobot.planar.model import PAPER_Q0, PlanarRobot, paper2015, planar_robot
    from spacerobot.plant import simulate_plant
    from spacerobot.references import (
        CallableReference,
        Circle,
        Circle3D,
        Line,
        Lissajous,
        Point3D,
        PointToPoint,
    )
    from spacerobot.scenarios import PAPER_CASES, ROBOT_PRESETS, circle_scenario, paper_scenario
    from spacerobot.simulation.result import PlantResult, SimulationResult
    from spacerobot.simulation.runner import simulate, simulate_batch
    from spacerobot.simulation.sampling import Measurement, Sampling
    from spacerobot.simulation.scenario import InitialCondition, Scenario
    from spacerobot.simulation.stepper import Stepper
    from spacerobot.spatial.build import from_planar, random_spatial_robot, spatial_robot
    from spacerobot.spatial.model import SpatialRobot
    from spacerobot.spatial.mount import Mount, Spacecraft, mount
    from spacerobot.spatial.urdf import load_urdf, model_path, satellite_7dof, satellite_two_arms
    from spacerobot.uncertainty import true_robot
