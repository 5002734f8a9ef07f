"""Tuning HOSMC-NNA with PSO/IPSO over batched closed-loop simulation (paper §6; docs/tuning.md)."""

from hoctl.tuning.backends import (
    BACKENDS,
    Backend,
    BatchedBackend,
    ProcessBackend,
    RayBackend,
    SerialBackend,
    make_backend,
)
from hoctl.tuning.problem import DIVERGENCE_PENALTY, EXTRAS, Evaluation, TuningProblem
from hoctl.tuning.tune import (
    OPTIMIZERS,
    CheckpointRefused,
    TuningResult,
    load_checkpoint,
    tune,
)

__all__ = [
    "BACKENDS",
    "DIVERGENCE_PENALTY",
    "EXTRAS",
    "OPTIMIZERS",
    "Backend",
    "BatchedBackend",
    "CheckpointRefused",
    "Evaluation",
    "ProcessBackend",
    "RayBackend",
    "SerialBackend",
    "TuningProblem",
    "TuningResult",
    "load_checkpoint",
    "make_backend",
    "tune",
]
