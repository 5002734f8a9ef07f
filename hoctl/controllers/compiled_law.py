"""How a compiled law (:class:`~hoctl.controllers.LawKernel`) is called once per control period:
whether a controller's class has a kernel for the ``compute`` in use, and the kernel's calls and
arguments. Shared by the simulator's compiled loop and
:class:`~hoctl.controllers.ControllerStep`."""

from __future__ import annotations

from hoctl.controllers.base import Controller

__all__ = ["has_own_kernel", "law_calls"]


def has_own_kernel(controller: Controller) -> bool:
    """Whether the controller's class provides a kernel for the ``compute`` in use (a subclass
    that overrides ``compute`` runs its own law, on the NumPy path)."""
    cls = type(controller)
    owner = next((c for c in cls.__mro__ if "kernel" in vars(c)), None)
    if owner is None or owner is Controller:
        return False
    return cls.compute is owner.compute


def law_calls(law, record: bool):
    """The law's kernels and arguments: ``(fn, args, pre, pre_args, ufunc calls, operands)``,
    each ufunc call as ``(ufunc, (*inputs, out))`` (a positional ``out``: the cheapest call).
    With a fused kernel whose ufunc calls NumPy's loops can make from inside it
    (:mod:`hoctl._numpy_loops`), ``fn`` is that kernel and there is no ``pre`` and no ufunc
    call; ``operands`` then holds the arrays the plan points into (keep it while ``fn`` runs)."""
    calls = tuple((ufunc, (*inputs, out)) for ufunc, inputs, out in law.ufuncs)
    if law.fused is not None and calls:
        from hoctl._numpy_loops import plan

        planned = plan(calls)
        if planned is not None:
            return law.fused, (*law.args, record, *planned), None, (), (), calls
    return law.fn, (*law.args, record), law.pre, law.pre_args, calls, calls
