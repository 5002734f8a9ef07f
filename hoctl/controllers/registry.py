"""Controllers by name: :data:`REGISTRY`, :func:`register`, :func:`make_controller`."""

from __future__ import annotations

from typing import Any

from hoctl.controllers.base import Controller
from hoctl.controllers.computed_torque import ComputedTorque
from hoctl.controllers.hosmc import HOSMC
from hoctl.controllers.hosmc_nna import HOSMCNNA
from hoctl.controllers.pd import PD
from hoctl.controllers.smc import SMC
from hoctl.controllers.tuned import HOSMCNNIPSO, HOSMCNNPSO
from hoctl.errors import InvalidParameterError, listed

__all__ = [
    "REGISTRY",
    "accepted_parameters",
    "available_controllers",
    "make_controller",
    "register",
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


def accepted_parameters(cls: type[Controller]) -> set[str]:
    """Keyword parameters a controller class accepts: its :attr:`~Controller.Params` fields and
    ``uncertainty`` (and, for a controller with its own keyword constructor, those keywords)."""
    import inspect

    names = set(cls.Params.names()) | {"uncertainty"}
    for klass in cls.__mro__:
        init = klass.__dict__.get("__init__")
        if init is None or klass is object:
            continue
        params = inspect.signature(init).parameters.values()
        names |= {
            p.name
            for p in params
            if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)
            and p.name not in ("self", "model", "params")
        }
        if not any(p.kind is p.VAR_KEYWORD for p in params):
            break
    return names


def make_controller(name: str, model, params: Any = None, **kwargs: Any) -> Controller:
    """Build the controller registered as ``name`` for ``model``.

    ``make_controller(result.meta["controller"], robot, **result.meta["params"])`` rebuilds the
    controller of a result.

    Args:
        name: A registered name (:func:`available_controllers`).
        model: The robot (or a :class:`~hoctl.controllers.Knowledge`).
        params: A parameter object of the controller (its ``Params`` class), optional.
        **kwargs: The controller's parameters (overriding ``params``) and ``uncertainty``.

    Raises:
        InvalidParameterError: Unknown name (the message lists the known ones) or parameter.
    """
    cls = REGISTRY.get(name)
    if cls is None:
        raise InvalidParameterError(
            f"unknown controller {name!r}; available: {', '.join(available_controllers())}."
        )
    unknown = sorted(set(kwargs) - accepted_parameters(cls))
    if unknown:
        raise InvalidParameterError(
            f"unknown parameter(s) {listed(unknown)} for controller {name!r}; its parameters are "
            f"{sorted(accepted_parameters(cls) - {'uncertainty'})}."
        )
    return cls(model, **kwargs) if params is None else cls(model, params, **kwargs)
