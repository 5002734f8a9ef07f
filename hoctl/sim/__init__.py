"""Closed-loop simulation: :func:`simulate` of a controller on a :class:`Plant` →
:class:`SimResult`."""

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
from hoctl.sim.integrators import (
    IMEXARS222,
    RK4,
    Integrator,
    SemiImplicitEuler,
    TimeStepping,
    register_integrator,
)
from hoctl.sim.plant import PinocchioPlant, Plant
from hoctl.sim.result import SimResult
from hoctl.sim.simulate import INTEGRATORS, DivergenceError, simulate

__all__ = [
    "IMEXARS222",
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
    "PinocchioPlant",
    "Plant",
    "SemiImplicitEuler",
    "Sensor",
    "SimResult",
    "SinusoidDisturbance",
    "TimeStepping",
    "as_disturbance",
    "paper_disturbance",
    "register_integrator",
    "simulate",
]
