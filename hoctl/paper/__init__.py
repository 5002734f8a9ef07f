"""Everything specific to Zhang et al. (2022), *High-Order Sliding Mode Control for Three-Joint
Rigid Manipulators Based on an Improved Particle Swarm Optimization Neural Network* (Mathematics
10(19) 3418): the paper's arm in closed form, its scenario and controllers, its Table 2 (values,
protocol, plot), its claims and the reproduction report.

This wing only imports downward (robot, controllers, simulation, optimisers, tuning, plots); nothing
below it imports it.
"""

from hoctl.paper.report import Claim, Report
from hoctl.paper.reproduction import reproduce
from hoctl.paper.scenario import (
    PAPER_CONTROLLERS,
    PAPER_SMC_EPSILON,
    paper_scenario,
    robustness_scenario,
)
from hoctl.paper.table2 import PAPER_TABLE2, Table2Protocol, Table2Result, run_table2

__all__ = [
    "PAPER_CONTROLLERS",
    "PAPER_SMC_EPSILON",
    "PAPER_TABLE2",
    "Claim",
    "Report",
    "Table2Protocol",
    "Table2Result",
    "paper_scenario",
    "reproduce",
    "robustness_scenario",
    "run_table2",
]
