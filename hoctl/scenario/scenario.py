"""Scenarios: a robot, a reference, a disturbance, an uncertainty mode and a horizon, run for any
controller.

The reference of a scenario is one typed section (:class:`SinusoidSection`,
:class:`QuinticSection`, :class:`ViaPointsSection`), given relative to an offset posture
(``"home"``: the robot's SRDF reference posture if it has one, else zero). The defaults are hoctl's
reference configuration, the paper's setting on its arm; :func:`hoctl.paper.paper_scenario` adds
what is specific to the paper (its controllers and the SMC gain sized for its arm).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError
from hoctl.scenario.plant import PlantChoice
from hoctl.scenario.references import (
    REFERENCE_SECTIONS,
    QuinticSection,
    ReferenceSection,
    SinusoidSection,
    ViaPointsSection,
    _home_posture,
)

__all__ = [
    "DEFAULT_CONTROLLERS",
    "REFERENCE_SECTIONS",
    "QuinticSection",
    "ReferenceSection",
    "Scenario",
    "SinusoidSection",
    "ViaPointsSection",
]

#: Controllers a scenario compares unless it names its own.
DEFAULT_CONTROLLERS = ("smc", "hosmc-nna", "hosmc-nn-pso", "hosmc-nn-ipso")
#: Values of :attr:`Scenario.friction_compensation`.
FRICTION_COMPENSATION = ("auto", "on", "off")


# ---------------------------------------------------------------- the scenario
@dataclass(frozen=True)
class Scenario:
    """A closed-loop test case.

    Attributes:
        robot: Robot name or URDF path.
        joints: Joints to control (others locked), or ``None`` for all.
        reference: The reference section (default ``q_d = home + 0.1 sin t``).
        initial_error: ``q(0) = q_d(0) + initial_error`` [rad or m]: one value for every joint
            or ``(n,)``; ``q̇(0) = 0``.
        disturbance: ``"paper"`` (0.5 sin t [N·m] on every joint), ``"effort"`` (per joint
            ``min(disturbance_scale τ̄_j, 0.5 M_jj) sin t``, :mod:`hoctl.scenario.defaults`) or
            ``"none"``.
        disturbance_scale: Fraction of the effort limits of the ``"effort"`` disturbance.
        fixed_base: Weld a floating base to the world (``load_robot(fixed_base=True)``).
        design: Design each controller's gains from the model for this scenario
            (:mod:`hoctl.controllers.design`) unless given in ``controller_params`` or by the
            caller; the robot-aware scenario does, the paper's keeps the paper's values.
        uncertainty: ``"paper"``, ``"exact"`` or ``"nominal"`` (see
            :mod:`hoctl.controllers.knowledge`).
        T: Duration [s].
        dt: Plant step [s].
        control_dt: Controller period [s] (default ``dt``).
        integrator: ``"rk4"`` or ``"euler"``.
        controller_params: Per-controller parameter overrides of this scenario.
        controllers: Controllers compared on this scenario (``hoctl compare``).
        late_start: Start of the late window of the metrics [s].
        name: A label.
        imports: Modules or ``.py`` files (absolute paths) of one's own controllers, imported
            when the scenario is built — also in a tuner's worker processes, which rebuild it.
        armature: Rotor inertias of the plant [kg·m²]: one value, ``(n,)`` or ``{joint:
            value}`` (:meth:`~hoctl.Robot.with_armature`); ``None``: the URDF's.
        sensor, actuator: A :class:`~hoctl.sim.Sensor` and an :class:`~hoctl.sim.Actuator` of
            every run (``None``: the true state, the torque as commanded).
        payload_change: A :class:`~hoctl.sim.PayloadChange` of every run (``None``: none).
        friction: The plant's joint friction (``simulate(friction=...)``): ``"urdf"`` (default:
            what the URDF states, smooth law), ``"smooth"``, ``"stick-slip"``, a
            :class:`~hoctl.sim.Friction`, or ``"none"`` (the paper's frictionless arm). The
            designed gains account for it (its viscous torque on the tube, its Coulomb friction
            in the disturbance bound).
        friction_compensation: Whether the controllers compensate the plant's joint friction
            (:mod:`hoctl.controllers.knowledge`): ``"on"`` (in every uncertainty mode: the URDF
            states the friction as it states M(q)), ``"off"`` (the controllers are blind to it)
            or ``"auto"`` (default): on, unless the plant's Coulomb friction is a constraint —
            MuJoCo's ``frictionloss``, hoctl's ``"stick-slip"`` law — against which the
            compensation's smooth law is a negative damping at rest
            (:meth:`compensates_friction`). A compensating controller knows the friction the
            plant has (``friction``).
        plant: The plant the runs step (:class:`~hoctl.scenario.plant.PlantChoice`): hoctl's
            Pinocchio plant of the robot (default), or MuJoCo's model of its URDF or of an MJCF
            file. The controllers are designed on the robot either way.
        check_limits: Refuse, before a run, a reference that leaves the URDF's position limits
            (``simulate(check_limits=...)``); ``False`` runs it (the run is still flagged when
            the arm leaves them).
    """

    robot: str = "three_joint_arm"
    joints: tuple[str, ...] | None = None
    reference: ReferenceSection = field(default_factory=SinusoidSection)
    initial_error: Any = 0.09
    disturbance: str = "paper"
    disturbance_scale: float = 0.01
    fixed_base: bool = False
    design: bool = False
    uncertainty: str = "paper"
    T: float = 10.0
    dt: float = 1e-3
    control_dt: float | None = None
    integrator: str = "rk4"
    controller_params: dict[str, dict[str, Any]] = field(default_factory=dict)
    controllers: tuple[str, ...] = DEFAULT_CONTROLLERS
    late_start: float = 2.0
    name: str = "scenario"
    imports: tuple[str, ...] = ()
    armature: Any = None
    sensor: Any = None
    actuator: Any = None
    payload_change: Any = None
    friction: Any = "urdf"
    friction_compensation: str = "auto"
    plant: PlantChoice = field(default_factory=PlantChoice)
    check_limits: bool = True

    def __post_init__(self) -> None:
        self._import_controllers()
        if not isinstance(self.reference, ReferenceSection):
            raise InvalidParameterError(
                "reference must be a ReferenceSection (SinusoidSection, QuinticSection, "
                "ViaPointsSection, CircleSection or LineSection), got "
                f"{type(self.reference).__name__}."
            )
        if self.disturbance not in ("paper", "effort", "none"):
            raise InvalidParameterError(
                f"disturbance must be 'paper', 'effort' or 'none', got {self.disturbance!r}."
            )
        from hoctl.sim.friction import Friction

        f = self.friction
        if not (isinstance(f, Friction) or f in ("urdf", "none", "smooth", "stick-slip")):
            raise InvalidParameterError(
                "friction must be 'urdf', 'none', 'smooth', 'stick-slip' or a hoctl.sim.Friction, "
                f"got {f!r}."
            )
        if self.friction_compensation not in FRICTION_COMPENSATION:
            raise InvalidParameterError(
                f"friction_compensation must be one of {', '.join(FRICTION_COMPENSATION)}, got "
                f"{self.friction_compensation!r}."
            )
        if not isinstance(self.plant, PlantChoice):
            raise InvalidParameterError(
                f"plant must be a hoctl.scenario.PlantChoice, got {type(self.plant).__name__}."
            )
        if self.plant.kind != "pinocchio" and self.payload_change is not None:
            raise InvalidParameterError(
                "a payload change is made by hoctl's Pinocchio plant only; the MuJoCo plant "
                "cannot pick one up (add the payload to the MJCF, or run on --plant pinocchio)."
            )

    @classmethod
    def for_robot(cls, robot, *, omega: float = 1.0, **changes) -> Scenario:
        """A scenario sized to ``robot`` (a name, a URDF path or a :class:`~hoctl.Robot`): a
        sinusoid about a centre inside every joint's range, per-joint amplitudes and initial
        errors, and a disturbance of 1 % of each joint's effort limit
        (:mod:`hoctl.scenario.defaults` states the rules).

        Args:
            robot: The robot; a name or path is loaded (with ``joints``/``fixed_base`` from
                ``changes``).
            omega: Reference angular frequency [rad/s].
            **changes: Other :class:`Scenario` fields (``uncertainty=``, ``T=`` ...).
        """
        from hoctl.robot import Robot
        from hoctl.scenario.defaults import DISTURBANCE_FRACTION, EFFORT_MARGIN, joint_defaults

        if isinstance(robot, Robot):
            loaded, name = robot, changes.pop("robot", None) or _source_of(robot)
            changes.setdefault("joints", tuple(robot.joint_names))
        else:
            name = str(robot)
            probe = cls(
                robot=name,
                joints=changes.get("joints"),
                fixed_base=changes.get("fixed_base", False),
                armature=changes.get("armature"),
            )
            loaded = probe.load_robot()
        home = _home_posture(loaded) if loaded.description.q_reference else None
        d = joint_defaults(loaded, omega=omega, home=home)
        if d.infeasible:
            import warnings

            from hoctl.errors import HoctlWarning

            limits = loaded.effort_limits
            worst = ", ".join(
                f"{j} {d.needed[loaded.joint_names.index(j)]:.3g} of "
                f"{limits[loaded.joint_names.index(j)]:.3g} N·m"
                for j in d.infeasible
            )
            warnings.warn(
                HoctlWarning(
                    f"{loaded.name}: no reference posture keeps the torque the reference needs "
                    f"within {EFFORT_MARGIN:.0%} of the effort limits ({worst}, at a quarter of "
                    "the amplitude): the joints will saturate; give a lighter payload, a higher "
                    "--effort limit, or a reference of your own (a scenario file's [reference])."
                ),
                stacklevel=2,
            )
        base = cls(
            robot=name,
            reference=SinusoidSection(offset=d.center, amplitude=d.amplitude, omega=omega),
            initial_error=d.initial_error,
            disturbance="effort",
            disturbance_scale=DISTURBANCE_FRACTION,
            controllers=("pd", "computed-torque", "smc", "hosmc", "hosmc-nna"),
            name=f"{loaded.name} (robot-aware)",
            design=True,
        )
        return base.replace(**changes)

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed."""
        return replace(self, **changes)

    def load_robot(self, n_threads: int | None = None):
        """The plant of the scenario (``n_threads``: threads of its batched dynamics)."""
        from hoctl.robot import load_robot

        # the armature applies before the model's checks (a joint without inertia about its axis
        # is refused, and rotor inertia is the fix the refusal names)
        return load_robot(
            self.robot,
            joints=list(self.joints) if self.joints else None,
            n_threads=n_threads,
            fixed_base=self.fixed_base,
            armature=self.armature,
        )

    def home(self, robot) -> np.ndarray:
        """The reference offset ``(n,)`` [rad] for ``robot``."""
        return self.reference.home(robot)

    def build_reference(self, robot):
        """The scenario's :class:`~hoctl.trajectories.Reference` for ``robot``."""
        return self.reference.build(robot, self.T)

    def initial_state(self, robot, reference) -> tuple[np.ndarray, np.ndarray]:
        """``(q0, dq0)`` [rad or m, rad/s or m/s]."""
        q_d0 = reference(0.0)[0]
        err = np.asarray(self.initial_error, dtype=float)
        if err.shape not in ((), (robot.nv,)):
            raise InvalidParameterError(
                f"initial_error must be a number or {robot.nv} values, got {err.size}."
            )
        err = np.broadcast_to(err, (robot.nv,))
        # a joint the error would start outside its limits (a reference at a stop) starts on
        # the other side of the reference instead
        lo, hi = np.asarray(robot.position_limits, dtype=float)
        q0 = q_d0 + err
        flip = ((q0 < lo) | (q0 > hi)) & (q_d0 - err >= lo) & (q_d0 - err <= hi)
        return np.where(flip, q_d0 - err, q0), np.zeros(robot.nv)

    def _import_controllers(self) -> None:
        """Import the scenario's own controllers (before any controller name is used)."""
        if self.imports:
            from hoctl.controllers.plugins import import_controllers

            for spec in self.imports:
                import_controllers(spec)

    def __setstate__(self, state) -> None:  # unpickled in a worker process: import them there
        self.__dict__.update(state)
        self._import_controllers()

    def disturbance_for(self, robot):
        """The scenario's disturbance for ``robot`` (``None`` for none)."""
        if self.disturbance == "none":
            return None
        if self.disturbance == "effort":
            from hoctl.scenario.defaults import disturbance
            from hoctl.sim import SinusoidDisturbance

            center = self.build_reference(robot)(0.0)[0]
            return SinusoidDisturbance(disturbance(robot, center, self.disturbance_scale), 1.0)
        return self.disturbance

    def late_window(self, T: float | None = None) -> float:
        """Start of the late window of the metrics for a run of ``T`` [s] (default the
        scenario's): :attr:`late_start`, at most half the run."""
        from hoctl.metrics import late_start_for

        return late_start_for(self.T if T is None else T, self.late_start)

    def controller(self, name: str, robot, **params):
        """Controller ``name``: its designed gains (when :attr:`design` is on), overridden by
        this scenario's ``controller_params``, then by ``params``. A designed controller carries
        its :class:`~hoctl.controllers.design.Design` as ``controller.design``."""
        from hoctl.controllers import make_controller
        from hoctl.controllers.design import DESIGNED

        merged = {**self.controller_params.get(name, {}), **params}
        merged.setdefault("uncertainty", self.uncertainty)
        from hoctl.controllers import Knowledge

        if not isinstance(merged["uncertainty"], Knowledge):  # a mode name
            merged.setdefault("known_friction", self.known_friction(robot, merged["uncertainty"]))
        designed = None
        if self.design and name in DESIGNED:
            designed = self.design_controller(
                name, robot, merged["uncertainty"], merged.get("known_friction", "auto")
            )
            merged = {**designed.params, **merged}
        ctrl = make_controller(name, robot, **merged)
        ctrl.design = designed
        return ctrl

    def coulomb_constraint(self, robot) -> bool:
        """Whether the plant's Coulomb friction on ``robot`` is a constraint (it holds a joint
        at rest with whatever torque up to ``f_c`` it takes, with no slope ``f_c / v_s``):
        MuJoCo's ``frictionloss`` (a MuJoCo plant) or hoctl's ``"stick-slip"`` law — and the
        friction has a Coulomb part."""
        fr = self.plant_friction(robot)
        if fr is None or not np.any(fr.coulomb > 0):
            return False
        return self.plant.kind == "mujoco" or fr.model != "smooth"

    def compensates_friction(self, robot) -> bool:
        """Whether this scenario's controllers compensate the plant's friction on ``robot``:
        :attr:`friction_compensation` ``"on"``/``"off"``, or, for ``"auto"``, unless
        :meth:`coulomb_constraint`. The compensation ``b v + f_c tanh(v / v_s)`` cancels the
        smooth law exactly, its slope ``f_c / v_s`` at rest included; a constraint has no
        such slope, so against it that slope is a negative damping, which on a light joint
        outgrows the control period (docs/controllers.md, "Joint friction")."""
        if self.friction_compensation != "auto":
            return self.friction_compensation == "on"
        return not self.coulomb_constraint(robot)

    def compensation_line(self, robot) -> str:
        """What the controllers compensate on ``robot``, in one line (the CLI prints it)."""
        fr = self.plant_friction(robot)
        if fr is None:
            return "nothing (a frictionless plant)"
        if self.compensates_friction(robot):
            how = "" if self.friction_compensation == "on" else " (auto)"
            return f"the plant's friction, smooth law v_s = {fr.velocity_scale:g}{how}"
        if self.friction_compensation == "off":
            return "none (--friction-compensation off)"
        law = "MuJoCo's frictionloss" if self.plant.kind == "mujoco" else "the stick-slip law"
        return (
            f"none (auto: {law} is a constraint, against which the smooth compensation's slope "
            "at rest is a negative damping; --friction-compensation on forces it)"
        )

    def known_friction(self, robot, uncertainty=None):
        """The joint friction a controller of this scenario compensates on ``robot``: the
        plant's (:meth:`plant_friction`; ``"urdf"`` when that is the URDF's) when it
        :meth:`compensates_friction`, else ``"none"``. ``uncertainty`` is accepted for
        symmetry with :meth:`design_problem`: every mode knows it."""
        if not self.compensates_friction(robot):
            return "none"
        if isinstance(self.friction, str) and self.friction == "urdf":
            return "urdf"  # the URDF's friction, the plant's too
        fr = self.plant_friction(robot)
        return "none" if fr is None else fr

    def design_problem(self, robot, uncertainty=None, known_friction="auto"):
        """The :class:`~hoctl.controllers.design.DesignProblem` of this scenario on ``robot``
        (``known_friction``: the controller's, default the scenario's)."""
        from hoctl.controllers import Knowledge, as_knowledge
        from hoctl.controllers.design import DesignProblem

        mode = self.uncertainty if uncertainty is None else uncertainty
        if (
            isinstance(known_friction, str)
            and known_friction == "auto"
            and not isinstance(mode, Knowledge)
        ):
            known_friction = self.known_friction(robot, mode)

        dist = self.disturbance_for(robot)
        if dist is None:
            bound = 0.0
        elif isinstance(dist, str):
            bound = 0.5  # the paper's 0.5 sin t N·m
        else:
            bound = np.abs(dist.amplitude)
        return DesignProblem(
            knowledge=as_knowledge(robot, mode, friction=known_friction),
            reference=self.build_reference(robot),
            T=self.T,
            initial_error=self.initial_error,
            disturbance=bound,
            friction=self.plant_friction(robot),
            control_dt=self.control_dt or self.dt,
            coulomb_constraint=self.coulomb_constraint(robot),
        )

    def plant_friction(self, robot):
        """The plant's friction on ``robot`` (a :class:`~hoctl.sim.friction.JointFriction`),
        or ``None`` for a frictionless plant."""
        from hoctl.sim.friction import as_friction

        return as_friction(self.friction, robot)

    def design_controller(self, name: str, robot, uncertainty=None, known_friction="auto"):
        """The designed gains of controller ``name`` for this scenario on ``robot``."""
        from hoctl.controllers.design import design

        return design(name, self.design_problem(robot, uncertainty, known_friction))

    def run(self, controller, robot=None, *, reference=None, **simulate_kwargs):
        """Simulate ``controller`` (a name or a :class:`~hoctl.controllers.Controller`) on
        ``robot`` (default: the scenario's); ``reference``: the scenario's reference already
        built (default: built for ``robot``).

        ``robot`` may be any :class:`~hoctl.sim.Plant`: the reference, the initial state, the
        disturbance and a named controller are then those of the scenario's robot, and the
        plant brings its own integrator and friction (a scenario's payload change, which only
        hoctl's Pinocchio plant can make, is refused).
        """
        from hoctl.sim import Plant, simulate

        plant = None
        if isinstance(robot, Plant):
            plant, robot = robot, self.load_robot()
            if self.payload_change is not None:
                raise InvalidParameterError(
                    "the scenario's payload change needs hoctl's Pinocchio plant; give the "
                    "payload to your Plant instead (or run the scenario on a Robot)."
                )
        robot = self.load_robot() if robot is None else robot
        if plant is None:
            plant = self.make_plant(robot)
        if isinstance(controller, str):
            controller = self.controller(controller, robot)
        ref = self.build_reference(robot) if reference is None else reference
        q0, dq0 = self.initial_state(robot, ref)
        meta = {"scenario": self.describe()}
        if getattr(ref, "frame", None) is not None:  # a Cartesian reference: its tool frame
            meta["tool_frame"] = ref.frame
        designed = getattr(controller, "design", None)
        if designed is not None:
            meta["design"] = designed.describe()
        kwargs = {
            "T": self.T,
            "dt": self.dt,
            "control_dt": self.control_dt,
            "check_limits": self.check_limits,
            "disturbance": self.disturbance_for(robot),
            "q0": q0,
            "dq0": dq0,
            "meta": meta,
        }
        if self.sensor is not None:
            kwargs["sensor"] = self.sensor
        if self.actuator is not None:
            kwargs["actuator"] = self.actuator
        if plant is None:  # the options of the Pinocchio plant made of the robot
            kwargs["integrator"] = self.integrator
            if self.payload_change is not None:
                kwargs["payload_change"] = self.payload_change
            kwargs["friction"] = self.friction
        kwargs.update(simulate_kwargs)
        return simulate(robot if plant is None else plant, controller, ref, **kwargs)

    def make_plant(self, robot):
        """The scenario's plant for ``robot``: ``None`` for hoctl's Pinocchio plant (the runs
        step the Robot itself), else the MuJoCo plant (:meth:`PlantChoice.build`)."""
        return self.plant.build(robot, self.friction)

    def describe(self) -> dict[str, Any]:
        """Plain-data description (for metadata and reports)."""
        return {
            "robot": self.robot,
            "joints": list(self.joints) if self.joints else None,
            "reference": self.reference.describe(),
            "initial_error": np.asarray(self.initial_error).tolist(),
            "disturbance": self.disturbance
            if self.disturbance != "effort"
            else f"min({self.disturbance_scale:g} × effort limit, 0.5 M_jj) × sin t",
            "uncertainty": self.uncertainty,
            "T": self.T,
            "dt": self.dt,
            "control_dt": self.control_dt or self.dt,
            "integrator": self.integrator,
            "friction": self.friction if isinstance(self.friction, str) else repr(self.friction),
            "friction_compensation": self.friction_compensation,
            "plant": self.plant.describe(),
            "reference_kind": self.reference.kind,
            "late_start": self.late_start,
            "name": self.name,
        }


def _source_of(robot) -> str:
    """The name or path a loaded robot can be loaded again by."""
    d = robot.description
    if d.origin in ("bundled", "example-robot-data") and d.name:
        return d.name
    return d.source or robot.name
