"""The engines' contract: what the front asks of an engine, and the one place that finds it.

An engine is a package (:mod:`spacerobot.planar`, :mod:`spacerobot.spatial`) whose
``__init__`` exports exactly the face :class:`Engine` names: the robot type, the dynamics
functions, the open-loop plant, the scenario checks and the closed loop. The robot class names
its engine in a class attribute ``ENGINE`` (the package's import path), so :func:`engine_for`
imports nothing up front and no front module imports an engine: the front asks, the engines
answer. ``tests/test_engine_contract.py`` checks that every engine exposes the face with the
same signatures (in the manner of Gymnasium's ``check_env``).

Glossary
--------
face       : the names of :data:`FACE`, what every engine exports.
structure  : what the runs of one compiled batch share (:meth:`Engine.structure`).
lanes      : runs per compiled batch on this machine (:meth:`Engine.lanes`).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spacerobot._validate import shown

if TYPE_CHECKING:  # the front's own types, for the signatures only
    from spacerobot.simulation.result import PlantResult, SimulationResult
    from spacerobot.simulation.scenario import Scenario

__all__ = ["BY_TYPE", "CLOSED_FORM", "ENGINES", "FACE", "Engine", "engine", "engine_for", "kinds"]

Array = NDArray[np.float64]

#: Every engine by kind: the import path of its package (the value of its robots' ``ENGINE``).
ENGINES: Mapping[str, str] = {"planar": "spacerobot.planar", "spatial": "spacerobot.spatial"}


class Engine(Protocol):
    """The face of an engine package (its ``__init__`` exports exactly these names).

    Every function takes the engine's own robots (:attr:`Robot`) and scenarios of them.
    Dynamics functions take one state (``q`` of shape ``(nq,)``) or a batch (``(N, nq)``)
    and return arrays with the same leading dimension; see each engine's ``dynamics`` module
    for its coordinates. Options that one engine's robots cannot have (a named ``frame`` of a
    planar robot, which has one end-effector) are refused with a ValueError naming them.
    """

    #: "planar" or "spatial".
    KIND: str
    #: The robot class of the engine.
    Robot: type
    #: The fewest runs of one structure that :meth:`simulate_many` batches together.
    MIN_LANES: int
    #: The metric keys the engine adds to the common ones (:meth:`metrics`).
    METRIC_KEYS: tuple[str, ...]
    #: Readable kinematics of one configuration in plain Python, compiling nothing (for the
    #: checks and defaults made before a run): at least ``frame_pose(robot, q, frame=None)``,
    #: the pose (4, 4) of the end-effector (or ``frame``), and ``center_of_mass(robot, q)``,
    #: equal to the compiled functions' (positions bit for bit).
    closed_form: Any

    # -- dynamics -------------------------------------------------------------------------
    def end_effector(self, robot: Any, q: ArrayLike, *, frame: str | None = None) -> Array:
        """End-effector (or ``frame``) position in the world frame."""

    def end_effector_pose(self, robot: Any, q: ArrayLike, *, frame: str | None = None) -> Array:
        """Homogeneous pose (4, 4) of the end-effector (or ``frame``)."""

    def end_effector_jacobian(
        self,
        robot: Any,
        q: ArrayLike,
        *,
        frame: str | None = None,
        reference: str = "local_world_aligned",
    ) -> Array:
        """Jacobian ``[J_b | J_m]`` of the end-effector."""

    def mass_matrix(self, robot: Any, q: ArrayLike) -> Array:
        """Generalized inertia H(q)."""

    def nonlinear_terms(self, robot: Any, q: ArrayLike, qd: ArrayLike) -> Array:
        """Coriolis, centrifugal and gyroscopic terms c(q, qd)."""

    def forward_dynamics(
        self, robot: Any, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, *,
        base_wrench: ArrayLike | None = None,
    ) -> Array:  # fmt: skip
        """Generalized accelerations under joint torques (and a base wrench, base axes)."""

    def base_actuated_dynamics(
        self, robot: Any, actuation: Any, q: ArrayLike, qd: ArrayLike, tau: ArrayLike,
        command: ArrayLike, *, wheel_speeds: ArrayLike | None = None,
    ) -> tuple[Array, Array, Array]:  # fmt: skip
        """Accelerations, wheel accelerations and the base wrench under a base actuator's
        command, limits applied."""

    def generalized_jacobian(
        self, robot: Any, q: ArrayLike, *, frame: str | None = None, position_only: bool = False
    ) -> Array:
        """Generalized Jacobian J* of the end-effector."""

    def reduced_inertia(self, robot: Any, q: ArrayLike) -> Array:
        """Zero-momentum reduced inertia H*."""

    def reduced_nonlinear_terms(self, robot: Any, q: ArrayLike, qd_m: ArrayLike) -> Array:
        """Zero-momentum reduced bias c*."""

    def zero_momentum_base_velocity(self, robot: Any, q: ArrayLike, qd_m: ArrayLike) -> Array:
        """Base velocity of zero total momentum for joint rates qd_m."""

    def momentum(
        self, robot: Any, q: ArrayLike, qd: ArrayLike, *, wheels: Any = None,
        wheel_speeds: ArrayLike | None = None,
    ) -> tuple[Array, Array]:  # fmt: skip
        """Linear and angular momentum about the world origin (with reaction wheels')."""

    def center_of_mass(self, robot: Any, q: ArrayLike) -> Array:
        """System centre of mass."""

    def kinetic_energy(self, robot: Any, q: ArrayLike, qd: ArrayLike) -> Array:
        """Kinetic energy."""

    def configuration_derivative(self, robot: Any, q: ArrayLike, qd: ArrayLike) -> Array:
        """dq/dt for the velocity qd."""

    # -- open loop --------------------------------------------------------------------------
    def simulate_plant(
        self,
        robot: Any,
        tau: Any,
        *,
        q0: ArrayLike,
        qd_m0: ArrayLike | None = None,
        qd0: ArrayLike | None = None,
        t_final: float,
        dt: float = 1e-3,
        log_every: int = 1,
        **options: Any,
    ) -> PlantResult:
        """The free-floating robot under joint torques (see :func:`spacerobot.simulate_plant`)."""

    # -- closed loop ------------------------------------------------------------------------
    def check(self, scenario: Scenario) -> None:
        """The engine's checks of a scenario (raises ValueError naming the field)."""

    def start(self, scenario: Scenario) -> tuple[tuple[float, ...], str | None]:
        """The scenario's initial configuration with the engine's defaults filled in, and one
        line saying how a default start was chosen where it is not the plain one (else
        None)."""

    def metrics(self, scenario: Scenario, data: Mapping[str, Array]) -> dict[str, Any]:
        """The metrics of :attr:`METRIC_KEYS` of a run's series."""

    def simulate(self, scenario: Scenario) -> SimulationResult:
        """One closed-loop run (compiled)."""

    def simulate_many(self, scenarios: Sequence[Scenario]) -> list[SimulationResult]:
        """Runs of one :meth:`structure`, bit for bit as :meth:`simulate` of each."""

    def structure(self, scenario: Scenario) -> tuple[Any, ...]:
        """What the runs of one compiled batch share."""

    def compile_notice(self, scenario: Scenario) -> str | None:
        """One line saying what a run of the scenario compiles first and about how long it
        takes, where numba's cache does not hold it yet; else None."""

    def network_size(self, scenario: Scenario) -> tuple[int, int]:
        """``(p, L)``: the network input's channels and the basis length of the scenario's
        controller ((0, 0) without networks)."""

    def lanes(self) -> int:
        """Runs per compiled batch on this machine."""

    def stepping(self, scenario: Scenario, period: float) -> Any:
        """The scenario's plant stepped from Python (:class:`spacerobot.simulation.stepper.
        Stepper`): ``observe(k)``, ``advance(k0, k1, applied, command, last)``,
        ``reference(k)``, ``result(code, k, why, note)``, ``period`` and ``delay`` (steps);
        ``period`` (s) where the scenario has no sampling."""


#: What each engine's ``closed_form`` offers at least (compiling nothing).
CLOSED_FORM: tuple[str, ...] = ("frame_pose", "center_of_mass")

#: The names of the face, in the order of :class:`Engine`.
FACE: tuple[str, ...] = (
    "KIND",
    "Robot",
    "MIN_LANES",
    "METRIC_KEYS",
    "closed_form",
    "end_effector",
    "end_effector_pose",
    "end_effector_jacobian",
    "mass_matrix",
    "nonlinear_terms",
    "forward_dynamics",
    "base_actuated_dynamics",
    "generalized_jacobian",
    "reduced_inertia",
    "reduced_nonlinear_terms",
    "zero_momentum_base_velocity",
    "momentum",
    "center_of_mass",
    "kinetic_energy",
    "configuration_derivative",
    "simulate_plant",
    "check",
    "start",
    "metrics",
    "simulate",
    "simulate_many",
    "structure",
    "network_size",
    "compile_notice",
    "lanes",
    "stepping",
)

#: The engine of each robot class seen so far (one dict lookup a call): the front's hot paths
#: read it inline, ``(BY_TYPE.get(type(robot)) or engine_for(robot))``, then ask the engine.
BY_TYPE: dict[type, Any] = {}


def kinds() -> tuple[str, ...]:
    """The engines' kinds, ``("planar", "spatial")``."""
    return tuple(ENGINES)


def engine(kind: str) -> Engine:
    """The engine of a kind (``"planar"`` or ``"spatial"``), imported on first use."""
    path = ENGINES.get(kind) if isinstance(kind, str) else None
    if path is None:
        raise ValueError(f"kind: unknown {shown(kind)}; choose one of {', '.join(ENGINES)}")
    out: Engine = importlib.import_module(path)
    return out


def engine_for(obj: Any) -> Engine:
    """The engine of a robot, or of a scenario's robot.

    Parameters
    ----------
    obj : robot or Scenario
        A :class:`~spacerobot.planar.model.PlanarRobot`, a
        :class:`~spacerobot.spatial.model.SpatialRobot`, or anything with a ``robot``
        attribute holding one.

    Returns
    -------
    Engine
        The engine package named by the robot class's ``ENGINE``.

    Raises
    ------
    ValueError
        If ``obj`` is neither a robot nor holds one.
    """
    found: Engine | None = BY_TYPE.get(type(obj))
    if found is not None:
        return found
    path = getattr(type(obj), "ENGINE", None)
    if isinstance(path, str) and path in ENGINES.values():
        found = BY_TYPE[type(obj)] = importlib.import_module(path)
        return found
    robot = getattr(obj, "robot", None)
    if robot is not None and getattr(type(robot), "ENGINE", None) in ENGINES.values():
        return engine_for(robot)
    raise ValueError(f"robot: expected a PlanarRobot or a SpatialRobot, got {shown(obj)}")
