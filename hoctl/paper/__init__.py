"""Everything specific to Zhang et al. 2022 (*High-Order Sliding Mode Control for Three-Joint Rigid
Manipulators Based on an Improved Particle Swarm Optimization Neural Network*, Mathematics 10(19)
3418): the paper's printed values and the protocols that reproduce its tables, kept apart from the
general-purpose layers (``hoctl.optim``, ``hoctl.controllers``, ...) that they use. Today:
:mod:`hoctl.paper.table2`, the paper's Table 2 (PSO vs IPSO on five benchmark functions).
"""

from __future__ import annotations

from hoctl.paper.table2 import (
    OPTIMIZERS,
    PAPER_COUNTERPART,
    PAPER_RELIABLE,
    PAPER_TABLE2,
    PRESET_VARIANTS,
    RunStats,
    Table2Protocol,
    Table2Result,
    ablation_variants,
    default_methods,
    plot_convergence,
    run_table2,
)

__all__ = [
    "OPTIMIZERS",
    "PAPER_COUNTERPART",
    "PAPER_RELIABLE",
    "PAPER_TABLE2",
    "PRESET_VARIANTS",
    "RunStats",
    "Table2Protocol",
    "Table2Result",
    "ablation_variants",
    "default_methods",
    "plot_convergence",
    "run_table2",
]
