"""Any real number is a number, a boolean is not (issue 19: ``CNNL2Controller(k1=np.int64(3))``
was refused, though ``np.float64`` was taken, so a sweep built with ``np.arange`` failed).

Every public dataclass is checked field by field: each field holding a number in a valid
instance is given the same value as a Python int, ``np.int64``, ``np.int32``, ``np.float64``,
``np.float32``, a ``Fraction`` and a 0-d array (where the value allows), and must store it as
the plain number it is; ``True`` and a numeric string must be refused, naming the field. Tuples
of numbers are varied element by element the same way.
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction
from typing import Any

import numpy as np
import pytest

import spacerobot as sr

# a valid instance of every public dataclass that holds numbers
BASES: dict[str, Any] = {
    "CNNL2Controller": sr.CNNL2Controller(k_null=1.0, fd_step=1e-6),
    "Backstepping": sr.Backstepping(),
    "TaskSpacePD": sr.TaskSpacePD(null_damping=1.0, null_stiffness=2.0, fd_step=1e-6),
    "ComputedTorque": sr.ComputedTorque(null_damping=2.0, null_stiffness=1.0, fd_step=1e-6),
    "InputMap": sr.InputMap(centre=(1.0, 2.0), radius=1.0, speed=2.0),
    "Circle": sr.Circle(centre=(1.0, 0.5), radius=1.0, omega=2.0, phase=1.0),
    "Line": sr.Line(start=(0.0, 1.0), end=(1.0, 1.0), duration=2.0, t_start=1.0),
    "PointToPoint": sr.PointToPoint(waypoints=((0.0, 1.0), (1.0, 1.0)), segment_time=2.0, dwell=1.0),
    "Lissajous": sr.Lissajous(centre=(1.0, 0.0), amplitude=(1.0, 0.5), frequency=(1.0, 2.0)),
    "Circle3D": sr.Circle3D(centre=(1.0, 0.0, 1.0), radius=1.0, omega=2.0, phase=1.0),
    "Point3D": sr.Point3D(position=(1.0, 0.0, 1.0), size=1.0),
    "PaperDisturbance": sr.PaperDisturbance(amplitude=1.0, frequency=2.0),
    "Step": sr.Step(joint=1, time=2.0, magnitude=3.0),
    "Sinusoid": sr.Sinusoid(joint=1, amplitude=2.0, frequency=3.0, phase=1.0),
    "Noise": sr.Noise(std=1.0, sample_time=0.5, seed=3),
    "ActuatorFault": sr.ActuatorFault(joint=1, start=2.0, effectiveness=1.0, bias=1.0, end=5.0),
    "InitialCondition": sr.InitialCondition(kind="explicit", q0=(0.0, 1.0, 0.0, 1.0, 2.0), qd_m0=(1.0, 0.0)),
    "PlanarRobot": sr.paper2015(),
    "Scenario": sr.paper_scenario("C1", t_final=1.0),
}  # fmt: skip
#: Fields that are not numbers, or are numbers another test covers (a robot inside a scenario).
SKIP = {"name", "kind", "derivative", "networks", "input_map", "robot", "true_robot",
        "controller", "reference", "disturbance", "faults", "initial_condition", "log_theta",
        "log_weights", "torque_limit_mode", "components"}  # fmt: skip


def _real(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _forms(value: int | float) -> list[Any]:
    """The value written as other real numbers: an integer field's (an int in the valid
    instance) as integers of other types, a number field's also as floats and a fraction."""
    forms: list[Any] = []
    if float(value).is_integer():
        forms += [int(value), np.int64(value), np.int32(value), np.uint8(value)]
        forms.append(np.array(int(value)))
    if isinstance(value, int):  # an integer field: 2.0 is refused (tests/simulation)
        return forms
    forms += [np.float64(value), Fraction(value), np.array(float(value))]
    if float(np.float32(value)) == value:
        forms.append(np.float32(value))
    return forms


def _cases() -> list[Any]:
    cases = []
    for cls, base in BASES.items():
        for f in dataclasses.fields(base):
            value = getattr(base, f.name)
            if f.name in SKIP or not f.init:
                continue
            if _real(value):
                cases.append(pytest.param(cls, f.name, None, id=f"{cls}.{f.name}"))
            elif isinstance(value, tuple) and value and all(_real(v) for v in value):
                cases.append(pytest.param(cls, f.name, 0, id=f"{cls}.{f.name}[0]"))
            elif isinstance(value, tuple) and value and all(isinstance(v, tuple) for v in value):
                cases.append(pytest.param(cls, f.name, (0, 1), id=f"{cls}.{f.name}[0][1]"))
    return cases


def _with(value: Any, where: Any, new: Any) -> Any:
    """``value`` with its number at ``where`` (None: itself; i; (i, j)) replaced by ``new``."""
    if where is None:
        return new
    if isinstance(where, int):
        return tuple(new if k == where else v for k, v in enumerate(value))
    i, j = where
    return tuple(_with(row, j, new) if k == i else row for k, row in enumerate(value))


def _at(value: Any, where: Any) -> Any:
    if where is None:
        return value
    return value[where] if isinstance(where, int) else value[where[0]][where[1]]


@pytest.mark.parametrize(("cls", "field", "where"), _cases())
def test_every_real_number_is_taken_and_stored_plainly(cls: str, field: str, where: Any) -> None:
    base = BASES[cls]
    number = _at(getattr(base, field), where)
    for form in _forms(number):
        made = dataclasses.replace(base, **{field: _with(getattr(base, field), where, form)})
        stored = _at(getattr(made, field), where)
        assert stored == number and type(stored) in (int, float), (form, stored)


@pytest.mark.parametrize(("cls", "field", "where"), _cases())
def test_a_boolean_or_a_string_is_no_number(cls: str, field: str, where: Any) -> None:
    base = BASES[cls]
    number = _at(getattr(base, field), where)
    for bad in (True, np.True_, str(number)):
        with pytest.raises(ValueError, match=field.split("_")[0]):
            dataclasses.replace(base, **{field: _with(getattr(base, field), where, bad)})


def test_the_issue_s_gain_and_a_sweep_from_arange() -> None:
    assert sr.CNNL2Controller(k1=np.int64(3)).k1 == 3.0
    gains = [sr.CNNL2Controller(k1=k).k1 for k in np.arange(1, 4)]
    assert gains == [1.0, 2.0, 3.0] and all(type(k) is float for k in gains)
    assert sr.CNNL2Controller(order=np.int64(4)).order == 4


def test_the_scenario_makers_take_numpy_numbers() -> None:
    """Functions that make scenarios and plants take numpy numbers too."""
    s = sr.paper_scenario("C1", t_final=np.int64(1))
    assert s.t_final == 1.0 and type(s.t_final) is float
    robot = sr.true_robot(sr.paper2015(), "random", delta=np.float32(0.25), seed=np.int64(3))
    assert robot == sr.true_robot(sr.paper2015(), "random", delta=0.25, seed=3)
    for bad in ({"delta": True}, {"delta": "0.3"}, {"seed": True}, {"seed": 1.5}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            sr.true_robot(sr.paper2015(), "random", **bad)  # type: ignore[arg-type]
