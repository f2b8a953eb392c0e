"""Summary figures and report of a study (placeholder until the report module lands)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from spacerobot.studies.spec import StudySpec

__all__ = ["write_study_outputs"]


def write_study_outputs(out: Path, spec: StudySpec, frame: pd.DataFrame) -> None:
    """Write the study's figures and report.html into ``out``."""
