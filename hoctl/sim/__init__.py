"""Closed-loop simulation: :func:`simulate` → :class:`SimResult`."""

from hoctl.sim.disturbance import Disturbance, Sinusoidal, as_disturbance, paper_disturbance
from hoctl.sim.result import SimResult
from hoctl.sim.simulate import INTEGRATORS, DivergenceError, simulate

__all__ = [
    "INTEGRATORS",
    "Disturbance",
    "DivergenceError",
    "SimResult",
    "Sinusoidal",
    "as_disturbance",
    "paper_disturbance",
    "simulate",
]
