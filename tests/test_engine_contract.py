"""The engines' contract (:mod:`spacerobot.engines`), checked on every engine as Gymnasium's
``check_env`` checks an environment: each engine package exports exactly the face, with the
signatures of the Protocol, and its functions behave as the contract says on a small robot of
its kind. Also the import rules the contract rests on: no front module imports an engine,
and the package's import graph has no circle."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import spacerobot as sr
from spacerobot import engines
from spacerobot.engines import CLOSED_FORM, FACE, Engine, engine, engine_for

SRC = Path(sr.__file__).parent
KINDS = engines.kinds()
CALLABLES = [name for name in FACE if callable(getattr(Engine, name, None))]


def _parameters(fn: object, drop_self: bool = False) -> list[tuple[str, object, object]]:
    """(name, kind, default) of each parameter of ``fn`` (annotations aside)."""
    params = list(inspect.signature(fn).parameters.values())  # type: ignore[arg-type]
    if drop_self:
        params = params[1:]
    return [(p.name, p.kind, p.default) for p in params]


# --------------------------------------------------------------------------- the face


@pytest.mark.parametrize("kind", KINDS)
def test_an_engine_exports_exactly_the_face(kind: str) -> None:
    module = engine(kind)
    assert sorted(module.__all__) == sorted(FACE)  # type: ignore[attr-defined]
    for name in FACE:
        assert hasattr(module, name), f"{kind} engine lacks {name}"
    assert module.KIND == kind
    assert isinstance(module.MIN_LANES, int) and module.MIN_LANES >= 1
    assert isinstance(module.METRIC_KEYS, tuple)


@pytest.mark.parametrize("name", CALLABLES)
def test_every_engine_has_the_protocol_signature(name: str) -> None:
    expected = _parameters(getattr(Engine, name), drop_self=True)
    for kind in KINDS:
        assert _parameters(getattr(engine(kind), name)) == expected, f"{kind}.{name}"


@pytest.mark.parametrize("name", CLOSED_FORM)
def test_the_closed_forms_share_their_signatures(name: str) -> None:
    first = _parameters(getattr(engine(KINDS[0]).closed_form, name))
    for kind in KINDS[1:]:
        assert _parameters(getattr(engine(kind).closed_form, name)) == first, f"{kind}.{name}"


def test_the_protocol_lists_what_the_face_lists() -> None:
    declared = set(Engine.__annotations__) | {
        name for name, value in vars(Engine).items() if inspect.isfunction(value)
    }
    assert {name for name in declared if not name.startswith("_")} == set(FACE)


def test_the_robot_names_its_engine() -> None:
    for kind in KINDS:
        module = engine(kind)
        assert module.Robot.ENGINE == engines.ENGINES[kind]
    planar, spatial = sr.paper2015(), sr.satellite_7dof()
    assert engine_for(planar) is engine("planar") and engine_for(spatial) is engine("spatial")
    s = sr.paper_scenario("C1", t_final=0.1)
    assert engine_for(s) is engine("planar") and s.kind == "planar"


def test_engine_for_refuses_anything_else_in_one_short_line() -> None:
    with pytest.raises(ValueError, match=r"^robot: expected a PlanarRobot or a SpatialRobot") as e:
        engine_for(list(range(10_000)))
    assert len(str(e.value)) < 300 and "\n" not in str(e.value)
    with pytest.raises(ValueError, match="kind: unknown 'conical'"):
        engine("conical")


# --------------------------------------------------------------------------- behaviour


def _robots() -> dict[str, tuple[object, np.ndarray, np.ndarray]]:
    """A robot of each kind with a regular state (q, qd)."""
    rng = np.random.default_rng(3)
    planar = sr.paper2015()
    qp = np.array([0.1, -0.2, 0.3, 0.7, 1.9])
    spatial = sr.satellite_7dof()
    qs = spatial.neutral_configuration().copy()
    qs[7:] = rng.uniform(-1.0, 1.0, spatial.n_joints)
    return {
        "planar": (planar, qp, rng.normal(size=5)),
        "spatial": (spatial, qs, rng.normal(size=spatial.nv)),
    }


@pytest.mark.parametrize("kind", KINDS)
def test_the_dynamics_keep_the_batch_dimension(kind: str) -> None:
    robot, q, qd = _robots()[kind]
    e = engine(kind)
    n = robot.n_joints  # type: ignore[attr-defined]
    Q, QD, TAU = np.stack([q, q]), np.stack([qd, qd]), np.zeros((2, n))
    single = {
        "mass_matrix": e.mass_matrix(robot, q),
        "forward_dynamics": e.forward_dynamics(robot, q, qd, np.zeros(n)),
        "generalized_jacobian": e.generalized_jacobian(robot, q),
        "center_of_mass": e.center_of_mass(robot, q),
    }
    batch = {
        "mass_matrix": e.mass_matrix(robot, Q),
        "forward_dynamics": e.forward_dynamics(robot, Q, QD, TAU),
        "generalized_jacobian": e.generalized_jacobian(robot, Q),
        "center_of_mass": e.center_of_mass(robot, Q),
    }
    for name, value in single.items():
        assert batch[name].shape == (2, *value.shape), name
        np.testing.assert_array_equal(batch[name][1], value, err_msg=name)


@pytest.mark.parametrize("kind", KINDS)
def test_the_closed_forms_equal_the_compiled_functions(kind: str) -> None:
    """Positions bit for bit where the engine promises it, and to 1e-12 m otherwise."""
    robot, q, _ = _robots()[kind]
    e = engine(kind)
    T = e.closed_form.frame_pose(robot, q)
    np.testing.assert_allclose(T, e.end_effector_pose(robot, q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        e.closed_form.center_of_mass(robot, q), e.center_of_mass(robot, q), rtol=0, atol=1e-12
    )


@pytest.mark.parametrize("kind", KINDS)
def test_a_run_follows_the_contract(kind: str) -> None:
    s = (
        sr.paper_scenario("C1", t_final=0.2)
        if kind == "planar"
        else sr.circle_scenario("satellite_7dof", t_final=0.05)
    )
    e = engine_for(s)
    q0, note = e.start(s)
    assert q0 == s.initial_condition.q0 and (note is None or isinstance(note, str))
    hash(e.structure(s))
    assert e.lanes() >= 1
    r = e.simulate(s)
    assert isinstance(r, sr.SimulationResult) and r.status == "success"
    from spacerobot.simulation.result import metric_names

    assert tuple(r.metrics) == metric_names(kind)
    assert set(e.METRIC_KEYS) <= set(r.metrics)
    many = e.simulate_many([s] * max(e.MIN_LANES, 1))
    for other in many:
        for key, value in r.data.items():
            np.testing.assert_array_equal(other.data[key], value, err_msg=key)


@pytest.mark.parametrize("kind", KINDS)
def test_check_refuses_a_reference_of_the_other_kind(kind: str) -> None:
    s = (
        sr.paper_scenario("C1", t_final=0.2)
        if kind == "planar"
        else sr.circle_scenario("satellite_7dof", t_final=0.05)
    )
    other = (
        sr.Circle3D(centre=(0.0, 0.0, 0.0)) if kind == "planar" else sr.Circle(centre=(0.0, 0.0))
    )
    with pytest.raises(ValueError, match=r"^reference: a .* needs a"):
        dataclasses.replace(s, reference=other)


# --------------------------------------------------------------------------- imports


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(path: Path, *, type_checking: bool) -> set[str]:
    """Modules of the package that ``path`` imports (at any depth of the file), with their
    parent packages; the imports under ``if TYPE_CHECKING:`` only if asked for."""
    tree = ast.parse(path.read_text())
    modules = {_module_name(p) for p in SRC.rglob("*.py")}
    skip: set[int] = set()
    if not type_checking:
        for node in ast.walk(tree):
            if isinstance(node, ast.If) and _is_type_checking(node):
                skip.update(id(n) for child in node.body for n in ast.walk(child))
    found: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [
                f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module
                for a in node.names
            ]
        for name in names:
            if not name.startswith("spacerobot"):
                continue
            parts = name.split(".")
            found.update(".".join(parts[:k]) for k in range(1, len(parts) + 1))
    return found & modules


def test_no_front_module_imports_an_engine() -> None:
    allowed = {"spacerobot.engines", "spacerobot"}
    offenders = []
    for path in sorted(SRC.rglob("*.py")):
        name = _module_name(path)
        if name.startswith(("spacerobot.planar", "spacerobot.spatial")) or name in allowed:
            continue
        bad = sorted(
            m
            for m in _imports(path, type_checking=True)
            if m.startswith(("spacerobot.planar", "spacerobot.spatial"))
        )
        if bad:
            offenders.append(f"{name} imports {', '.join(bad)}")
    assert offenders == []


def test_the_import_graph_has_no_circle() -> None:
    graph = {_module_name(p): _imports(p, type_checking=False) for p in SRC.rglob("*.py")}
    for name, edges in graph.items():
        edges.discard(name)
        # a module's own packages are initialised before it: not edges of its own
        parts = name.split(".")
        edges.difference_update(".".join(parts[:k]) for k in range(1, len(parts)))
    state: dict[str, int] = {}
    circle: list[str] = []

    def visit(node: str, path: list[str]) -> bool:
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                circle.extend([*path[path.index(nxt) :], nxt] if nxt in path else [node, nxt])
                return True
            if state.get(nxt) is None and visit(nxt, [*path, nxt]):
                return True
        state[node] = 2
        return False

    for start in sorted(graph):
        if state.get(start) is None and visit(start, [start]):
            break
    assert circle == [], " -> ".join(circle)


def test_the_graph_check_finds_a_planted_circle(tmp_path: Path, monkeypatch) -> None:
    """The circle test can fail: two modules that import each other are found."""
    pkg = tmp_path / "spacerobot"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from spacerobot import b\n")
    (pkg / "b.py").write_text("from spacerobot.a import f\n")
    monkeypatch.setattr(sys.modules[__name__], "SRC", pkg)
    with pytest.raises(
        AssertionError, match=re.escape("spacerobot.a -> spacerobot.b -> spacerobot.a")
    ):
        test_the_import_graph_has_no_circle()
