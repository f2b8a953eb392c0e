"""Scenario files for planar and spatial robots: the schema, loading, and one-line errors.

* :mod:`~spacerobot.config.schema`: the TOML format (:class:`ScenarioFile`), one schema for
  both kinds of robot (``kind = "planar"`` or ``"spatial"``).
* :mod:`~spacerobot.config.load`: :func:`load_scenario` (a file to its Scenario),
  :func:`load_scenario_file` (the validated file), :func:`scenario_from_dict`,
  :func:`scenario_file_from_dict`, :func:`resolve` and :func:`scenario_to_dict`.
* :mod:`~spacerobot.config.errors`: :class:`InputError`, the one-line wording of bad input.

Names are imported on first use: ``from spacerobot.config import InputError`` loads neither
pydantic nor the schema.
"""

from __future__ import annotations

from spacerobot._lazy import lazy

_EXPORTS = {
    "InputError": "errors",
    "base_parts": "load",
    "ScenarioFile": "schema",
    "load_scenario": "load",
    "load_scenario_file": "load",
    "resolve": "load",
    "scenario_file_from_dict": "load",
    "scenario_from_dict": "load",
    "scenario_to_dict": "load",
    "workspace_annulus": "load",
}

__all__ = sorted(_EXPORTS)


__getattr__ = lazy(__name__, {k: f"spacerobot.config.{v}" for k, v in _EXPORTS.items()})
