"""Scenarios: a robot, a reference, a disturbance, an uncertainty mode and a horizon, run for any
controller. :func:`paper_scenario` is the paper's (§7)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = [
    "PAPER_CONTROLLERS",
    "PAPER_SMC_EPSILON",
    "Scenario",
    "load_scenario",
    "paper_scenario",
    "scenario_from_dict",
]

#: The paper's four controllers, in its order.
PAPER_CONTROLLERS = ("smc", "hosmc-nna", "hosmc-nn-pso", "hosmc-nn-ipso")

#: SMC switching gain of the paper scenario [rad/s²]. In the paper's uncertainty mode the SMC knows
#: M(q) but not f = −M⁻¹(C q̇ + G), so ε must dominate sup |f + d| along the scenario, which is
#: 4.09 rad/s² on joint 2 of the paper's arm (0.077 and 0.53 on joints 1 and 3): 1.2 × 4.09 → 5.
PAPER_SMC_EPSILON = 5.0


@dataclass(frozen=True)
class Scenario:
    """A closed-loop test case.

    Attributes:
        robot: Robot name or URDF path.
        joints: Joints to control (others locked), or ``None`` for all.
        amplitude: Reference amplitude [rad]: ``q_d = offset + amplitude · sin(omega t)``.
        omega: Reference angular frequency [rad/s].
        offset: ``"home"`` (the robot's SRDF reference posture if it has one, else zero),
            ``"zero"``, or ``(n,)`` positions [rad].
        initial_error: ``q(0) = q_d(0) + initial_error`` [rad] on every joint, ``q̇(0) = 0``.
        disturbance: ``"paper"`` (0.5 sin t [N·m] on every joint) or ``"none"``.
        uncertainty: ``"paper"``, ``"exact"`` or ``"nominal"`` (see
            :mod:`hoctl.controllers.knowledge`).
        T: Duration [s].
        dt: Plant step [s].
        control_dt: Controller period [s] (default ``dt``).
        integrator: ``"rk4"`` or ``"euler"``.
        controller_params: Per-controller parameter overrides of this scenario.
        reference_kind: ``"sinusoid"`` (``amplitude``, ``omega``, ``offset``), ``"quintic"`` or
            ``"via_points"`` (then ``reference_params`` gives ``start``/``goal``/``t_start``/
            ``t_end``, or ``times``/``points``).
        reference_params: Parameters of the quintic and via-point references.
        controllers: Controllers compared on this scenario (``hoctl compare``).
        late_start: Start of the late window of the metrics [s].
        name: A label.
    """

    robot: str = "three_joint_arm"
    joints: tuple[str, ...] | None = None
    amplitude: float = 0.1
    omega: float = 1.0
    offset: Any = "home"
    initial_error: float = 0.09
    disturbance: str = "paper"
    uncertainty: str = "paper"
    T: float = 10.0
    dt: float = 1e-3
    control_dt: float | None = None
    integrator: str = "rk4"
    controller_params: dict[str, dict[str, Any]] = field(default_factory=dict)
    reference_kind: str = "sinusoid"
    reference_params: dict[str, Any] = field(default_factory=dict)
    controllers: tuple[str, ...] = PAPER_CONTROLLERS
    late_start: float = 2.0
    name: str = "scenario"

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed."""
        return replace(self, **changes)

    def load_robot(self, n_threads: int | None = None):
        """The plant of the scenario (``n_threads``: threads of its batched dynamics)."""
        from hoctl.robot import load_robot

        return load_robot(
            self.robot, joints=list(self.joints) if self.joints else None, n_threads=n_threads
        )

    def home(self, robot) -> np.ndarray:
        """The reference offset ``(n,)`` [rad] for ``robot``."""
        if isinstance(self.offset, str):
            if self.offset == "zero":
                return np.zeros(robot.nv)
            if self.offset == "home":
                return _home_posture(robot)
            raise InvalidParameterError(
                f"offset must be 'home', 'zero' or n positions, got {self.offset!r}."
            )
        off = np.asarray(self.offset, dtype=float)
        if off.shape != (robot.nv,):
            raise InvalidParameterError(f"offset must have {robot.nv} values, got {off.shape}.")
        return off

    def reference(self, robot):
        """The scenario's reference for ``robot``."""
        from hoctl.trajectories import Quintic, Sinusoid, ViaPoints

        p = self.reference_params
        if self.reference_kind == "sinusoid":
            return Sinusoid(self.amplitude, self.omega, offset=self.home(robot))
        if self.reference_kind == "quintic":
            home = self.home(robot)
            ends = {}
            for key in ("start", "goal"):
                v = np.asarray(p.get(key, 0.0), dtype=float)
                if v.shape not in ((), (robot.nv,)):
                    raise InvalidParameterError(
                        f"reference.{key} must be a number or {robot.nv} values (one per joint of "
                        f"{robot.name}), got {v.size}."
                    )
                ends[key] = home + v
            start, goal = ends["start"], ends["goal"]
            return Quintic(
                np.broadcast_to(start, (robot.nv,)),
                np.broadcast_to(goal, (robot.nv,)),
                t_end=float(p.get("t_end", 0.5 * self.T)),
                t_start=float(p.get("t_start", 0.0)),
            )
        if self.reference_kind == "via_points":
            pts = np.asarray(p["points"], dtype=float)
            return ViaPoints(p["times"], self.home(robot) + pts)
        raise InvalidParameterError(
            f"unknown reference kind {self.reference_kind!r}; use sinusoid, quintic or via_points."
        )

    def initial_state(self, robot, reference) -> tuple[np.ndarray, np.ndarray]:
        """``(q0, dq0)`` [rad, rad/s]."""
        q_d0 = reference(0.0)[0]
        return q_d0 + self.initial_error, np.zeros(robot.nv)

    def controller(self, name: str, robot, **params):
        """Controller ``name`` with this scenario's overrides, then ``params``."""
        from hoctl.controllers import make_controller

        merged = {**self.controller_params.get(name, {}), **params}
        merged.setdefault("uncertainty", self.uncertainty)
        return make_controller(name, robot, **merged)

    def run(self, controller, robot=None, **simulate_kwargs):
        """Simulate ``controller`` (a name or a :class:`~hoctl.controllers.Controller`)."""
        from hoctl.sim import simulate

        robot = self.load_robot() if robot is None else robot
        if isinstance(controller, str):
            controller = self.controller(controller, robot)
        ref = self.reference(robot)
        q0, dq0 = self.initial_state(robot, ref)
        kwargs = {
            "T": self.T,
            "dt": self.dt,
            "control_dt": self.control_dt,
            "integrator": self.integrator,
            "disturbance": None if self.disturbance == "none" else self.disturbance,
            "q0": q0,
            "dq0": dq0,
            "meta": {"scenario": self.describe()},
        }
        kwargs.update(simulate_kwargs)
        return simulate(robot, controller, ref, **kwargs)

    def describe(self) -> dict[str, Any]:
        """Plain-data description (for metadata and reports)."""
        return {
            "robot": self.robot,
            "joints": list(self.joints) if self.joints else None,
            "reference": f"{self.amplitude:g} sin({self.omega:g} t) + offset ({self.offset})"
            if isinstance(self.offset, str)
            else f"{self.amplitude:g} sin({self.omega:g} t) + offset",
            "initial_error": self.initial_error,
            "disturbance": self.disturbance,
            "uncertainty": self.uncertainty,
            "T": self.T,
            "dt": self.dt,
            "control_dt": self.control_dt or self.dt,
            "integrator": self.integrator,
            "reference_kind": self.reference_kind,
            "late_start": self.late_start,
            "name": self.name,
        }


def _home_posture(robot) -> np.ndarray:
    """SRDF reference posture of the controlled joints, if the robot came with one."""
    desc = robot.description
    if desc.source and desc.q_reference:
        import pinocchio as pin

        try:
            full = pin.buildModelFromXML(desc.xml)
            q_full = np.array(desc.q_reference)
            return np.array(
                [q_full[full.joints[full.getJointId(n)].idx_q] for n in robot.joint_names]
            )
        except (RuntimeError, ValueError, IndexError):
            pass
    return np.zeros(robot.nv)


def paper_scenario(**changes) -> Scenario:
    """The paper's scenario (§7): the 3-joint arm, ``q_d = 0.1 sin t``, ``x(0) = (0.09, 0)``,
    ``τ_d = 0.5 sin t``, M known and f unknown, 10 s at 1 kHz; the SMC's ε sized to the unknown f
    (:data:`PAPER_SMC_EPSILON`)."""
    base = Scenario(controller_params={"smc": {"epsilon": PAPER_SMC_EPSILON}}, name="paper")
    return base.replace(**changes) if changes else base


# ---------------------------------------------------------------- scenario files (TOML)
_NUM = (int, float)


def _type_name(v: Any) -> str:
    return {str: "a string", bool: "a boolean", list: "an array", dict: "a table"}.get(
        type(v), type(v).__name__
    )


class _Reader:
    """Reads one TOML table, refusing unknown keys and wrong types with the key path named."""

    def __init__(self, table: dict, path: str, source: str) -> None:
        self.table, self.path, self.source, self.used = table, path, source, set()

    def _key(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str, message: str) -> InvalidParameterError:
        return InvalidParameterError(f"{self.source}: {self._key(key)} {message}")

    def get(self, key: str, kinds, default=None, *, what: str | None = None):
        self.used.add(key)
        if key not in self.table:
            return default
        value = self.table[key]
        ok = isinstance(value, kinds) and not (kinds == _NUM and isinstance(value, bool))
        if not ok:
            raise self.error(key, f"must be {what or _kinds_text(kinds)}, got {_type_name(value)}")
        return value

    def number(self, key: str, default, *, positive: bool = False):
        v = self.get(key, _NUM, default, what="a number")
        if v is not None and positive and not v > 0:
            raise self.error(key, f"must be > 0, got {v}")
        return None if v is None else float(v)

    def numbers(self, key: str, default=None):
        v = self.get(key, (list, *_NUM), default, what="a number or an array of numbers")
        if isinstance(v, list):
            flat = np.asarray(v, dtype=object).ravel()
            if not all(isinstance(x, _NUM) and not isinstance(x, bool) for x in flat):
                raise self.error(key, "must contain numbers only")
            return np.asarray(v, dtype=float)
        return v

    def table_of(self, key: str) -> _Reader:
        t = self.get(key, dict, {}, what="a table")
        return _Reader(t, self._key(key), self.source)

    def finish(self) -> None:
        unknown = sorted(set(self.table) - self.used)
        if unknown:
            known = ", ".join(sorted(self.used))
            raise InvalidParameterError(
                f"{self.source}: unknown key {self._key(unknown[0])!r}"
                f"{f' (this table knows: {known})' if known else ''}"
            )


def _kinds_text(kinds) -> str:
    if kinds == _NUM:
        return "a number"
    kinds = kinds if isinstance(kinds, tuple) else (kinds,)
    return " or ".join(_type_name(k()) if k is not type(None) else "nothing" for k in kinds)


def scenario_from_dict(data: dict, source: str = "scenario") -> Scenario:
    """Build a :class:`Scenario` from the tables of a scenario file (see ``scenarios/paper.toml``).

    Raises:
        InvalidParameterError: Unknown keys or wrong types, naming the key path.
    """
    from hoctl.controllers import available_controllers
    from hoctl.controllers.knowledge import UNCERTAINTY_MODES

    top = _Reader(data, "", source)
    name = top.get("name", str, "scenario")
    T = top.number("T", 10.0, positive=True)
    dt = top.number("dt", 1e-3, positive=True)
    control_dt = top.number("control_dt", None, positive=True)
    integrator = top.get("integrator", str, "rk4")
    if integrator not in ("rk4", "euler"):
        raise top.error("integrator", f"must be 'rk4' or 'euler', got {integrator!r}")
    uncertainty = top.get("uncertainty", str, "paper")
    if uncertainty not in UNCERTAINTY_MODES:
        raise top.error(
            "uncertainty", f"must be one of {list(UNCERTAINTY_MODES)}, got {uncertainty!r}"
        )
    late_start = top.number("late_start", 2.0)

    rob = top.table_of("robot")
    robot = rob.get("name", str, "three_joint_arm")
    joints = rob.get("joints", list, None)
    if joints is not None and not all(isinstance(j, str) for j in joints):
        raise rob.error("joints", "must be an array of joint names (strings)")
    rob.finish()

    ref = top.table_of("reference")
    kind = ref.get("type", str, "sinusoid")
    offset = ref.get("offset", (str, list), "home", what="'home', 'zero' or an array of numbers")
    if isinstance(offset, str) and offset not in ("home", "zero"):
        raise ref.error("offset", f"must be 'home', 'zero' or an array of numbers, got {offset!r}")
    amplitude = ref.number("amplitude", 0.1)
    omega = ref.number("omega", 1.0)
    ref_params: dict[str, Any] = {}
    if kind == "sinusoid":
        pass
    elif kind == "quintic":
        ref_params = {
            "start": ref.numbers("start", 0.0),
            "goal": ref.numbers("goal", 0.5),
            "t_start": ref.number("t_start", 0.0),
            "t_end": ref.number("t_end", 0.5 * T, positive=True),
        }
    elif kind == "via_points":
        times = ref.numbers("times")
        points = ref.numbers("points")
        if times is None or points is None:
            raise ref.error("times", "and reference.points are required for type = 'via_points'")
        ref_params = {"times": times, "points": points}
    else:
        raise ref.error("type", f"must be 'sinusoid', 'quintic' or 'via_points', got {kind!r}")
    ref.finish()

    init = top.table_of("initial")
    initial_error = init.number("error", 0.09)
    init.finish()

    dist = top.table_of("disturbance")
    disturbance = dist.get("type", str, "paper")
    if disturbance not in ("paper", "none"):
        raise dist.error("type", f"must be 'paper' or 'none', got {disturbance!r}")
    dist.finish()

    names = top.get(
        "controllers", list, list(PAPER_CONTROLLERS), what="an array of controller names"
    )
    known = set(available_controllers())
    for c in names:
        if not isinstance(c, str) or c not in known:
            raise top.error(
                "controllers", f"names unknown controller {c!r}; known: {sorted(known)}"
            )
    params_tbl = top.table_of("params")
    controller_params: dict[str, dict[str, Any]] = {}
    for cname in list(params_tbl.table):
        if cname not in known:
            raise params_tbl.error(cname, f"is not a controller; known: {sorted(known)}")
        sub = params_tbl.get(cname, dict, {}, what="a table of parameters")
        controller_params[cname] = dict(sub)
    params_tbl.finish()
    top.finish()
    return Scenario(
        robot=robot,
        joints=tuple(joints) if joints else None,
        amplitude=amplitude,
        omega=omega,
        offset=np.asarray(offset, dtype=float) if isinstance(offset, list) else offset,
        initial_error=initial_error,
        disturbance=disturbance,
        uncertainty=uncertainty,
        T=T,
        dt=dt,
        control_dt=control_dt,
        integrator=integrator,
        controller_params=controller_params,
        reference_kind=kind,
        reference_params=ref_params,
        controllers=tuple(names),
        late_start=late_start,
        name=name,
    )


def load_scenario(path) -> Scenario:
    """Read a TOML scenario file.

    Raises:
        HoctlError: Missing file, invalid TOML, unknown keys or wrong types (key path named).
    """
    from pathlib import Path

    from hoctl.errors import HoctlError

    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib

    path = Path(path)
    if not path.is_file():
        raise HoctlError(f"scenario file '{path}' does not exist.")
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise HoctlError(f"cannot read scenario file '{path}': {exc}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise HoctlError(f"{path}: invalid TOML: {exc}") from exc
    return scenario_from_dict(data, source=str(path))
