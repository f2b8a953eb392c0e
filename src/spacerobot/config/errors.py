"""Bad input as one line: :class:`InputError` and the wording of validation errors.

Every refusal of a scenario, study or tuning file is an :class:`InputError` whose message is one
line, ``FIELD: what is wrong; how to fix it`` (the loaders prefix the file). This module turns
pydantic's validation errors into such lines, with "did you mean" suggestions for misspelt keys,
and escapes control characters so that nothing from a file can drive the terminal.
"""

from __future__ import annotations

import difflib
from typing import Any

from spacerobot._errors import InputError, shortened, shown
from spacerobot._terminal import printable

__all__ = ["InputError", "first_line", "one_line", "printable"]


def first_line(text: str) -> str:
    """The first line of ``text`` (escaped), or 'invalid input'."""
    return printable(text.strip().splitlines()[0]) if text.strip() else "invalid input"


def one_line(exc: Any, root: Any) -> str:
    """The first validation error of ``exc`` (a pydantic ValidationError) as ``field: what is
    wrong``; ``root`` is the model validated, for "did you mean" suggestions."""
    errors = exc.errors(include_url=False)
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = _loc_text(err["loc"])
    kind = err["type"]
    if kind == "extra_forbidden":
        key = printable(shortened(str(err["loc"][-1])))
        hint = _did_you_mean(key, err["loc"][:-1], root)
        return f"{loc}: unknown key{hint}"
    if kind == "union_tag_invalid":
        ctx = err.get("ctx", {})
        tag = printable(str(ctx.get("tag")))
        return f"{loc}.type: unknown {shown(tag)}; choose one of {ctx.get('expected_tags')}"
    if kind == "union_tag_not_found":
        return f"{loc}: needs a 'type' key ({err.get('ctx', {}).get('discriminator', 'type')})"
    if kind == "missing":
        return f"{loc}: missing; add it"
    if kind == "value_error":  # from our own validators: "field: what is wrong"
        msg = first_line(str(err["msg"]).removeprefix("Value error, "))
        head, _, rest = msg.partition(": ")
        if rest and head.isidentifier():
            return f"{loc + '.' if loc else ''}{head}: {rest}"
        return f"{loc}: {msg}" if loc else msg
    value = err.get("input")
    text = shown(value)  # a table or list of any size is named by its type
    text = text if not isinstance(value, dict | list) or len(text) < 60 else type(value).__name__
    text = first_line(f"{err['msg'].lower()} (got {text})")
    return f"{loc}: {text}" if loc else text


def _loc_text(loc: tuple[Any, ...]) -> str:
    """``controller.k1``, ``disturbance[0].amplitude``: the path of a validation error."""
    out = ""
    previous: Any = None
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not _is_union_tag(part, previous):
            out += ("." if out else "") + printable(shortened(str(part)))
        previous = part
    return out


def _is_union_tag(part: Any, previous: Any) -> bool:
    """Whether ``part`` of an error's location names the member of a union, not a field: a
    type's name anywhere, a ``type`` value right after a table of tagged types (controller,
    reference, a list's item)."""
    if not isinstance(part, str):
        return False
    if part in _TYPE_TAGS or part.endswith("Spec") or part.startswith("list["):
        return True
    return part in _VALUE_TAGS and (isinstance(previous, int) or previous in _TAGGED)


_TYPE_TAGS = {
    "function-after", "list", "float", "int", "str", "dict[str,float]", "tuple[float, float]",
    "tuple[float, float, float]", "literal['paper']", "literal['auto']",
    "free_floating", "wrench", "reaction_wheels", "thrusters",
}  # fmt: skip
_VALUE_TAGS = {
    "cnn_l2", "backstepping", "pd", "computed_torque", "python", "circle", "line",
    "point_to_point", "lissajous", "point", "paper", "visible", "step", "sinusoid", "noise",
}  # fmt: skip
_TAGGED = {"controller", "reference"}


def _did_you_mean(key: str, loc: tuple[Any, ...], root: Any) -> str:
    names = _fields_at(root, [p for p in loc if not isinstance(p, int)])
    match = difflib.get_close_matches(key, names, n=1, cutoff=0.6)
    if match:
        return f" {shown(key)}; did you mean {shown(match[0])}?"
    return f" {shown(key)}; allowed: {', '.join(sorted(names))}" if names else f" {shown(key)}"


def _fields_at(model: Any, path: list[Any]) -> list[str]:
    """Field names of the (union of) models found at ``path`` below ``model``."""
    models = [model]
    for part in path:
        nxt = []
        for m in models:
            if isinstance(part, str) and part in getattr(m, "model_fields", {}):
                nxt.extend(models_in(m.model_fields[part].annotation))
            elif isinstance(part, str):
                nxt.extend(
                    sub
                    for sub in models_in(m)
                    if getattr(sub, "model_fields", {}).get("type") is not None
                    and part in str(sub.model_fields["type"].annotation)
                )
        models = nxt or models
    names: set[str] = set()
    for m in models:
        names.update(getattr(m, "model_fields", {}))
    return sorted(names)


def models_in(annotation: Any) -> list[Any]:
    """The pydantic models inside a type annotation (unions, lists, Annotated), each once."""
    found = _models_in_all(annotation)
    return [m for i, m in enumerate(found) if m not in found[:i]]


def _models_in_all(annotation: Any) -> list[Any]:
    from pydantic import BaseModel

    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    out: list[Any] = []
    for arg in getattr(annotation, "__args__", ()) or ():
        out.extend(_models_in_all(arg))
    for meta in getattr(annotation, "__metadata__", ()) or ():
        out.extend(_models_in_all(meta))
    origin = getattr(annotation, "__origin__", None)
    if origin is not None and origin is not list:
        out.extend(_models_in_all(origin))
    return out
