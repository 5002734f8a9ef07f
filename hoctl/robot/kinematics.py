"""Forward kinematics of :class:`~hoctl.Robot`: frame poses, Jacobians and velocities, from
Pinocchio (``forwardKinematics``, ``updateFramePlacements``, ``computeFrameJacobian``,
``getFrameVelocity``, ``getFrameClassicalAcceleration``), for one state ``(n,)`` or a batch
``(B, n)``.

The **tool frame** — the default ``frame`` of every call — is the frame carried by the last joint
of the chain whose name marks a tool centre point (``tcp``, then ``tool``, then ``ee`` /
``end_effector``, then ``flange``), else the link deepest below that joint — never a link a
locked gripper's joint moves (a finger): the end of the main chain or the gripper's base;
``frame=`` names any other frame of :attr:`Kinematics.frames` (``hoctl info ROBOT`` lists
them).

Twists and Jacobian rows are ordered linear then angular: ``[v; ω]`` [m/s; rad/s]. The reference
frame of a velocity or Jacobian is one of

- ``"local_world_aligned"`` (the default): the velocity of the frame's origin, in world axes —
  what "the tool moves at 0.1 m/s along x" means;
- ``"local"``: the same velocity in the frame's own axes;
- ``"world"``: Pinocchio's spatial velocity at the world origin (its linear part is *not* the
  velocity of the frame's origin).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = ["REFERENCES", "TOOL_NAMES", "Kinematics"]

#: Names of the reference frames of velocities and Jacobians.
REFERENCES = ("local_world_aligned", "local", "world")
#: What a tool frame's name contains, by preference.
TOOL_NAMES = ("tcp", "tool", "end_effector", "ee", "flange")


class Kinematics:
    """Mixin of :class:`~hoctl.Robot`: needs ``_model``, ``_n``, ``_name``, ``_pin`` and
    ``_arg``/``_args`` (:class:`~hoctl.robot._checks.ArgumentChecks`)."""

    _kin_data = None
    _tool_frame: str | None = None
    _frames: tuple[str, ...] | None = None

    # ------------------------------------------------------------------ frames
    @property
    def frames(self) -> tuple[str, ...]:
        """Names of the frames a kinematic call accepts: links and operational frames."""
        if self._frames is None:
            pin = self._pin
            kinds = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
            self._frames = tuple(f.name for f in self._model.frames if f.type in kinds)
        return self._frames

    @property
    def tool_frame(self) -> str:
        """The default frame of the kinematic calls (see the module's docstring)."""
        if self._tool_frame is None:
            desc = getattr(self, "_description", None)
            fingers = set(desc.gripper_links) if desc is not None else set()
            self._tool_frame = _tool_frame(self._model, self._pin, self.frames, fingers)
        return self._tool_frame

    def frame_id(self, frame: str | None = None) -> int:
        """Pinocchio's index of ``frame`` (``None``: the tool frame).

        Raises:
            InvalidParameterError: Not a frame of this robot (the message lists some).
        """
        name = self.tool_frame if frame is None else frame
        if not isinstance(name, str) or name not in self.frames:
            known = ", ".join(self.frames[-8:])
            raise InvalidParameterError(
                f"{self._name} has no frame {name!r}; its frames end with: {known} "
                f"(`hoctl info {self._name}` lists them all)."
            )
        return int(self._model.getFrameId(name))

    def _kdata(self):
        if self._kin_data is None:
            self._kin_data = self._model.createData()
        return self._kin_data

    def _reference(self, reference: str):
        if reference not in REFERENCES:
            raise InvalidParameterError(
                f"reference must be one of {', '.join(REFERENCES)}, got {reference!r}."
            )
        return getattr(self._pin.ReferenceFrame, reference.upper())

    # ------------------------------------------------------------------ poses
    def frame_pose(self, q: Any, frame: str | None = None) -> np.ndarray:
        """The pose of ``frame`` in the world: a homogeneous transform.

        Args:
            q: ``(n,)`` or ``(B, n)`` joint positions [rad or m].
            frame: A frame name; ``None``: the tool frame.

        Returns:
            ``(4, 4)`` or ``(B, 4, 4)``: rotation in ``[:3, :3]``, position [m] in ``[:3, 3]``.
        """
        fid = self.frame_id(frame)
        q, batched = self._arg(q, "q")
        m, d, pin = self._model, self._kdata(), self._pin

        def one(qi):
            pin.framesForwardKinematics(m, d, qi)
            return d.oMf[fid].homogeneous

        return _stack(one, q, batched, (4, 4))

    def frame_position(self, q: Any, frame: str | None = None) -> np.ndarray:
        """The position of ``frame``'s origin in the world [m]: ``(3,)`` or ``(B, 3)``."""
        return self.frame_pose(q, frame)[..., :3, 3]

    def jacobian(
        self, q: Any, frame: str | None = None, reference: str = "local_world_aligned"
    ) -> np.ndarray:
        """The frame Jacobian ``J(q)``, with ``[v; ω] = J q̇``.

        Args:
            q: ``(n,)`` or ``(B, n)`` joint positions [rad or m].
            frame: A frame name; ``None``: the tool frame.
            reference: ``"local_world_aligned"`` (default), ``"local"`` or ``"world"`` (see
                the module's docstring).

        Returns:
            ``(6, n)`` or ``(B, 6, n)``: rows v [m/s] then ω [rad/s] per unit joint velocity.
        """
        fid, rf = self.frame_id(frame), self._reference(reference)
        q, batched = self._arg(q, "q")
        m, d, pin = self._model, self._kdata(), self._pin

        def one(qi):
            return pin.computeFrameJacobian(m, d, qi, fid, rf)

        return _stack(one, q, batched, (6, self._n))

    def frame_velocity(
        self, q: Any, dq: Any, frame: str | None = None, reference: str = "local_world_aligned"
    ) -> np.ndarray:
        """The twist ``[v; ω]`` of ``frame`` [m/s; rad/s]: ``(6,)`` or ``(B, 6)``."""
        fid, rf = self.frame_id(frame), self._reference(reference)
        (q, dq), batched = self._args((q, "q"), (dq, "dq"))
        m, d, pin = self._model, self._kdata(), self._pin

        def one(qi, dqi):
            pin.forwardKinematics(m, d, qi, dqi)
            return pin.getFrameVelocity(m, d, fid, rf).vector

        return _stack(one, q, batched, (6,), dq)

    def frame_acceleration(
        self,
        q: Any,
        dq: Any,
        ddq: Any,
        frame: str | None = None,
        reference: str = "local_world_aligned",
    ) -> np.ndarray:
        """The classical acceleration ``[a; α]`` of ``frame``'s origin (``J q̈ + J̇ q̇``)
        [m/s²; rad/s²]: ``(6,)`` or ``(B, 6)``."""
        fid, rf = self.frame_id(frame), self._reference(reference)
        (q, dq, ddq), batched = self._args((q, "q"), (dq, "dq"), (ddq, "ddq"))
        m, d, pin = self._model, self._kdata(), self._pin

        def one(qi, dqi, ddqi):
            pin.forwardKinematics(m, d, qi, dqi, ddqi)
            return pin.getFrameClassicalAcceleration(m, d, fid, rf).vector

        return _stack(one, q, batched, (6,), dq, ddq)


def _stack(one, q, batched, shape, *more) -> np.ndarray:
    """``one(q, *more)`` for one state, or stacked over a batch's rows."""
    if not batched:
        return np.array(one(q, *more), dtype=float)
    out = np.empty((q.shape[0], *shape))
    for i in range(q.shape[0]):
        out[i] = one(q[i], *(x[i] for x in more))
    return out


def _tool_frame(model, pin, frames: tuple[str, ...], fingers=frozenset()) -> str:
    """The tool frame: see the module's docstring (``fingers``: the links a locked gripper's
    joints move, never taken)."""
    last = model.njoints - 1
    body = pin.FrameType.BODY, pin.FrameType.OP_FRAME
    carried = [f for f in model.frames if f.parentJoint == last and f.type in body]
    carried = [f for f in carried if f.name not in fingers] or carried
    if not carried:  # no movable joint: the last link
        return frames[-1]
    for key in TOOL_NAMES:
        named = [f.name for f in carried if key in f.name.lower()]
        if named:
            return named[-1] if key != "tool" else min(named, key=len)
    return max(carried, key=lambda f: _depth(model, pin, f)).name


def _depth(model, pin, frame) -> int:
    """How many frames lie between ``frame`` and its joint's frame."""
    depth, seen = 0, set()
    while frame.parentFrame not in seen and frame.type != pin.FrameType.JOINT:
        seen.add(frame.parentFrame)
        frame = model.frames[frame.parentFrame]
        depth += 1
    return depth
