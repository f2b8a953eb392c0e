"""Studies at scale: gain sweeps, Monte Carlo, controller comparison, gain tuning."""

from spacerobot.studies.engine import results_frame, run_chunk, run_study
from spacerobot.studies.spec import RunSpec, StudySpec, expand, load_study

__all__ = [
    "RunSpec",
    "StudySpec",
    "expand",
    "load_study",
    "results_frame",
    "run_chunk",
    "run_study",
]
