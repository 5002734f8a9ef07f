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
    "ENTRY_POINT_GROUP",
    "REGISTRY",
    "accepted_parameters",
    "available_controllers",
    "controller_summary",
    "load_entry_points",
    "make_controller",
    "register",
]

#: Controller classes by name.
REGISTRY: dict[str, type[Controller]] = {}
#: The entry point group of installed packages' controllers (:func:`load_entry_points`).
ENTRY_POINT_GROUP = "hoctl.controllers"
_ENTRY_POINTS_LOADED = False


def register(cls: type[Controller]) -> type[Controller]:
    """Register a controller class under ``cls.name`` (usable as a class decorator)."""
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise InvalidParameterError(f"{cls!r} is not a Controller subclass.")
    REGISTRY[cls.name] = cls
    return cls


for _cls in (PD, ComputedTorque, SMC, HOSMC, HOSMCNNA, HOSMCNNPSO, HOSMCNNIPSO):
    register(_cls)


def available_controllers() -> list[str]:
    """The registered controller names (the built-in ones, those imported, and those of
    installed packages' ``hoctl.controllers`` entry points)."""
    load_entry_points()
    return sorted(REGISTRY)


def controller_summary(name: str) -> str:
    """A registered controller's one-line description: the first sentence of its docstring, as
    plain text (``""`` without one)."""
    import re

    doc = (REGISTRY[name].__doc__ or "").strip()
    text = " ".join(doc.split("\n\n")[0].split())
    text = re.sub(r":\w+:`~?([\w.]+)`", lambda m: m.group(1).rsplit(".", 1)[-1], text)
    text = text.replace("``", "")
    end = text.find(". ")
    return text[: end + 1] if end >= 0 else text


def unknown_controller(name: str) -> InvalidParameterError:
    """The error for an unknown controller name: the close names, the known ones, and how to
    bring one's own."""
    import difflib

    known = available_controllers()
    close = difflib.get_close_matches(str(name), known, n=3, cutoff=0.6)
    hint = f" Did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    return InvalidParameterError(
        f"unknown controller {name!r}.{hint} Available: {', '.join(known)}; your own: "
        "--import FILE.py (or import = [...] in a scenario file)."
    )


def check_known(names) -> None:
    """Refuse an unknown controller name (:func:`unknown_controller`) before a command says or
    runs anything."""
    known = set(available_controllers())
    for name in names:
        if name not in known:
            raise unknown_controller(name)


def accepted_parameters(cls: type[Controller]) -> set[str]:
    """Keyword parameters a controller class accepts: its :attr:`~Controller.Params` fields and
    ``uncertainty`` (and, for a controller with its own keyword constructor, those keywords)."""
    import inspect

    names = set(cls.Params.names()) | {"uncertainty", "known_friction"}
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
        available_controllers()  # an installed package's entry point may provide it
        cls = REGISTRY.get(name)
    if cls is None:
        raise unknown_controller(name)
    unknown = sorted(set(kwargs) - accepted_parameters(cls))
    if unknown:
        raise InvalidParameterError(
            f"unknown parameter(s) {listed(unknown)} for controller {name!r}; its parameters are "
            f"{sorted(accepted_parameters(cls) - {'uncertainty', 'known_friction'})}."
        )
    return cls(model, **kwargs) if params is None else cls(model, params, **kwargs)


def load_entry_points() -> list[str]:
    """Register the controllers installed packages declare in the ``hoctl.controllers`` entry
    point group (once per process). A broken entry point is a warning naming it.

    Returns:
        The names registered.
    """
    global _ENTRY_POINTS_LOADED
    if _ENTRY_POINTS_LOADED:
        return []
    _ENTRY_POINTS_LOADED = True
    import warnings
    from importlib.metadata import entry_points

    from hoctl.errors import HoctlWarning

    before = dict(REGISTRY)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            obj = ep.load()
            if isinstance(obj, type) and issubclass(obj, Controller):
                register(obj)
        except Exception as exc:  # an installed package's fault: warn, go on
            warnings.warn(
                f"controller entry point '{ep.name} = {ep.value}' could not be loaded "
                f"({type(exc).__name__}: {exc}); its controllers are not available.",
                HoctlWarning,
                stacklevel=2,
            )
    return sorted(n for n in REGISTRY if before.get(n) is not REGISTRY[n])
