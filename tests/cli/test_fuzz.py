"""Fuzzing the input layer: no input makes the program end with an unhandled exception, hang, or
write a partial results folder.

Scenario dictionaries start from valid bases (every controller, reference and disturbance type)
and are mutated: keys dropped, keys added (random and near-miss names), values replaced by random
JSON-ish values of random types (nan, inf, huge, negative, zero, strings, lists, nested tables,
dates), numbers perturbed, ``type`` tags changed, tables swapped for another type's. The budget is
fixed and the examples are derandomized; they repeat from run to run of one installation and test
selection, but differ between an editable and a regular install (Hypothesis mixes in literals of
the local source modules it has seen imported), so no test here depends on which are drawn.

Known bugs (each reproduced by an ``xfail(strict=True)`` test in ``test_bad_input.py`` or
``test_commands.py``) are kept out of the strategies, and the places say so: finite magnitudes
are capped at ``HUGE`` (overflow in the reference/workspace checks), keys have no control
characters (a newline in a key gives a two-line message), ``gamma`` stays above 1e-150
(ZeroDivisionError in check-gains), and the simulated gains stay where a run does not stop before
its second sample (summary-line TypeError). Widen them when the bugs are fixed.
"""

from __future__ import annotations

import contextlib
import copy
import datetime
import io
import json
import math
import tomllib
from typing import Any

import tomli_w
from hypothesis import HealthCheck, Phase, event, find, given, settings
from hypothesis import strategies as st
from hypothesis.errors import NoSuchExample

from spacerobot.cli import main
from spacerobot.config import (
    InputError,
    ScenarioFile,
    resolve,
    scenario_file_from_dict,
    scenario_from_dict,
)

FUZZ = settings(
    max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
# KNOWN BUG cap: see test_bad_input.py::test_bug_huge_reference_rate and _overflow_warnings
HUGE = 1e30
STATUSES = {"success", "singularity", "nan", "diverged", "torque_limit"}

_CNN = {
    "type": "cnn_l2", "k1": 10.0, "k2": 5.0, "eta1": 0.5, "eta2": 0.7, "xi1": 0.3, "xi2": 0.5,
    "rho1": 2.2, "order": 3, "derivative": "analytic", "filter_time": 0.01,
    "input_map": {"kind": "velocity_free", "z1_scale": 0.1},
}  # fmt: skip
CONTROLLERS = [
    _CNN,
    {**_CNN, "type": "backstepping", "derivative": "filter", "input_map": {"kind": "velocity"}},
    {"type": "pd", "kp": 200.0, "kd": 40.0},
    {"type": "computed_torque", "kp": 100.0, "kd": 20.0},
]
REFERENCES = [
    {"type": "circle", "centre": "paper", "radius": 1.0, "omega": 0.628, "phase": "paper"},
    {"type": "circle", "centre": [0.0, 0.0], "radius": 0.9, "omega": -0.5, "phase": 0.3},
    {
        "type": "line",
        "start": [0.2411810, 0.9659258],
        "end": [0.9, 0.6],
        "duration": 0.5,
        "t_start": 0.1,
    },
    {
        "type": "point_to_point",
        "waypoints": [[0.2411810, 0.9659258], [0.823, 0.801]],
        "segment_time": 0.4,
        "dwell": 0.1,
    },
    {
        "type": "lissajous",
        "centre": [0.0, 1.0],
        "amplitude": [0.25, 0.15],
        "frequency": [0.63, 1.26],
        "phase": [1.57, 0.0],
    },
]
DISTURBANCES = [
    {"type": "paper", "components": [0, 1]},
    {"type": "visible", "amplitude": 5.0, "frequency": 2.0},
    {"type": "step", "joint": 0, "time": 0.5, "magnitude": 1.0},
    {"type": "sinusoid", "joint": 1, "amplitude": 1.0, "frequency": 2.0, "phase": 0.0},
    {"type": "noise", "std": [0.1, 0.2], "sample_time": 0.01, "seed": 3},
]
ROBOT_NUMBERS = {
    "base_mass": 40.0, "base_inertia": 6.667, "b0": 0.5, "link_masses": [3.0, 4.0],
    "link_inertias": [0.25, 0.333], "a": [0.5, 0.5], "b": [0.5, 0.5], "mount_angle": 0.0,
}  # fmt: skip
BASE: dict[str, Any] = {
    "name": "fuzz",
    "t_final": 1.0,
    "dt": 1e-3,
    "integrator": "rk4",
    "log_every": 10,
    "robot": {"preset": "paper2015"},
    "true_robot": {"uncertainty": "paper", "delta": 0.3, "seed": 0},
    "controller": _CNN,
    "reference": REFERENCES[0],
    "disturbance": [DISTURBANCES[0]],
    "faults": [{"joint": 1, "start": 0.5, "effectiveness": 0.7, "bias": 0.1, "end": 0.8}],
    "initial_condition": {"kind": "matched", "q0": [0.0, 0.0, 0.0, 0.785, 2.094]},
    "limits": {
        "torque_limit": 40.0,
        "torque_limit_mode": "saturate",
        "singularity_threshold": 1e-3,
        "divergence_limit": 10.0,
    },
    "outputs": {"log_theta": True, "log_weights": False, "formats": ["csv"], "plot": False},
}
TABLES = {"controller": CONTROLLERS, "reference": REFERENCES}
TAGS = sorted(
    {t["type"] for t in CONTROLLERS + REFERENCES + DISTURBANCES}
    | {"callable", "sum", "zero", "lqr", ""}
)


def _field_names() -> list[str]:
    from spacerobot.config.errors import models_in as _models_in

    names: set[str] = set()
    todo = [ScenarioFile]
    while todo:
        model = todo.pop()
        for name, field in model.model_fields.items():
            names.add(name)
            todo.extend(m for m in _models_in(field.annotation) if m not in todo)
    return sorted(names)


FIELDS = _field_names()

# ------------------------------------------------------------------------------- strategies

finite = st.floats(min_value=-HUGE, max_value=HUGE, allow_nan=False)
special = st.sampled_from(
    [math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, 1e-300, -1e-300, HUGE, -HUGE, 1e-9, -1.0]
)
numbers = st.one_of(finite, special, st.integers(min_value=-(2**62), max_value=2**62))
keys = st.one_of(
    st.sampled_from(FIELDS),
    # KNOWN BUG: no control characters (test_bad_input.py::test_bug_newline_in_key_gives_two_lines)
    st.text(st.characters(blacklist_categories=("Cc", "Cs", "Zl", "Zp")), max_size=8),
    st.builds(
        lambda f, i, c: f[:i] + c + f[i:],
        st.sampled_from(FIELDS),
        st.integers(0, 3),
        st.sampled_from("x_1"),
    ),
)
toml_scalars = st.one_of(
    numbers,
    st.booleans(),
    st.text(max_size=8),
    st.sampled_from([*TAGS, *FIELDS, "paper", "inf", "nan", "1.0"]),
    st.dates(min_value=datetime.date(1, 1, 1)),
    st.times(),
)
toml_values = st.recursive(
    toml_scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(keys, inner, max_size=3),
    max_leaves=8,
)
values = st.one_of(st.none(), toml_values)  # None reaches scenario_from_dict from Python, not TOML


def _slots(d: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Paths to every value below ``d`` (dict keys and list indices)."""
    out = []
    items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else ()
    for k, v in items:
        out.append((*path, k))
        out.extend(_slots(v, (*path, k)))
    return out


def _parent(d: Any, path: tuple[Any, ...]) -> Any:
    for k in path[:-1]:
        d = d[k]
    return d


@st.composite
def mutated(draw: st.DrawFn, value_strategy: st.SearchStrategy[Any] = values) -> dict[str, Any]:
    """A base scenario (random types) with 1-4 random mutations."""
    d = copy.deepcopy(BASE)
    d["controller"] = copy.deepcopy(draw(st.sampled_from(CONTROLLERS)))
    d["reference"] = copy.deepcopy(draw(st.sampled_from(REFERENCES)))
    d["disturbance"] = copy.deepcopy(draw(st.lists(st.sampled_from(DISTURBANCES), max_size=3)))
    if draw(st.booleans()):
        d["robot"] = copy.deepcopy(ROBOT_NUMBERS)
    for _ in range(draw(st.integers(1, 4))):
        slots = _slots(d)
        op = draw(st.sampled_from(["drop", "replace", "number", "add", "retag", "swap"]))
        if op in ("drop", "replace") and slots:
            path = draw(st.sampled_from(slots))
            parent = _parent(d, path)
            if op == "drop":
                del parent[path[-1]]
            else:
                parent[path[-1]] = draw(value_strategy)
        elif op == "number":
            numeric = [p for p in slots if isinstance(_parent(d, p)[p[-1]], int | float)]
            if numeric:
                path = draw(st.sampled_from(numeric))
                _parent(d, path)[path[-1]] = draw(numbers)
        elif op == "add":
            tables = [()] + [p for p in slots if isinstance(_parent(d, p)[p[-1]], dict)]
            path = draw(st.sampled_from(tables))
            table = d if not path else _parent(d, path)[path[-1]]
            table[draw(keys)] = draw(value_strategy)
        elif op == "retag":
            tagged = [p for p in slots if p[-1] == "type"]
            if tagged:
                path = draw(st.sampled_from(tagged))
                _parent(d, path)[path[-1]] = draw(st.sampled_from(TAGS) | st.text(max_size=5))
        elif op == "swap":
            key = draw(st.sampled_from(sorted(TABLES)))
            d[key] = copy.deepcopy(draw(st.sampled_from(TABLES[key])))
    return d


def _capped(v: float) -> float:
    return v if abs(v) <= HUGE else math.copysign(HUGE, v)


@st.composite
def perturbed(draw: st.DrawFn) -> dict[str, Any]:
    """A base scenario (random types) whose structure stays valid and 1-3 numbers change: these
    reach the physics checks (workspace, singularity, step count) rather than the schema."""
    d = copy.deepcopy(BASE)
    d["controller"] = copy.deepcopy(draw(st.sampled_from(CONTROLLERS)))
    d["reference"] = copy.deepcopy(draw(st.sampled_from(REFERENCES)))
    d["disturbance"] = copy.deepcopy(draw(st.lists(st.sampled_from(DISTURBANCES), max_size=2)))
    if draw(st.booleans()):
        d["robot"] = copy.deepcopy(ROBOT_NUMBERS)
    numeric = [
        p
        for p in _slots(d)
        if isinstance(_parent(d, p)[p[-1]], int | float)
        and not isinstance(_parent(d, p)[p[-1]], bool)
    ]
    for path in draw(st.lists(st.sampled_from(numeric), min_size=1, max_size=3, unique=True)):
        old = _parent(d, path)[path[-1]]
        scaled = st.sampled_from([-300, -30, -9, -3, -1, 1, 3, 9, 30, 300]).map(
            lambda e, old=old: _capped(old * 10.0**e)
        )
        _parent(d, path)[path[-1]] = draw(numbers | scaled | st.just(-old))
    return d


def _one_line(message: str) -> None:
    assert message.strip() and "\n" not in message and "\r" not in message, repr(message)


@contextlib.contextmanager
def _captured():
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        yield out, err


# -------------------------------------------------------------------------------- properties


def test_bases_are_valid():
    """Every base table validates, so mutations start from a valid scenario."""
    for c in CONTROLLERS:
        for r in REFERENCES:
            scenario_from_dict(
                {**BASE, "controller": c, "reference": r, "disturbance": DISTURBANCES}
            )
    scenario_from_dict({**BASE, "robot": ROBOT_NUMBERS})


@FUZZ
@given(d=st.one_of(mutated(), perturbed()))
def test_scenario_from_dict_returns_or_raises_input_error(d):
    try:
        spec = scenario_file_from_dict(d)
        scenario = resolve(spec)
    except InputError as exc:
        event("InputError")
        _one_line(str(exc))
    else:
        event("valid")
        assert scenario.t_final > 0 and scenario.dt > 0
        assert isinstance(spec, ScenarioFile)


@FUZZ
@given(d=st.one_of(mutated(toml_values), perturbed()))
def test_validate_of_fuzzed_files_exits_0_or_2(d, tmp_path_factory):
    try:
        text = tomli_w.dumps(d)
    except (TypeError, ValueError):
        return  # not writable as TOML (e.g. a list of tables mixed with values)
    folder = tmp_path_factory.mktemp("fuzz", numbered=True)
    path = folder / "fuzz.toml"
    path.write_text(text, encoding="utf-8")
    try:
        scenario_from_dict(tomllib.loads(text))
        valid = True
    except InputError:
        valid = False
    with _captured() as (out, err):
        rc = main(["validate", str(path)])
    assert rc == (0 if valid else 2), (rc, err.getvalue())
    if rc == 2:
        _one_line(err.getvalue().rstrip("\n"))
        assert str(path) in err.getvalue() and out.getvalue() == ""
    else:
        assert err.getvalue() == "" and "valid" in out.getvalue()
    assert sorted(p.name for p in folder.iterdir()) == ["fuzz.toml"]


# KNOWN BUG: runs that stop before their second sample crash the summary line
# (test_commands.py::test_bug_summary_with_no_metrics); gains this moderate do not
positive = st.floats(min_value=1e-2, max_value=1e3)
gains = st.fixed_dictionaries(
    {
        "type": st.sampled_from(["cnn_l2", "backstepping"]),
        "k1": positive, "k2": positive, "xi1": positive, "xi2": positive,
        "eta1": st.floats(0.0, 10.0), "eta2": st.floats(0.0, 10.0), "rho1": st.floats(0.0, 10.0),
        "order": st.integers(1, 12), "derivative": st.sampled_from(["analytic", "filter"]),
    }
)  # fmt: skip


@settings(
    max_examples=10, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(controller=gains)
def test_simulate_with_fuzzed_gains_ends_with_a_status(controller, tmp_path_factory):
    folder = tmp_path_factory.mktemp("sim", numbered=True)
    path = folder / "gains.toml"
    path.write_text(
        tomli_w.dumps({"t_final": 0.05, "controller": controller, "outputs": {"formats": ["csv"]}})
    )
    with _captured() as (out, err):
        rc = main(["simulate", str(path), "--out", str(folder / "out")])
    assert rc in (0, 1), err.getvalue()
    assert len(out.getvalue().splitlines()) == 1 and err.getvalue() == ""
    summary = json.loads((folder / "out" / "summary.json").read_text())
    assert summary["status"] in STATUSES
    assert (rc == 0) == (summary["status"] == "success")
    assert {p.name for p in (folder / "out").iterdir()} == {
        ".spacerobot",
        "scenario.toml",
        "summary.json",
        "timeseries.csv",
    }
    assert sorted(p.name for p in folder.iterdir()) == ["gains.toml", "out"]


def _arg(v: float) -> str:
    return repr(v) if not isinstance(v, str) else v


option_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 1e300, -1.0, 1e-150]),
    st.sampled_from(["abc", "", "1,0", "--k1"]),
)
# KNOWN BUG: gamma below ~1e-162 divides by zero (test_commands.py::test_bug_check_gains_tiny_gamma)
gamma_values = option_values.filter(lambda v: isinstance(v, str) or not 0 < v < 1e-150)


@settings(
    max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    opts=st.dictionaries(
        st.sampled_from(["k1", "k2", "eta1", "eta2", "rho1", "lambda1", "lambda2", "W-M1", "W-M2"]),
        option_values, max_size=4,
    ),
    gamma=st.none() | gamma_values,
    q2=st.none() | st.tuples(st.floats(-400, 400) | option_values, st.floats(-400, 400) | option_values),
    as_json=st.booleans(),
)  # fmt: skip
def test_check_gains_with_fuzzed_options(opts, gamma, q2, as_json):
    argv = ["check-gains", *(f"--{k}={_arg(v)}" for k, v in opts.items())]
    if gamma is not None:
        argv.append(f"--gamma={_arg(gamma)}")
    if q2 is not None:
        argv += ["--q2-range", *(_arg(v) for v in q2)]
    if as_json:
        argv.append("--json")
    with _captured() as (out, err):
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse usage errors
            rc = exc.code
    assert rc in (0, 2), (argv, err.getvalue())
    if rc == 2:
        _one_line(err.getvalue().rstrip("\n"))
        assert out.getvalue() == ""
    elif as_json:
        json.loads(out.getvalue())


def _outcome(d: dict[str, Any]) -> str:
    try:
        scenario_from_dict(d)
    except InputError as exc:
        return str(exc)
    return "valid"


LAYERS = ("valid", "workspace", "dt: ", "unknown key", "type: unknown", "finite", "greater than")


def _changed(path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    d = copy.deepcopy(BASE)
    _parent(d, path)[path[-1]] = value
    return d


# One scenario per layer, each a single draw the generators can make: ``perturbed`` scales a
# number by a power of ten from its list or takes one from ``numbers``; ``mutated`` adds a key or
# changes a ``type`` tag.
LAYER_EXAMPLES = {
    "valid": copy.deepcopy(BASE),
    "workspace": _changed(("reference", "radius"), 1.0 * 10.0**1),  # perturbed: scaled, e = 1
    "dt: ": _changed(("dt",), 1e-3 * 10.0**-9),  # perturbed: scaled, e = -9
    "unknown key": _changed(("controllerx",), 1.0),  # mutated: add, near-miss key
    "type: unknown": _changed(("controller", "type"), "lqr"),  # mutated: retag
    "finite": _changed(("t_final",), math.nan),  # perturbed: numbers (special)
    "greater than": _changed(("t_final",), -1.0),  # perturbed: just(-old)
}


def test_every_layer_has_an_example():
    """Each layer's example reaches it (the layers are what the input checks say)."""
    assert set(LAYER_EXAMPLES) == set(LAYERS)
    for layer, d in LAYER_EXAMPLES.items():
        assert layer in _outcome(d), (layer, _outcome(d))


def test_fuzz_strategies_reach_every_layer():
    """Sanity of the generators: a search through their examples reaches every layer (valid
    scenarios, the schema, the step checks and the physical checks).

    Which examples a derandomised run draws depends on the install mode: Hypothesis mixes in
    literals of the *local* source modules, which are spacerobot's with ``pip install -e`` and
    none with a regular install. So this does not assert on one fixed sample (the rarest layer,
    "workspace", turns up in about 1 example in 100 to 200 in either mode, and the 200-example
    sample this test used to take missed it with a regular install); for each layer it searches
    until an example reaches it, with a budget of 2,000 examples (a miss of the rarest layer
    has odds of about e^-10, 1 in 20,000).
    """
    strategy = st.one_of(mutated(), perturbed())
    budget = settings(
        max_examples=2000, deadline=None, derandomize=True, database=None,
        phases=[Phase.generate], suppress_health_check=list(HealthCheck),
    )  # fmt: skip
    for layer in LAYERS:
        try:
            find(strategy, lambda d, layer=layer: layer in _outcome(d), settings=budget)
        except NoSuchExample:
            raise AssertionError(f"no example of 2,000 reaches the layer {layer!r}") from None


argv_tokens = st.one_of(
    st.sampled_from(["validate", "check-gains", "list", "schema", "--version", "--json", "--k1", "--k2",
                     "--gamma", "--q2-range", "--out", "--plot", "-h", "nan", "-1", "0", "x.toml"]),
    st.floats().map(repr),
    st.text(st.characters(blacklist_categories=("Cs",)), max_size=6),
)  # fmt: skip


@settings(
    max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(argv=st.lists(argv_tokens, max_size=5))
def test_fuzzed_argv_exits_cleanly(argv, tmp_path_factory):
    """Random command lines (commands that only read) end with 0 or 2, never an exception."""
    folder = tmp_path_factory.mktemp("argv", numbered=True)
    with contextlib.chdir(folder), _captured() as (_, err):
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse: usage errors (2), --help and --version (0)
            rc = exc.code
    assert rc in (0, 2), (argv, err.getvalue())
    if rc == 2:
        _one_line(err.getvalue().rstrip("\n"))
    assert list(folder.iterdir()) == []
