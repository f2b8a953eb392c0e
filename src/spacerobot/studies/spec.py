"""Study files: a base scenario and what varies (grids, random samples, replicate seeds).

A study file is TOML:

.. code-block:: toml

    name = "k1_k2_grid"
    base = "paper_C1.toml"      # a scenario file (relative to this file), or a paper case "C1"
    seed = 2015                 # root of numpy.random.SeedSequence(seed).spawn(n)
    replicates = 1              # runs per point

    [overrides]                 # fixed changes to the base scenario
    t_final = 20.0

    [grid]                      # cartesian product over dotted scenario fields
    "controller.k1" = [1.0, 3.0, 10.0, 15.0]
    "controller.k2" = [5.0, 50.0]

    [random]                    # n samples of random fields, crossed with the grid
    samples = 0
    # "controller.k1" = { dist = "uniform", low = 1.0, high = 20.0 }

Every run gets a seed from ``SeedSequence(seed).spawn(n_runs)``; it seeds the run's random
fields, and is written into ``true_robot.seed`` and every noise disturbance's ``seed`` unless the
study sets those itself, so replicates differ and any run can be repeated alone.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import pydantic
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, Strict

from spacerobot._errors import shortened, shown
from spacerobot._toml import read_toml
from spacerobot.config.errors import InputError
from spacerobot.config.errors import one_line as _one_line
from spacerobot.config.load import scenario_from_dict

__all__ = [
    "MAX_RUNS",
    "RunSpec",
    "StudySpec",
    "check_scenario_dict",
    "expand",
    "load_study",
    "run_count",
    "scenario_dict_of",
]

#: The most runs a study may have (grid points x zip entries x samples x replicates).
MAX_RUNS = 10_000_000


def _moderate(x: float) -> float:
    if abs(x) > 1e300:
        raise ValueError(f"{x:g} is too large (at most 1e300 in size)")
    return x


#: A finite number of moderate size. ``Strict`` refuses TOML's ``true``/``false`` (pydantic
#: would read them as 1/0) and text; ints are accepted. The bound keeps differences and
#: spreads (``high - low``, ``mean + 10 std``) finite, so sampling and search never overflow.
Number = Annotated[float, Strict(), Field(allow_inf_nan=False), AfterValidator(_moderate)]

#: A root seed: a whole number >= 0 (``Strict``: no booleans, no floats).
Seed = Annotated[int, Strict(), Field(ge=0)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Distribution(_Model):
    """A random field: uniform, log-uniform, normal, or a choice from values."""

    dist: Literal["uniform", "loguniform", "normal", "choice"] = Field(description="Distribution.")
    low: Number | None = Field(None, description="Lower bound (uniform, loguniform).")
    high: Number | None = Field(None, description="Upper bound (uniform, loguniform).")
    mean: Number | None = Field(None, description="Mean (normal).")
    std: Annotated[Number, Field(gt=0)] | None = Field(
        None, description="Standard deviation (normal)."
    )
    values: list[Any] | None = Field(None, description="Values (choice).")

    @pydantic.model_validator(mode="after")
    def _complete(self) -> Distribution:
        need = {
            "uniform": ("low", "high"),
            "loguniform": ("low", "high"),
            "normal": ("mean", "std"),
            "choice": ("values",),
        }
        for key in need[self.dist]:
            if getattr(self, key) is None:
                raise ValueError(f"dist = {shown(self.dist)} needs {shown(key)}")
        if self.dist in ("uniform", "loguniform") and not self.low < self.high:  # type: ignore[operator]
            raise ValueError("needs low < high")
        if self.dist == "loguniform" and not self.low > 0:  # type: ignore[operator]
            raise ValueError("loguniform needs low > 0")
        if self.dist == "choice" and not self.values:
            raise ValueError("choice needs at least one value")
        return self

    def draw(self, rng: np.random.Generator) -> Any:
        if self.dist == "uniform":
            return float(rng.uniform(self.low, self.high))  # type: ignore[arg-type]
        if self.dist == "loguniform":
            return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))  # type: ignore[arg-type]
        if self.dist == "normal":
            return float(rng.normal(self.mean, self.std))  # type: ignore[arg-type]
        values = self.values or []
        return copy.deepcopy(values[int(rng.integers(len(values)))])


class RandomSpec(_Model):
    """Random sampling: ``samples`` draws of every listed field."""

    model_config = ConfigDict(extra="allow", frozen=True)
    samples: Annotated[int, Strict(), Field(ge=0, le=MAX_RUNS)] = Field(
        0, description="Number of samples (0: none)."
    )

    def fields(self) -> dict[str, Distribution]:
        extra = self.model_extra or {}
        out: dict[str, Distribution] = {}
        for key, value in extra.items():
            try:
                out[key] = Distribution.model_validate(value)
            except pydantic.ValidationError as exc:
                raise InputError(f"random.{key}: {_one_line(exc, Distribution)}") from None
        return out


class StudySpec(_Model):
    """A study: base scenario, fixed overrides, a grid, random samples and replicates."""

    name: str = Field("study", description="A label.")
    base: str | dict[str, Any] = Field(
        "C1",
        description="Scenario file path (relative to the study file), a paper case 'C1'..'C6', or an inline scenario table.",
    )
    seed: Seed = Field(0, description="Root seed of SeedSequence(seed).spawn(n).")
    replicates: Annotated[int, Strict(), Field(ge=1, le=1_000_000)] = Field(
        1, description="Runs per grid point and sample."
    )
    overrides: dict[str, Any] = Field(
        default_factory=dict, description="Fixed dotted-field changes to the base scenario."
    )
    grid: dict[str, list[Any]] = Field(
        default_factory=dict,
        description="Cartesian product over dotted fields, each a list of values.",
    )
    random: RandomSpec = Field(default_factory=RandomSpec, description="Random samples.")
    zip: dict[str, list[Any]] = Field(
        default_factory=dict,
        description="Fields varied together (equal-length lists), crossed with the grid.",
    )


class RunSpec(BaseModel):
    """One run of a study: its id, the values of the varied fields, and its seed."""

    model_config = ConfigDict(frozen=True)
    run_id: str
    index: int
    params: dict[str, Any]
    seed: int


def _paper_base(case: str) -> dict[str, Any]:
    from spacerobot.scenarios import PAPER_CASES

    spec = PAPER_CASES[case]
    base: dict[str, Any] = {
        "name": case,
        "controller": {"type": "cnn_l2", "k1": spec["k1"], "k2": spec["k2"]},
    }
    if not spec["disturbance"]:
        base["disturbance"] = []
    return base


def load_study(path: str | Path) -> tuple[StudySpec, dict[str, Any]]:
    """Read a study file; returns the spec and the base scenario dictionary.

    Raises
    ------
    InputError
        One line naming the file and field.
    """
    p = Path(path)
    raw = read_toml(p, "study")
    try:
        spec = StudySpec.model_validate(raw)
        base = _base_dict(spec, p.parent)
        expand(spec, base, check=True)
    except pydantic.ValidationError as exc:
        raise InputError(f"{p}: {_one_line(exc, StudySpec)}") from None
    except InputError as exc:
        raise InputError(f"{p}: {exc}") from None
    return spec, base


def _base_dict(spec: StudySpec, folder: Path) -> dict[str, Any]:
    from spacerobot.scenarios import PAPER_CASES

    if isinstance(spec.base, dict):
        base = copy.deepcopy(spec.base)
    elif spec.base in PAPER_CASES:
        base = _paper_base(spec.base)
    else:
        file = (folder / spec.base).resolve()
        base = _read_base(file)
        folder = file.parent
    for key, value in spec.overrides.items():
        _set(base, key, value, "overrides")
    if "disturbance" not in base:  # make the default explicit, so dotted paths can reach it
        base["disturbance"] = [] if base.get("kind") == "spatial" else [{"type": "paper"}]
    robot = base.get("robot")
    if isinstance(robot, dict):  # URDF paths made absolute: runs anywhere, same robot
        arms = robot.get("arms")
        for table in [robot, *(arms if isinstance(arms, list) else [])]:
            if isinstance(table, dict) and isinstance(table.get("urdf"), str):
                table["urdf"] = str((folder / table["urdf"]).resolve())
    controller = base.get("controller")
    if isinstance(controller, dict) and isinstance(controller.get("file"), str):
        controller["file"] = str((folder / controller["file"]).resolve())  # the workers import it
    return base


def _read_base(file: Path) -> dict[str, Any]:
    """The scenario table of a base scenario file; one-line errors for what cannot be read."""
    if not file.exists() and not file.is_symlink():
        raise InputError(f"base: no scenario file {file} (nor a paper case C1..C6)")
    try:
        return read_toml(file, "scenario")
    except InputError as exc:
        raise InputError(f"base: {exc}") from None


#: The most parts of a dotted field (``disturbance.0.amplitude`` has 3).
MAX_PATH_PARTS = 32


def _set(d: dict[str, Any], dotted: str, value: Any, where: str) -> None:
    """Set a dotted field (``controller.k1``, ``disturbance.0.amplitude``) in a nested dict."""
    parts = dotted.split(".")
    if len(parts) > MAX_PATH_PARTS:
        raise InputError(
            f"{where}.{shortened(dotted)}: a field of {len(parts)} dotted parts is too deep (at "
            f"most {MAX_PATH_PARTS}); check the key"
        )
    dotted = shortened(dotted)  # as the messages below name it
    node: Any = d
    for i, part in enumerate(parts[:-1]):
        nxt_is_index = parts[i + 1].isdigit()
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise InputError(
                    f"{where}.{dotted}: {shown(part)} is not an index of a list of {len(node)}"
                )
            node = node[int(part)]
            continue
        if not isinstance(node, dict):
            raise InputError(f"{where}.{dotted}: {shortened('.'.join(parts[:i]))} is not a table")
        if part not in node:
            node[part] = [] if nxt_is_index else {}
        node = node[part]
    last = parts[-1]
    if isinstance(node, list):
        if not last.isdigit() or int(last) >= len(node):
            raise InputError(
                f"{where}.{dotted}: {shown(last)} is not an index of a list of {len(node)}"
            )
        node[int(last)] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise InputError(f"{where}.{dotted}: {shortened('.'.join(parts[:-1]))} is not a table")


def _has(d: dict[str, Any], dotted: str) -> bool:
    return dotted in d


def run_count(spec: StudySpec) -> int:
    """The number of runs of a study, from the lengths of its lists (nothing is built).

    Returns
    -------
    int
        Grid points x zip entries x random samples x replicates.

    Raises
    ------
    InputError
        For an empty list, zip lists of different lengths, random fields without samples, or
        more than :data:`MAX_RUNS` runs.
    """
    for table, lists in (("grid", spec.grid), ("zip", spec.zip)):
        for key, values in lists.items():
            if not values:
                raise InputError(f"{table}.{key}: needs at least one value")
    lengths = {len(v) for v in spec.zip.values()}
    if len(lengths) > 1:
        raise InputError(f"zip: all lists need the same length, got {sorted(lengths)}")
    n_random = len(spec.random.model_extra or {})
    if n_random and spec.random.samples == 0:
        raise InputError("random.samples: random fields are listed but samples = 0")
    n_runs = math.prod(len(v) for v in spec.grid.values())
    n_runs *= lengths.pop() if lengths else 1
    n_runs *= spec.random.samples if n_random else 1
    n_runs *= spec.replicates
    if n_runs > MAX_RUNS:
        sizes = " x ".join(str(len(v)) for v in spec.grid.values()) or "1"
        raise InputError(
            f"grid: {n_runs:,} runs (grid {sizes}, zip, random.samples and replicates) is too "
            f"many, the limit is {MAX_RUNS:,}; split the study or use fewer values"
        )
    return n_runs


def expand(spec: StudySpec, base: dict[str, Any], *, check: bool = False) -> list[RunSpec]:
    """All runs of a study, in a fixed order (grid x zip x samples x replicates).

    With ``check``, the first run of each grid point is validated into a Scenario, so a bad
    value fails before anything runs.
    """
    run_count(spec)  # refuses a study too large before anything is built
    grid_keys = list(spec.grid)
    n_zip = len(next(iter(spec.zip.values()))) if spec.zip else 1
    rand = spec.random.fields()
    n_samples = spec.random.samples if rand else 1
    points = list(itertools.product(*(spec.grid[k] for k in grid_keys))) or [()]
    # common random numbers: draw j (sample x replicate) has the same seed at every grid point,
    # so controllers and gains are compared under identical uncertainties and disturbances
    children = np.random.SeedSequence(spec.seed).spawn(n_samples * spec.replicates)
    runs: list[RunSpec] = []
    idx = 0
    for point in points:
        for z in range(n_zip):
            for j_sample in range(n_samples):
                for j_rep in range(spec.replicates):
                    child = children[j_sample * spec.replicates + j_rep]
                    rng = np.random.default_rng(child)
                    params: dict[str, Any] = dict(zip(grid_keys, point, strict=True))
                    params.update({k: v[z] for k, v in spec.zip.items()})
                    params.update({k: dist.draw(rng) for k, dist in rand.items()})
                    seed = int(child.generate_state(1, dtype=np.uint32)[0])
                    runs.append(RunSpec(run_id=f"r{idx:07d}", index=idx, params=params, seed=seed))
                    idx += 1
    if check:  # the first draw of every grid point and zip entry (at most 1,000)
        for run in runs[:: max(1, n_samples * spec.replicates)][:1000]:
            scenario_dict_of(base, run, validate=True)
    return runs


def scenario_dict_of(
    base: dict[str, Any], run: RunSpec, *, validate: bool = False, where: str = "grid"
) -> dict[str, Any]:
    """The scenario dictionary of one run: base, then the run's fields, then its seeds.

    The run's seed goes into ``true_robot.seed``, each noise term's ``seed`` and the sensor
    noise's ``sampling.seed`` unless the base scenario, the study's overrides or the run's
    fields set them. ``where`` names the table
    of the run's fields in errors (``grid``; ``parameters`` for tuning).
    """
    d = copy.deepcopy(base)
    for key, value in run.params.items():
        _set(d, key, value, where)
    tr = d.setdefault("true_robot", {})
    if isinstance(tr, dict) and "seed" not in tr:
        tr["seed"] = run.seed
    terms = d.get("disturbance")
    for term in terms if isinstance(terms, list) else ():  # another type: refused below
        if isinstance(term, dict) and term.get("type") == "noise" and "seed" not in term:
            term["seed"] = run.seed
    sampling = d.get("sampling")
    if isinstance(sampling, dict) and "seed" not in sampling:
        sampling["seed"] = run.seed
    if validate:
        try:
            check_scenario_dict(d)
        except InputError as exc:
            raise InputError(f"run {run.run_id} {run.params}: {exc}") from None
    return d


def check_scenario_dict(d: dict[str, Any]) -> None:
    """Validate a scenario mapping, planar or ``kind = "spatial"`` (one schema for both).

    Raises
    ------
    InputError
        One line naming the field.
    """
    scenario_from_dict(d)


def study_hash(spec: StudySpec, base: dict[str, Any]) -> str:
    """A fingerprint of what the study runs (to refuse resuming a different study)."""
    text = json.dumps(
        {"spec": spec.model_dump(mode="json"), "base": base}, sort_keys=True, default=str
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]
