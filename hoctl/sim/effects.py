"""What lies between the controller and the plant: the sensors (encoder quantisation, a delay,
velocity from positions) and the actuators (a delay, a first-order lag).

A :class:`Sensor` turns the true state into what the controller measures, once per control
period ``T_c``, in this order: the measurement noise of ``simulate(noise=...)``, quantisation to
``quantization`` (``round(q / Δ) Δ``), a delay of ``delay`` periods (before the first ``delay``
periods have passed, the first measurement), and the velocity: the true (noisy, delayed) one, or,
with ``velocity="difference"``, the first-order low-pass filtered finite difference of the
measured positions, ``v_k = v_{k−1} + a ((y_k − y_{k−1}) / T_c − v_{k−1})``,
``a = 1 − exp(−2π f_c T_c)`` (``v_0`` the true velocity).

An :class:`Actuator` turns the (saturated) commanded torque into the applied one: a delay of
``delay`` periods (zero torque until the first command arrives), then a first-order lag of time
constant ``lag`` [s], exact for a torque held over the period: ``τ_k = τ_{k−1} + (1 − exp(−T_c /
lag)) (u_k − τ_{k−1})`` (``τ_{−1} = 0``).

A :class:`PayloadChange` adds a point mass to the plant's last body from a given time on (the
tool picks up a load): from the first control instant at or after ``t`` the plant is
``robot.perturbed(payload=mass, payload_offset=offset)``, while the controller keeps its model.

All three run in the NumPy loop (the compiled loop serves runs without them).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = ["VELOCITIES", "Actuator", "PayloadChange", "Sensor"]

#: How a :class:`Sensor` measures the velocity.
VELOCITIES = ("true", "difference")


#: Longest sensor or actuator delay [control periods] (1000 s at 1 kHz; each delayed period is a
#: stored state).
MAX_DELAY = 10**6


def _nonneg_int(value, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise InvalidParameterError(f"{what} must be a whole number of control periods >= 0.")
    if value > MAX_DELAY:
        raise InvalidParameterError(
            f"{what} = {value:,} control periods is more than the {MAX_DELAY:,} hoctl simulates "
            "(each delayed period is held in memory)."
        )
    return int(value)


@dataclass(frozen=True)
class Sensor:
    """The measurement of the state.

    Attributes:
        quantization: Encoder resolution [rad or m]: a number or ``(n,)`` (``2π / counts`` for a
            rotary encoder of ``counts`` per revolution); ``None``: none.
        delay: Measurement delay [control periods].
        velocity: ``"true"`` or ``"difference"`` (filtered finite difference of the measured
            positions).
        cutoff: The difference filter's cut-off frequency [Hz].
    """

    quantization: Any = None
    delay: int = 0
    velocity: str = "true"
    cutoff: float = 50.0

    def __post_init__(self) -> None:
        _nonneg_int(self.delay, "Sensor.delay")
        if self.velocity not in VELOCITIES:
            raise InvalidParameterError(
                f"Sensor.velocity must be one of {', '.join(VELOCITIES)}, got {self.velocity!r}."
            )
        if not (math.isfinite(self.cutoff) and self.cutoff > 0):
            raise InvalidParameterError(f"Sensor.cutoff must be > 0 [Hz], got {self.cutoff!r}.")
        if self.quantization is not None:
            qz = np.asarray(self.quantization, dtype=float)
            if not (np.all(np.isfinite(qz)) and np.all(qz > 0)):
                raise InvalidParameterError("Sensor.quantization must be > 0 [rad or m].")

    @classmethod
    def encoder(cls, counts: int, **kwargs: Any) -> Sensor:
        """A rotary encoder of ``counts`` per revolution (quantisation ``2π / counts``)."""
        if isinstance(counts, bool) or not isinstance(counts, int) or counts < 1:
            raise InvalidParameterError(f"counts must be a whole number >= 1, got {counts!r}.")
        return cls(quantization=2 * math.pi / counts, **kwargs)

    def start(self, q0: np.ndarray, dq0: np.ndarray, control_dt: float) -> _SensorState:
        return _SensorState(self, q0, dq0, control_dt)


class _SensorState:
    def __init__(self, sensor: Sensor, q0, dq0, dt: float) -> None:
        self.s, self.dt = sensor, float(dt)
        self.q_buf: deque = deque(maxlen=sensor.delay + 1)
        self.dq_buf: deque = deque(maxlen=sensor.delay + 1)
        self.a = 1.0 - math.exp(-2 * math.pi * sensor.cutoff * self.dt)
        self.prev = None
        self.v = np.array(dq0, dtype=float)

    def __call__(self, qm: np.ndarray, dqm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = self.s
        if s.quantization is not None:
            step = np.asarray(s.quantization, dtype=float)
            qm = np.round(qm / step) * step
        if not self.q_buf:  # the first measurement also stands for the ones before it
            for _ in range(s.delay):
                self.q_buf.append(qm)
                self.dq_buf.append(dqm)
        self.q_buf.append(qm)
        self.dq_buf.append(dqm)
        y, dy = self.q_buf[0], self.dq_buf[0]
        if s.velocity == "true":
            return y, dy
        if self.prev is not None:
            self.v = self.v + self.a * ((y - self.prev) / self.dt - self.v)
        self.prev = y
        return y, self.v


@dataclass(frozen=True)
class Actuator:
    """The actuation of the commanded torque.

    Attributes:
        delay: Actuation delay [control periods].
        lag: First-order time constant [s] (0: none).
    """

    delay: int = 0
    lag: float = 0.0

    def __post_init__(self) -> None:
        _nonneg_int(self.delay, "Actuator.delay")
        if not (math.isfinite(self.lag) and self.lag >= 0):
            raise InvalidParameterError(f"Actuator.lag must be >= 0 [s], got {self.lag!r}.")

    def start(self, shape: tuple[int, ...], control_dt: float) -> _ActuatorState:
        return _ActuatorState(self, shape, control_dt)


class _ActuatorState:
    def __init__(self, actuator: Actuator, shape, dt: float) -> None:
        self.a = actuator
        zero = np.zeros(shape)
        self.buf: deque = deque([zero] * actuator.delay, maxlen=actuator.delay + 1)
        self.tau = zero
        self.alpha = 1.0 - math.exp(-dt / actuator.lag) if actuator.lag > 0 else 1.0

    def __call__(self, u: np.ndarray) -> np.ndarray:
        self.buf.append(u)
        u = self.buf[0]
        if self.alpha == 1.0:
            self.tau = u
        else:
            self.tau = self.tau + self.alpha * (u - self.tau)
        return self.tau


@dataclass(frozen=True)
class PayloadChange:
    """A payload the plant's last body picks up during the run.

    Attributes:
        t: When [s] (from the first control instant at or after it).
        mass: The payload [kg], > 0.
        offset: ``(3,)`` its position in the last joint's frame [m]; default: the origin of the
            last frame attached to that joint (the tool link), as :meth:`hoctl.Robot.perturbed`.
    """

    t: float
    mass: float
    offset: Any = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t) and self.t >= 0):
            raise InvalidParameterError(f"PayloadChange.t must be >= 0 [s], got {self.t!r}.")
        if not (math.isfinite(self.mass) and self.mass > 0):
            raise InvalidParameterError(f"PayloadChange.mass must be > 0 [kg], got {self.mass!r}.")

    def plant(self, robot):
        """The plant after the change."""
        return robot.perturbed(payload=float(self.mass), payload_offset=self.offset)
