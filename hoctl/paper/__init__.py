"""Everything specific to Zhang et al. (2022), *High-Order Sliding Mode Control for Three-Joint
Rigid Manipulators Based on an Improved Particle Swarm Optimization Neural Network* (Mathematics
10(19) 3418): the paper's arm in closed form, its scenario and controllers, its Table 2 (values,
protocol, plot), its claims and the reproduction report.

This wing only imports downward (robot, controllers, simulation, optimisers, tuning, plots); nothing
below it imports it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hoctl._lazy import lazy_names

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

#: Names and their modules, imported on first use: ``paper_scenario`` does not import the
#: reproduction, Table 2 or the optimisers.
_LAZY = {
    "Claim": "hoctl.paper.report",
    "Report": "hoctl.paper.report",
    "reproduce": "hoctl.paper.reproduction",
    "PAPER_CONTROLLERS": "hoctl.paper.scenario",
    "PAPER_SMC_EPSILON": "hoctl.paper.scenario",
    "paper_scenario": "hoctl.paper.scenario",
    "robustness_scenario": "hoctl.paper.scenario",
    "PAPER_TABLE2": "hoctl.paper.table2",
    "Table2Protocol": "hoctl.paper.table2",
    "Table2Result": "hoctl.paper.table2",
    "run_table2": "hoctl.paper.table2",
}


__getattr__, __dir__ = lazy_names(__name__, _LAZY, __all__)


if TYPE_CHECKING:  # pragma: no cover
    from hoctl.paper.report import Claim, Report
    from hoctl.paper.reproduction import reproduce
    from hoctl.paper.scenario import (
        PAPER_CONTROLLERS,
        PAPER_SMC_EPSILON,
        paper_scenario,
        robustness_scenario,
    )
    from hoctl.paper.table2 import PAPER_TABLE2, Table2Protocol, Table2Result, run_table2
