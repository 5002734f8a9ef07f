"""Per-joint sinusoids, and the paper's reference ``q_d = 0.1 sin t``."""

from __future__ import annotations

import numpy as np

from hoctl.errors import InvalidParameterError
from hoctl.trajectories.base import Reference, as_joint_array

__all__ = ["Sinusoid", "paper_reference"]


class Sinusoid(Reference):
    """``q_d(t) = offset + amplitude · sin(omega · t + phase)`` per joint.

    Every argument is a number (all joints) or ``(n,)``; ``n`` is taken from the first array
    argument, or given.

    Args:
        amplitude: Amplitude [rad or m].
        omega: Angular frequency [rad/s] (``2π f``).
        phase: Phase [rad].
        offset: Offset [rad or m].
        n: Number of joints (needed when every argument is a number).
    """

    def __init__(self, amplitude=0.1, omega=1.0, phase=0.0, offset=0.0, n: int | None = None):
        args = {"amplitude": amplitude, "omega": omega, "phase": phase, "offset": offset}
        if n is None:
            sizes = {np.size(v) for v in args.values() if np.ndim(v) > 0}
            if len(sizes) > 1:
                raise InvalidParameterError(f"Sinusoid arguments have different lengths {sizes}.")
            if not sizes:
                raise InvalidParameterError(
                    "give n= (number of joints) when all arguments are numbers."
                )
            n = sizes.pop()
        self.n = int(n)
        self.amplitude = as_joint_array(amplitude, self.n, "amplitude")
        self.omega = as_joint_array(omega, self.n, "omega")
        self.phase = as_joint_array(phase, self.n, "phase")
        self.offset = as_joint_array(offset, self.n, "offset")

    def evaluate(self, t):
        arg = np.outer(t, self.omega) + self.phase
        s, c = np.sin(arg), np.cos(arg)
        a, w = self.amplitude, self.omega
        return self.offset + a * s, a * w * c, -a * w * w * s


def paper_reference(n: int = 3) -> Sinusoid:
    """The paper's reference: ``q_d = 0.1 sin t`` [rad] on every joint."""
    return Sinusoid(0.1, 1.0, n=n)
