"""Controllers: the paper's SMC, HOSMC and HOSMC-NNA, plus PD and computed-torque baselines.

Every controller is a small class deriving from :class:`Controller`, registered by name in
:data:`REGISTRY`; :func:`make_controller` builds one by name.
"""

from __future__ import annotations

from hoctl.controllers.base import Controller, RefSample, gain, sig
from hoctl.controllers.computed_torque import ComputedTorque
from hoctl.controllers.hosmc import ADAPTATION_LAWS, HOSMC, VARIANTS, super_twisting_lyapunov
from hoctl.controllers.hosmc_nna import HOSMCNNA
from hoctl.controllers.knowledge import UNCERTAINTY_MODES, Knowledge, as_knowledge
from hoctl.controllers.pd import PD
from hoctl.controllers.rbf import RBFNetwork
from hoctl.controllers.smc import SMC
from hoctl.controllers.tuned import HOSMCNNIPSO, HOSMCNNPSO, TunedHOSMCNNA, shipped_params_file
from hoctl.errors import InvalidParameterError

__all__ = [
    "ADAPTATION_LAWS",
    "HOSMC",
    "HOSMCNNA",
    "HOSMCNNIPSO",
    "HOSMCNNPSO",
    "PD",
    "REGISTRY",
    "SMC",
    "UNCERTAINTY_MODES",
    "VARIANTS",
    "ComputedTorque",
    "Controller",
    "Knowledge",
    "RBFNetwork",
    "RefSample",
    "TunedHOSMCNNA",
    "accepted_parameters",
    "as_knowledge",
    "available_controllers",
    "gain",
    "make_controller",
    "register",
    "shipped_params_file",
    "sig",
    "super_twisting_lyapunov",
]

#: Controller classes by name.
REGISTRY: dict[str, type[Controller]] = {}


def register(cls: type[Controller]) -> type[Controller]:
    """Register a controller class under ``cls.name`` (usable as a class decorator)."""
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise InvalidParameterError(f"{cls!r} is not a Controller subclass.")
    REGISTRY[cls.name] = cls
    return cls


for _cls in (PD, ComputedTorque, SMC, HOSMC, HOSMCNNA, HOSMCNNPSO, HOSMCNNIPSO):
    register(_cls)


def available_controllers() -> list[str]:
    """The registered controller names."""
    return sorted(REGISTRY)


def make_controller(name: str, model, **params) -> Controller:
    """Build the controller registered as ``name`` for ``model``.

    Raises:
        InvalidParameterError: Unknown name (the message lists the known ones).
    """
    cls = REGISTRY.get(name)
    if cls is None:
        raise InvalidParameterError(
            f"unknown controller {name!r}; available: {', '.join(available_controllers())}."
        )
    unknown = sorted(set(params) - accepted_parameters(cls))
    if unknown:
        raise InvalidParameterError(
            f"unknown parameter(s) {unknown} for controller {name!r}; its parameters are "
            f"{sorted(accepted_parameters(cls))}."
        )
    return cls(model, **params)


def accepted_parameters(cls: type[Controller]) -> set[str]:
    """Keyword parameters a controller class accepts (its own and those it passes on)."""
    import inspect

    names: set[str] = set()
    for klass in cls.__mro__:
        init = klass.__dict__.get("__init__")
        if init is None or klass is object:
            continue
        params = inspect.signature(init).parameters.values()
        names |= {
            p.name
            for p in params
            if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)
            and p.name not in ("self", "model")
        }
        if not any(p.kind is p.VAR_KEYWORD for p in params):
            break
    return names
