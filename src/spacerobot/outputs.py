"""Results folders of single runs, and the printed scenario schema.

A results folder holds ``timeseries.csv`` / ``timeseries.parquet`` (one column per logged
signal component), ``summary.json`` (status, message, metrics), ``scenario.toml`` (the fully
resolved scenario, so the run can be repeated exactly) and, on request, ``overview.png`` and
the animation ``animation.gif``, for planar and spatial runs alike.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from spacerobot.config.schema import ScenarioFile
    from spacerobot.simulation.result import SimulationResult

__all__ = [
    "overview_figure",
    "schema_text",
    "timeseries_columns",
    "timeseries_frame",
    "write_csv",
    "write_parquet",
    "write_run",
]

_SKIP = ("theta", "W1", "W2")


def timeseries_columns(result: SimulationResult) -> dict[str, np.ndarray]:
    """The logged signals as named columns, one per component (``z1_0``, ``q_3``, ...): the
    columns of ``timeseries.parquet`` and ``timeseries.csv``, in order."""
    cols: dict[str, np.ndarray] = {}
    for name, arr in result.data.items():
        if name in _SKIP:
            continue
        if arr.ndim == 1:
            cols[name] = arr
        else:
            for j in range(arr.shape[1]):
                cols[f"{name}_{j}"] = arr[:, j]
    return cols


def timeseries_frame(result: SimulationResult) -> pd.DataFrame:
    """The logged signals as a table, one column per component (``z1_0``, ``q_3``, ...)."""
    import pandas as pd

    return pd.DataFrame(timeseries_columns(result))


def write_csv(path: Path, cols: dict[str, np.ndarray]) -> None:
    """The columns as CSV, as pandas writes them (a header row; each float in its shortest
    round-trip form, NaN as an empty field), without importing pandas."""
    names = list(cols)
    table = np.column_stack([np.asarray(cols[n], dtype=np.float64) for n in names]).tolist()
    lines = [",".join(names)]
    lines += [",".join("" if v != v else repr(v) for v in row) for row in table]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def write_parquet(path: Path, cols: dict[str, np.ndarray]) -> None:
    """The float columns as a Parquet file (pyarrow; read back by pandas as the same table).

    The arrays enter pyarrow by their buffers: ``pyarrow.array`` of a numpy array would
    import pandas (0.4 s) to ask whether it is a pandas object."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrays = []
    for v in cols.values():
        data = np.ascontiguousarray(v, dtype=np.float64)
        arrays.append(pa.Array.from_buffers(pa.float64(), len(data), [None, pa.py_buffer(data)]))
    pq.write_table(pa.Table.from_arrays(arrays, names=list(cols)), path)


def _jsonable(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def write_run(
    folder: Path, result: SimulationResult, spec: ScenarioFile, *, plot: bool = False
) -> None:
    """Write one run's results folder (see module docstring)."""
    import tomli_w

    from spacerobot.config.load import scenario_to_dict

    cols = timeseries_columns(result)
    formats = spec.outputs.formats
    if "csv" in formats:
        write_csv(folder / "timeseries.csv", cols)
    if "parquet" in formats:
        write_parquet(folder / "timeseries.parquet", cols)
    summary = {
        "name": result.scenario.name,
        "status": result.status,
        "message": result.message,
        "metrics": _jsonable(result.metrics),
    }
    (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    resolved = scenario_to_dict(spec, result.scenario)
    (folder / "scenario.toml").write_bytes(tomli_w.dumps(resolved).encode())
    if plot:
        _plots(folder, result)


def _plots(folder: Path, result: SimulationResult) -> None:
    """``overview.png`` (four panels) and ``animation.gif`` of the run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from spacerobot.animation import write_animation

    fig = overview_figure(result)
    fig.savefig(folder / "overview.png", dpi=120)
    plt.close(fig)
    if result.data["t"].size >= 2:
        write_animation(folder / "animation.gif", result)


def overview_figure(result: SimulationResult) -> Figure:
    """The overview of a run in four panels, as ``overview.png`` shows it: the trajectory
    (desired and actual), |z1| on a log axis, the joint torques (a legend names the joints)
    and, planar, the network weights' norms or, spatial, the base's attitude change.

    Made with pyplot in its current backend (so a notebook shows it); close it when done.
    """
    import matplotlib.pyplot as plt

    spatial = result.scenario.kind == "spatial"
    fig = plt.figure(figsize=(8, 6), constrained_layout=True)
    (_overview_spatial if spatial else _overview_planar)(fig, result)
    return fig


def _error_and_torques(fig: Any, result: SimulationResult, pos: int) -> None:
    d = result.data
    t = d["t"]
    ax = fig.add_subplot(2, 2, 2)
    ax.semilogy(t, np.linalg.norm(d["z1"][:, :pos], axis=1) + 1e-16)
    ax.set(xlabel="t (s)", ylabel="|z1| (m)", title="position error")
    ax = fig.add_subplot(2, 2, 3)
    n = d["tau"].shape[1]
    if n > 10:  # past the 10 colours of the default cycle, each joint its own of 20
        import matplotlib as mpl

        ax.set_prop_cycle(color=mpl.colormaps["tab20"](np.arange(n)))
    ax.plot(t, d["tau"], label=_joint_labels(result))
    ax.set(xlabel="t (s)", ylabel="tau (N m)", title="joint torques")
    ax.legend(fontsize="x-small" if n > 4 else "small", ncols=1 + (n - 1) // 5)


def _joint_labels(result: SimulationResult) -> list[str]:
    """The joints' names: a spatial robot's from its URDF, a planar robot's by number."""
    robot = result.scenario.robot
    if result.scenario.kind == "spatial":
        return list(robot.coordinate_names)
    return [f"joint {j + 1}" for j in range(robot.n_joints)]


def _overview_planar(fig: Any, result: SimulationResult) -> None:
    d = result.data
    ax = fig.add_subplot(2, 2, 1)
    ax.plot(d["xd"][:, 0], d["xd"][:, 1], "-", label="desired")
    ax.plot(d["x"][:, 0], d["x"][:, 1], "--", label="actual")
    ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title="end-effector")
    ax.legend()
    _error_and_torques(fig, result, 2)
    ax = fig.add_subplot(2, 2, 4)
    ax.plot(d["t"], d["W1_fro"], label="|W1|_F")
    ax.plot(d["t"], d["W2_fro"], label="|W2|_F")
    ax.set(xlabel="t (s)", ylabel="Frobenius norm", title="network weights")
    ax.legend()


def _overview_spatial(fig: Any, result: SimulationResult) -> None:
    d = result.data
    ax = fig.add_subplot(2, 2, 1, projection="3d")
    ax.plot(*d["xd"].T, "-", label="desired")
    ax.plot(*d["x"].T, "--", label="actual")
    ax.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)", title="tool point")
    ax.set_aspect("equal")
    ax.legend()
    _error_and_torques(fig, result, 3)
    ax = fig.add_subplot(2, 2, 4)
    ax.plot(d["t"], np.degrees(d["base_attitude_angle"]), color="C0", label="attitude")
    ax.set(xlabel="t (s)", ylabel="angle (deg)", title="base attitude change")
    _base_actuators(ax, result)


def _base_actuators(ax: Any, result: SimulationResult) -> None:
    """With an actuated base, on a second axis: the wheel speeds, or the impulse so far."""
    d = result.data
    if "wheel_speed" in d:
        right = ax.twinx()
        for j in range(d["wheel_speed"].shape[1]):
            right.plot(d["t"], d["wheel_speed"][:, j], "--", lw=0.9, label=f"wheel {j + 1}")
        right.set(ylabel="wheel speed (rad/s)")
        ax.set_title("base attitude change and wheel speeds")
    elif "base_impulse" in d:
        right = ax.twinx()
        right.plot(d["t"], d["base_impulse"], "--", color="C3", label="impulse")
        right.set(ylabel="impulse (N s)")
        ax.set_title("base attitude change and impulse")
    else:
        return
    lines = ax.get_lines() + right.get_lines()
    ax.legend(lines, [str(line.get_label()) for line in lines], fontsize="x-small")


def schema_text() -> str:
    """The scenario file format, field by field, with unit, default and symbol."""
    from spacerobot.config.schema import ScenarioFile

    lines = [
        "# spacerobot scenario file (TOML), for planar and spatial robots. Every key is",
        '# optional: with kind = "planar" (the default) the defaults reproduce the paper\'s case',
        '# C1; with kind = "spatial" they track a 3-D circle with the satellite_7dof robot.',
        "# Fields marked 'Planar' or 'Spatial' apply to that kind only; a default written None",
        "# is the kind's own (given in the description).",
        "",
    ]
    _describe(ScenarioFile, "", lines)
    return "\n".join(lines)


def _describe(model: Any, prefix: str, lines: list[str]) -> None:
    from pydantic import BaseModel

    from spacerobot.config.errors import models_in as _models_in

    nested: list[tuple[str, list[Any], bool]] = []
    for name, field in model.model_fields.items():
        subs = [m for m in _models_in(field.annotation) if issubclass(m, BaseModel)]
        if subs:
            is_list = "list" in str(field.annotation)
            nested.append((name, subs, is_list))
            continue
        default = _default_text(field)
        lines.append(f"{prefix}{name} = {default:<14s} # {field.description or ''}")
    for name, subs, is_list in nested:
        key = f"{prefix}{name}"
        for sub in subs:
            tag = sub.model_fields.get("type")
            label = (
                f" (type = {tag.annotation.__args__})" if tag is not None and len(subs) > 1 else ""
            )
            lines.append("")
            lines.append(
                f"[{'[' if is_list else ''}{key}{']' if is_list else ''}]{label}   # {(sub.__doc__ or '').strip().splitlines()[0]}"
            )
            _describe_fields(sub, lines)


def _default_text(field: Any) -> str:
    """A pydantic field's default as written in the template, or 'required'."""
    return "required" if field.is_required() else repr(field.get_default(call_default_factory=True))


def _describe_fields(model: Any, lines: list[str]) -> None:
    from pydantic import BaseModel

    from spacerobot.config.errors import models_in as _models_in

    for name, field in model.model_fields.items():
        subs = [m for m in _models_in(field.annotation) if issubclass(m, BaseModel)]
        if subs:
            lines.append(f"{name}: a table, see [{name}] of {model.__name__}")
            for sub in subs:
                for n2, f2 in sub.model_fields.items():
                    default = _default_text(f2)
                    lines.append(f"  {name}.{n2} = {default:<12s} # {f2.description or ''}")
            continue
        default = _default_text(field)
        lines.append(f"{name} = {default:<14s} # {field.description or ''}")
