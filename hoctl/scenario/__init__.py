"""Scenarios: what a closed-loop run is (robot, reference, disturbance, uncertainty, horizon) and
the TOML files that describe them."""

from hoctl.scenario.cartesian import CartesianSection, CircleSection, LineSection
from hoctl.scenario.plant import PLANT_KINDS, PlantChoice
from hoctl.scenario.scenario import (
    DEFAULT_CONTROLLERS,
    REFERENCE_SECTIONS,
    QuinticSection,
    ReferenceSection,
    Scenario,
    SinusoidSection,
    ViaPointsSection,
)
from hoctl.scenario.toml import load_scenario, scenario_from_dict

__all__ = [
    "DEFAULT_CONTROLLERS",
    "PLANT_KINDS",
    "REFERENCE_SECTIONS",
    "CartesianSection",
    "CircleSection",
    "LineSection",
    "PlantChoice",
    "QuinticSection",
    "ReferenceSection",
    "Scenario",
    "SinusoidSection",
    "ViaPointsSection",
    "load_scenario",
    "scenario_from_dict",
]
