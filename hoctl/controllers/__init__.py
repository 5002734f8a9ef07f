"""Controllers: the paper's SMC, HOSMC and HOSMC-NNA, plus PD and computed-torque baselines.

Every controller is a small class deriving from :class:`Controller` with its parameters as one
typed :class:`ControllerParams` dataclass, registered by name in :data:`REGISTRY`;
:func:`make_controller` builds one by name.
"""

from __future__ import annotations

from hoctl.controllers.base import Controller, LawKernel, RefSample, sig
from hoctl.controllers.computed_torque import ComputedTorque, ComputedTorqueParams
from hoctl.controllers.hosmc import (
    ADAPTATION_LAWS,
    HOSMC,
    VARIANTS,
    GainAdaptation,
    HOSMCParams,
    SlidingVariable,
    super_twisting_lyapunov,
)
from hoctl.controllers.hosmc_nna import HOSMCNNA, NN_SIGNALS, HOSMCNNAParams
from hoctl.controllers.knowledge import UNCERTAINTY_MODES, Knowledge, KnownFriction, as_knowledge
from hoctl.controllers.params import ControllerParams, Gain, gain, gain_field, scalar_field
from hoctl.controllers.params_file import load_params, save_params, shipped_params_file
from hoctl.controllers.pd import PD, PDParams
from hoctl.controllers.rbf import RBFNetwork
from hoctl.controllers.registry import (
    REGISTRY,
    accepted_parameters,
    available_controllers,
    make_controller,
    register,
)
from hoctl.controllers.smc import SMC, SMCParams
from hoctl.controllers.step import ControllerStep
from hoctl.controllers.tuned import HOSMCNNIPSO, HOSMCNNPSO, TunedHOSMCNNA, TunedParams

__all__ = [
    "ADAPTATION_LAWS",
    "HOSMC",
    "HOSMCNNA",
    "HOSMCNNIPSO",
    "HOSMCNNPSO",
    "NN_SIGNALS",
    "PD",
    "REGISTRY",
    "SMC",
    "UNCERTAINTY_MODES",
    "VARIANTS",
    "ComputedTorque",
    "ComputedTorqueParams",
    "Controller",
    "ControllerParams",
    "ControllerStep",
    "Gain",
    "GainAdaptation",
    "HOSMCNNAParams",
    "HOSMCParams",
    "Knowledge",
    "KnownFriction",
    "LawKernel",
    "PDParams",
    "RBFNetwork",
    "RefSample",
    "SMCParams",
    "SlidingVariable",
    "TunedHOSMCNNA",
    "TunedParams",
    "accepted_parameters",
    "as_knowledge",
    "available_controllers",
    "gain",
    "gain_field",
    "load_params",
    "make_controller",
    "register",
    "save_params",
    "scalar_field",
    "shipped_params_file",
    "sig",
    "super_twisting_lyapunov",
]
