"""Field types and the base model of the scenario schema (:mod:`spacerobot.config.schema`).

Every table of a file is a frozen pydantic model that forbids unknown keys, infinities and NaN,
and refuses a boolean wherever a number belongs (TOML's ``true`` is not 1). The annotated types
bound physical sizes where the arithmetic, not the physics, would overflow.
"""

from __future__ import annotations

import dataclasses
from typing import Annotated, Any

import pydantic
from pydantic import BaseModel, ConfigDict, Field

from spacerobot.config.errors import models_in

#: Deepest nesting of lists inside one field of a file.
MAX_NESTING = 16


def default(cls: type, field: str) -> Any:
    """The default of a dataclass field (the one place it is written)."""
    for f in dataclasses.fields(cls):
        if f.name == field:
            if f.default is not dataclasses.MISSING:
                return f.default
            if f.default_factory is not dataclasses.MISSING:
                return f.default_factory()
    raise KeyError(field)


def _has_bool(value: Any, depth: int = 0) -> bool:
    """Whether a boolean hides anywhere in nested lists and tables."""
    if depth > MAX_NESTING:
        raise ValueError(f"nested more than {MAX_NESTING} levels deep")
    if isinstance(value, bool):
        return True
    if isinstance(value, list | tuple):
        return any(_has_bool(v, depth + 1) for v in value)
    if isinstance(value, dict):
        return any(_has_bool(v, depth + 1) for v in value.values())
    return False


class Model(BaseModel):
    model_config = ConfigDict(
        extra="forbid", frozen=True, allow_inf_nan=False, strict=False, defer_build=True
    )

    @pydantic.model_validator(mode="before")
    @classmethod
    def _no_bool_numbers(cls, data: Any) -> Any:
        """TOML's true/false is not a number (pydantic would read it as 1/0), at any depth."""
        if not isinstance(data, dict):
            return data
        for name, value in data.items():
            field = cls.model_fields.get(name)
            if field is None or name == "type" or "bool" in str(field.annotation):
                continue
            if models_in(field.annotation):  # a nested table checks its own fields
                continue
            if _has_bool(value):
                raise ValueError(f"{name}: expected a number or text, got a boolean")
        return data


FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
# sanity bounds on physical sizes: beyond them the arithmetic overflows, not the physics
Mass = Annotated[float, Field(gt=0, le=1e9, allow_inf_nan=False)]
Length = Annotated[float, Field(ge=0, le=1e4, allow_inf_nan=False)]
Rate = Annotated[float, Field(ge=-1e4, le=1e4, allow_inf_nan=False)]
Size = Annotated[float, Field(gt=0, le=1e4, allow_inf_nan=False)]
Coordinate = Annotated[float, Field(ge=-1e4, le=1e4, allow_inf_nan=False)]
Point = tuple[Coordinate, Coordinate]
Point3 = tuple[Coordinate, Coordinate, Coordinate]
Factor = Annotated[float, Field(gt=0, le=1e6, allow_inf_nan=False)]
