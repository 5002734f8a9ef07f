"""Robustness studies: each controller of a scenario on N sampled plants that differ from the
model it believes (:mod:`hoctl.robustness.study`), run on one process, a local process pool or
Ray (:mod:`hoctl.robustness.backends`), and their plots and reports
(:mod:`hoctl.robustness.report`)."""

from hoctl.robustness.backends import STUDY_BACKENDS
from hoctl.robustness.study import (
    OUTCOMES,
    PlantDistribution,
    StudyResult,
    load_study,
    plant_sample,
    run_sample,
    study,
)

__all__ = [
    "OUTCOMES",
    "STUDY_BACKENDS",
    "PlantDistribution",
    "StudyResult",
    "load_study",
    "plant_sample",
    "run_sample",
    "study",
]
