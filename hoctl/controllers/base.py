"""The :class:`Controller` base class shared by every controller."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar, NamedTuple

import numpy as np

from hoctl.controllers.knowledge import Knowledge, as_knowledge
from hoctl.controllers.params import ControllerParams
from hoctl.errors import InvalidParameterError, ShapeError, listed
from hoctl.robot import Robot

__all__ = ["Controller", "LawKernel", "RefSample", "sig"]


class RefSample(NamedTuple):
    """The reference at one instant: each ``(n,)`` [rad, rad/s, rad/s²]."""

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray


def sig(x: np.ndarray, p: float | np.ndarray) -> np.ndarray:
    """``sig(x)^p = sign(x) |x|^p`` (``sig(0)^p = 0``), element-wise."""
    return np.sign(x) * np.abs(x) ** p


class LawKernel(NamedTuple):
    """The compiled form of a controller's law, as :meth:`Controller.kernel` gives it.

    The kernel ``fn`` (a Numba function, beside its law: e.g.
    :mod:`hoctl.controllers.hosmc_kernel`) is called once per control period as
    ``fn(k, t, w, ref, *args, record)``: step ``k`` at time ``t`` [s], the simulator's work array
    ``w`` (the measured state in its rows ``Q``, ``DQ``; the kernel writes row ``OUT``), the
    reference ``ref`` ``(3, K, n)``, then ``args`` (the law's named records of parameters and
    states, which it advances in place, and its signal logs; see
    :mod:`hoctl.controllers.kernels`). The simulator turns ``w[OUT]`` into the torque with a
    Pinocchio call, by ``output``:

    - ``"accel"``: ``τ = knowledge.torque(q, q̇, out)`` (``M̂(q) out (+ Ĉ q̇ + Ĝ)``);
    - ``"torque+gravity"``: ``τ = out + knowledge.gravity(q)``.

    Attributes:
        fn: The kernel.
        args: Its arguments after the reference.
        output: ``"accel"`` or ``"torque+gravity"``.
        logs: The signal logs the kernel fills, by signal name (``(K, n)`` arrays or more),
            as the simulator's ``result.signals`` holds them (``None``: none).
        pre: A kernel run first, ``pre(k, t, w, ref, *pre_args)``, that prepares the inputs of
            ``ufuncs``.
        pre_args: Its arguments.
        ufuncs: ``(ufunc, inputs, out)`` triples evaluated after ``pre``, ``ufunc(*inputs,
            out=out)``: the law's transcendental functions (``power``, ``exp``) taken from NumPy
            itself, so the kernel's values are the NumPy law's to the last bit (NumPy's SIMD
            ``exp``/``power`` and the C library's differ in the last bit).
        fused: A kernel that does ``pre``, the ufuncs and the law in one call,
            ``fused(k, t, w, ref, *args, record, F, X)``, the ufuncs as NumPy's own loops
            planned by :func:`hoctl._numpy_loops.plan` (``F``, ``X``); the simulator uses it
            when the ufunc calls can be planned, else the three separate steps.
        motion: Whether the kernel also writes row ``MOTION``: the acceleration it expects the
            joints to take (its output less the terms that reject the unknown), as ``motion=``
            of :meth:`Knowledge.torque` (default: the output itself).
    """

    fn: Any
    args: tuple
    output: str
    logs: Any = None
    pre: Any = None
    pre_args: tuple = ()
    ufuncs: tuple = ()
    fused: Any = None
    motion: bool = False


class Controller(ABC):
    """Base class of every controller.

    A controller maps the measured state and the reference to joint torques. The simulator calls
    :meth:`reset` once, then :meth:`compute` once per control period ``dt``; a controller with
    internal states (integrators, adaptive gains, network weights) advances them by ``dt`` inside
    :meth:`compute` (explicit Euler, after computing the output: a causal digital controller).

    Arrays may carry a leading batch axis: ``q``, ``dq`` are ``(n,)`` or ``(B, n)`` and the torque
    has the same shape, so one controller object serves a single run or a batch of B runs.

    Parameters are one typed object, an instance of the class attribute :attr:`Params` (a
    :class:`~hoctl.controllers.ControllerParams` dataclass), validated once at construction and
    kept as :attr:`params`; keyword arguments override its fields. Subclasses implement
    :meth:`compute` (and :meth:`_reset` for internal states; :meth:`signals` to expose them to the
    simulator's log).

    Args:
        model: The robot model (or a :class:`Knowledge`) the controller uses.
        params: A :attr:`Params` instance (default: ``Params()``).
        uncertainty: ``"exact"``, ``"paper"`` (default) or ``"nominal"`` — see
            :mod:`hoctl.controllers.knowledge`.
        known_friction: The joint friction the controller compensates: ``"auto"`` (the
            URDF's), ``"urdf"``, ``"none"``, or a plant's resolved friction.
        **overrides: Fields of :attr:`Params` to change.

    Attributes:
        params: The validated parameters.
        knowledge: What the controller knows of the plant.
        n: Number of joints.
    """

    #: Registry name.
    name: ClassVar[str] = "controller"
    #: The parameter dataclass of this controller.
    Params: ClassVar[type[ControllerParams]] = ControllerParams

    def __init__(
        self,
        model: Robot | Knowledge,
        params: ControllerParams | None = None,
        *,
        uncertainty: str | Knowledge | None = None,
        known_friction: Any = "auto",
        **overrides: Any,
    ) -> None:
        self.knowledge = as_knowledge(model, uncertainty, friction=known_friction)
        self.n = self.knowledge.n
        self.params = self._make_params(params, overrides)
        self.params.check(self.n)
        self.dt: float | None = None
        self.batch: int | None = None

    @classmethod
    def _make_params(cls, params: ControllerParams | None, overrides: dict) -> ControllerParams:
        if params is None:
            unknown = sorted(set(overrides) - set(cls.Params.names()))
            if unknown:
                raise InvalidParameterError(
                    f"unknown parameter(s) {listed(unknown)} for controller {cls.name!r}; its "
                    f"parameters are {sorted(cls.Params.names())}."
                )
            return cls.Params(**overrides)
        if not isinstance(params, cls.Params):
            raise InvalidParameterError(
                f"params of {cls.name!r} must be a {cls.Params.__name__}, "
                f"got {type(params).__name__}."
            )
        return params.replace(**overrides) if overrides else params

    # -------------------------------------------------------------- life cycle
    def reset(
        self,
        *,
        t: float,
        q: np.ndarray,
        dq: np.ndarray,
        ref: RefSample,
        dt: float,
    ) -> None:
        """Initialise internal states for a run starting at ``t`` [s] in state ``(q, dq)``.

        Args:
            t: Start time [s].
            q: ``(n,)`` or ``(B, n)`` initial positions [rad].
            dq: Initial velocities, same shape [rad/s].
            ref: The reference at ``t``.
            dt: Control period [s].
        """
        if not (np.isfinite(dt) and dt > 0):
            raise InvalidParameterError(f"the control period dt must be > 0, got {dt}.")
        q = np.asarray(q, dtype=float)
        if q.shape[-1] != self.n or q.ndim > 2:
            raise ShapeError(
                f"controller for {self.n} joints got a state of shape {q.shape}; "
                f"expected ({self.n},) or (B, {self.n})."
            )
        self.dt = float(dt)
        self.batch = q.shape[0] if q.ndim == 2 else None
        self._reset(t, q, np.asarray(dq, dtype=float), ref)

    def _reset(self, t: float, q: np.ndarray, dq: np.ndarray, ref: RefSample) -> None:  # noqa: B027
        """Subclass hook: initialise internal states (default: none)."""

    @abstractmethod
    def compute(self, t: float, q: np.ndarray, dq: np.ndarray, ref: RefSample) -> np.ndarray:
        """Torque ``(n,)`` or ``(B, n)`` [N·m] for the measured state at time ``t`` [s]."""

    def signals(self) -> dict[str, np.ndarray]:
        """Internal signals of the last :meth:`compute` (logged by the simulator)."""
        return {}

    def kernel(self, steps: int, record: bool) -> LawKernel | None:
        """The compiled form of this law for one state, or ``None`` (default): the simulator
        then calls :meth:`compute`. Called after :meth:`reset`, for a run of ``steps`` control
        periods (``record``: fill the signal logs). A kernel must give what :meth:`compute`
        gives; a user-written controller needs none."""
        return None

    def rebuild_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of :func:`~hoctl.controllers.make_controller` that rebuild this
        controller: every parameter and the uncertainty mode (stored in a result's metadata).

        A controller built on a custom :class:`Knowledge` records the mode ``"custom"``, which
        ``make_controller`` refuses with a message asking for the Knowledge object itself.
        """
        out = {**self.params.as_dict(), "uncertainty": self.knowledge.mode}
        known = self.knowledge.rebuild_friction()
        if known is not None:
            out["known_friction"] = known
        return out

    def _state_shape(self) -> tuple[int, ...]:
        return (self.n,) if self.batch is None else (self.batch, self.n)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n={self.n}, uncertainty={self.knowledge.mode!r})"
