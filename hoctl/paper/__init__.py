"""Everything specific to Zhang et al. (2022): the paper's arm in closed form, its scenario and
controllers, its Table 2, its claims and the reproduction report.

This wing only imports downward (robot, controllers, simulation, optimisers, tuning, plots); nothing
below it imports it.
"""

from hoctl.paper.report import Claim, Report
from hoctl.paper.reproduction import reproduce
from hoctl.paper.scenario import PAPER_CONTROLLERS, PAPER_SMC_EPSILON, paper_scenario

__all__ = [
    "PAPER_CONTROLLERS",
    "PAPER_SMC_EPSILON",
    "Claim",
    "Report",
    "paper_scenario",
    "reproduce",
]
