"""Closed-loop simulation: :func:`simulate` → :class:`SimResult`."""

from hoctl.sim.disturbance import (
    ConstantDisturbance,
    Disturbance,
    FunctionDisturbance,
    NoDisturbance,
    SinusoidDisturbance,
    as_disturbance,
    paper_disturbance,
)
from hoctl.sim.effects import Actuator, PayloadChange, Sensor
from hoctl.sim.friction import Friction
from hoctl.sim.integrators import RK4, Integrator, SemiImplicitEuler
from hoctl.sim.result import SimResult
from hoctl.sim.simulate import INTEGRATORS, DivergenceError, simulate

__all__ = [
    "INTEGRATORS",
    "RK4",
    "Actuator",
    "ConstantDisturbance",
    "Disturbance",
    "DivergenceError",
    "Friction",
    "FunctionDisturbance",
    "Integrator",
    "NoDisturbance",
    "PayloadChange",
    "SemiImplicitEuler",
    "Sensor",
    "SimResult",
    "SinusoidDisturbance",
    "as_disturbance",
    "paper_disturbance",
    "simulate",
]
