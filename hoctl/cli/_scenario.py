"""The scenario options shared by ``hoctl simulate`` and ``hoctl compare``: a scenario file or
the built-in scenario of a robot, its horizon, steps, knowledge, disturbance, initial error, the
reference (``--reference`` and its keys) and rotor inertias."""

from __future__ import annotations

import argparse
import json

from hoctl.cli._common import count, finite, parse_number
from hoctl.errors import InvalidParameterError

__all__ = [
    "add_armature_option",
    "add_plant_options",
    "add_scenario_options",
    "armature_values",
    "plant_flags",
    "scenario_from_args",
    "with_plant",
]


def add_scenario_options(p: argparse.ArgumentParser) -> None:
    """Add the scenario options to a subcommand."""
    p.add_argument("--scenario", metavar="FILE", help="TOML scenario file (default: the paper's)")
    p.add_argument(
        "--robot", default=None, help="robot name or URDF path (default: three_joint_arm)"
    )
    p.add_argument("--joints", nargs="+", metavar="JOINT", help="joints to control (others locked)")
    p.add_argument(
        "--fixed-base",
        action="store_true",
        help="weld a floating base to the world (so100, so101, ...)",
    )
    p.add_argument(
        "--T", type=finite(0.0, open_min=True), default=None, help="duration [s] (default 10)"
    )
    p.add_argument(
        "--dt",
        type=finite(0.0, 0.1, open_min=True),
        default=None,
        help="plant step [s] (default 0.001)",
    )
    p.add_argument(
        "--control-dt",
        type=finite(0.0, 1.0, open_min=True),
        default=None,
        help="controller period [s] (default: dt)",
    )
    p.add_argument(
        "--integrator",
        default=None,
        help="rk4 (default), euler, imex-ars222 or time-stepping (with friction rk4 steps as "
        "imex-ars222, euler as time-stepping)",
    )
    p.add_argument(
        "--uncertainty",
        default=None,
        help="what the controller knows: paper (M known, f unknown; default), exact, nominal",
    )
    p.add_argument(
        "--disturbance",
        default=None,
        help="paper (0.5 sin t N·m; the paper's arm's default), effort (1 %% of each joint's "
        "effort limit × sin t; other robots' default) or none",
    )
    p.add_argument(
        "--initial-error",
        type=finite(-10.0, 10.0),
        default=None,
        help="q(0) - q_d(0) [rad or m] on every joint (default: 0.09 on the paper's arm, 0.9 × "
        "each joint's reference amplitude on other robots)",
    )
    p.add_argument(
        "--reference",
        default=None,
        metavar="TYPE",
        help="the reference: sinusoid, quintic, via_points, or the tool's circle or line (by "
        "inverse kinematics; docs/trajectories.md)",
    )
    p.add_argument(
        "--reference-param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a key of the reference as in a scenario file's [reference] table (JSON value), "
        "e.g. --reference circle --reference-param radius=0.05 --reference-param plane='\"xz\"'",
    )
    p.add_argument(
        "--amplitude",
        type=finite(),
        default=None,
        help="sinusoid: amplitude [rad or m] (default 0.1)",
    )
    p.add_argument(
        "--omega", type=finite(), default=None, help="sinusoid: angular frequency [rad/s]"
    )
    p.add_argument(
        "--offset",
        default=None,
        help="the reference's offset posture: home, zero or n comma-separated values [rad or m]",
    )
    p.add_argument(
        "--goal",
        default=None,
        help="quintic: goal, relative to the offset: one value or n comma-separated [rad or m]",
    )
    p.add_argument(
        "--duration",
        type=finite(0.0, open_min=True),
        default=None,
        help="quintic and line: motion time [s]",
    )
    add_armature_option(p)
    p.add_argument(
        "--encoder",
        type=count(1),
        default=None,
        metavar="COUNTS",
        help="sensor: encoders of COUNTS per revolution (position quantisation 2 pi / COUNTS)",
    )
    p.add_argument(
        "--sensor-delay",
        type=count(0),
        default=None,
        metavar="K",
        help="sensor: measurement delay [control periods]",
    )
    p.add_argument(
        "--velocity",
        choices=("true", "difference"),
        default=None,
        help="sensor: the measured velocity: true, or filtered differences of the positions",
    )
    p.add_argument(
        "--actuator-delay",
        type=count(0),
        default=None,
        metavar="K",
        help="actuator: delay [control periods]",
    )
    p.add_argument(
        "--actuator-lag",
        type=finite(0.0),
        default=None,
        metavar="S",
        help="actuator: first-order time constant [s]",
    )
    p.add_argument(
        "--payload-change", default=None, metavar="T:MASS",
        help="the plant's tool picks up MASS [kg] at T [s] (the controller keeps its model)",
    )  # fmt: skip
    p.add_argument(
        "--no-friction", action="store_true",
        help="a frictionless plant (default: the joint damping and friction the URDF states)",
    )  # fmt: skip
    p.add_argument(
        "--friction-model", choices=("smooth", "stick-slip"), default=None,
        help="the Coulomb friction law (default smooth: f_c tanh(v / v_s))",
    )  # fmt: skip
    p.add_argument(
        "--damping", action="append", default=[], metavar="[JOINT=]VALUE",
        help="viscous damping [N m s/rad] of JOINT, or of every joint, over the URDF's",
    )  # fmt: skip
    p.add_argument(
        "--coulomb", action="append", default=[], metavar="[JOINT=]VALUE",
        help="Coulomb friction [N m] of JOINT, or of every joint, over the URDF's",
    )  # fmt: skip
    p.add_argument(
        "--friction-compensation", choices=("auto", "on", "off"), default=None,
        help="whether the controllers compensate the plant's joint friction, in every "
        "--uncertainty mode (default auto: on, unless the plant's Coulomb friction is a "
        "constraint, MuJoCo's frictionloss or --friction-model stick-slip; off: they are "
        "blind to it)",
    )  # fmt: skip
    add_plant_options(p)


def add_plant_options(p: argparse.ArgumentParser) -> None:
    """``--plant`` and the MuJoCo plant's options."""
    g = p.add_argument_group("plant (docs/mujoco.md)")
    g.add_argument(
        "--plant", default=None, metavar="PLANT",
        help="the plant the runs step: pinocchio (default: hoctl's plant of the URDF), mujoco "
        "(MuJoCo's model of the same URDF) or mujoco:FILE.xml (an MJCF model of the arm)",
    )  # fmt: skip
    g.add_argument(
        "--joint-map", default=None, metavar="ROBOT=MUJOCO,...",
        help="MuJoCo plant: which MuJoCo joint is each robot joint (default: by name, else by "
        "order when the chains match)",
    )  # fmt: skip
    g.add_argument(
        "--joint-offset", default=None, metavar="auto|none|JOINT=OFFSET,...",
        help="MuJoCo plant: q_mujoco - q per joint [rad or m] (default auto: detected from the "
        "two models' zero postures)",
    )  # fmt: skip
    g.add_argument(
        "--contacts", action="store_true",
        help="MuJoCo plant: compute contacts (self-collision; default off)",
    )  # fmt: skip
    g.add_argument(
        "--mujoco-integrator", default=None,
        choices=("rk4", "implicitfast", "implicit", "euler"),
        help="MuJoCo plant: MuJoCo's integrator (default rk4)",
    )  # fmt: skip
    g.add_argument(
        "--mujoco-timestep", type=finite(0.0, 0.1, open_min=True), default=None, metavar="S",
        help="MuJoCo plant: MuJoCo's step [s] (default: --dt; must divide it)",
    )  # fmt: skip


def plant_flags(args: argparse.Namespace) -> str:
    """The ``--plant`` and MuJoCo options ``args`` were given, as command-line text (for the
    command a result suggests next: ``" --plant mujoco --contacts"``, or ``""``)."""
    import shlex

    out = []
    for flag, attr in (("--plant", "plant"), ("--joint-map", "joint_map"),
                       ("--joint-offset", "joint_offset"),
                       ("--mujoco-integrator", "mujoco_integrator"),
                       ("--mujoco-timestep", "mujoco_timestep")):  # fmt: skip
        value = getattr(args, attr, None)
        if value is not None:
            out.append(f"{flag} {shlex.quote(str(value))}")
    if getattr(args, "contacts", False):
        out.append("--contacts")
    return "".join(" " + x for x in out)


def with_plant(scenario, args: argparse.Namespace):
    """``--plant`` and the MuJoCo options on top of the scenario's plant."""
    from dataclasses import replace

    from hoctl.scenario import PlantChoice

    text = getattr(args, "plant", None)
    options = {}
    jmap = getattr(args, "joint_map", None)
    if jmap is not None:
        from hoctl.sim.mujoco.mapping import parse_joint_map

        options["joint_map"] = tuple(parse_joint_map(jmap).items())
    offset = getattr(args, "joint_offset", None)
    if offset is not None:
        offset = offset.strip()
        if offset not in ("auto", "none"):
            from hoctl.sim.mujoco.mapping import parse_joint_offset

            robot = scenario.load_robot()
            values = parse_joint_offset(offset, robot)
            offset = tuple(
                (j, float(v)) for j, v in zip(robot.joint_names, values, strict=True) if v
            )
        options["joint_offset"] = offset
    if getattr(args, "contacts", False):
        options["contacts"] = True
    if getattr(args, "mujoco_integrator", None) is not None:
        options["integrator"] = args.mujoco_integrator
    if getattr(args, "mujoco_timestep", None) is not None:
        options["timestep"] = args.mujoco_timestep
    if text is None and not options:
        return scenario
    current = scenario.plant
    if text is not None:  # the kind and the file; the scenario file's other MuJoCo options stay
        fresh = PlantChoice.parse(text)
        keep = ("joint_map", "joint_offset", "contacts", "integrator", "timestep")
        current = replace(fresh, **{k: getattr(current, k) for k in keep}) if (
            fresh.kind == "mujoco"
        ) else fresh  # fmt: skip
    if options and current.kind != "mujoco":
        raise InvalidParameterError(
            "--joint-map, --joint-offset, --contacts, --mujoco-integrator and --mujoco-timestep "
            "are options of the MuJoCo plant: give --plant mujoco (or mujoco:FILE.xml) too."
        )
    return scenario.replace(plant=replace(current, **options))


def add_armature_option(p: argparse.ArgumentParser) -> None:
    """``--armature [JOINT=]VALUE`` (repeatable): rotor inertias of the plant [kg·m²]."""
    p.add_argument(
        "--armature",
        action="append",
        default=[],
        metavar="[JOINT=]VALUE",
        help="rotor inertia [kg m^2] of JOINT, or of every joint (repeatable)",
    )


def armature_values(items: list[str]):
    """``--armature`` values: ``{joint: value}``, or one value for every joint (``None``: none
    given)."""
    return joint_values(items, "--armature", "kg m^2", "a rotor inertia")


def joint_values(items: list[str], flag: str, unit: str, what: str):
    """A repeatable ``[JOINT=]VALUE`` flag's values: ``{joint: value}``, or one value for every
    joint (``None``: none given); each a number >= 0."""
    if not items:
        return None
    out: dict = {}
    every = None
    for item in items:
        joint, sep, text = item.rpartition("=")
        try:
            value = parse_number(text)
        except ValueError:
            raise InvalidParameterError(
                f"{flag} needs JOINT=VALUE or VALUE [{unit}], got {item!r}."
            ) from None
        if not value >= 0 or value == float("inf"):
            raise InvalidParameterError(f"{flag} {item!r}: {what} is a number >= 0.")
        if sep:
            out[joint] = value
        else:
            every = value
    if every is not None and out:
        raise InvalidParameterError(f"{flag}: give either one VALUE or JOINT=VALUE pairs.")
    return every if every is not None else out


def _numbers_or_word(text: str | None, flag: str):
    if text is None:
        return None
    if text.strip() in ("home", "zero"):
        return text.strip()
    try:
        values = [parse_number(x) for x in text.split(",")]
    except ValueError:
        raise InvalidParameterError(
            f"{flag} needs a number or comma-separated numbers (finite), got {text!r}."
        ) from None
    return values[0] if len(values) == 1 else values


def add_save_scenario_option(p: argparse.ArgumentParser) -> None:
    """``--save-scenario FILE``: write the scenario the command runs as a scenario file."""
    p.add_argument(
        "--save-scenario",
        metavar="FILE",
        help="also write the scenario this command runs (its flags and parameters included) as "
        "a scenario file; --scenario FILE runs it again with the same numbers",
    )


def save_ran(scenario, args: argparse.Namespace, params: dict | None = None):
    """Write ``scenario`` — with the command line's controller ``params`` (``{name: {...}}``)
    over its own — to ``args.save_scenario``; the path."""
    import shlex
    import sys

    from hoctl.scenario.save import save_scenario

    merged = {k: dict(v) for k, v in scenario.controller_params.items()}
    for name, given in (params or {}).items():
        if given:
            merged[name] = {**merged.get(name, {}), **given}
    command = "hoctl " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else ""
    comment = "The scenario of" + (f": {command}" if command else " a hoctl command")
    return save_scenario(scenario.replace(controller_params=merged), args.save_scenario,
                         comment=comment)  # fmt: skip


def scenario_from_args(args: argparse.Namespace):
    """The scenario of ``--scenario FILE``; else the paper's on the paper's arm and the
    robot-aware one (:meth:`hoctl.Scenario.for_robot`) on any other robot; with the explicit
    flags applied."""
    from hoctl.paper import paper_scenario
    from hoctl.scenario import Scenario, load_scenario

    changes = {}
    for name in (
        "robot",
        "T",
        "dt",
        "control_dt",
        "integrator",
        "uncertainty",
        "disturbance",
        "initial_error",
    ):
        value = getattr(args, name, None)
        if value is not None:
            changes[name] = value
    if getattr(args, "joints", None):
        changes["joints"] = tuple(args.joints)
    if getattr(args, "fixed_base", False):
        changes["fixed_base"] = True
    armature = armature_values(getattr(args, "armature", []))
    if armature is not None:  # before the robot-aware defaults load the robot: its checks need it
        changes["armature"] = armature
    if changes.get("disturbance") not in (None, "paper", "effort", "none"):
        raise InvalidParameterError(
            f"--disturbance must be 'paper', 'effort' or 'none', got {changes['disturbance']!r}."
        )
    if getattr(args, "scenario", None):
        trust = bool(getattr(args, "trust_imports", False))
        scenario = load_scenario(args.scenario, trust_imports=trust).replace(**changes)
    else:
        robot = changes.pop("robot", "three_joint_arm")
        if robot == "three_joint_arm":
            scenario = paper_scenario(**changes)
        else:
            scenario = Scenario.for_robot(robot, **changes)
    kind, pairs = getattr(args, "reference", None), getattr(args, "reference_param", [])
    keys = _reference_flags(args)
    if kind is None and (pairs or keys):
        given = "--reference-param" if pairs else "--" + next(iter(keys)).replace("_", "-")
        raise InvalidParameterError(f"{given} needs --reference TYPE (sinusoid, quintic, ...).")
    if kind is not None:
        from hoctl.scenario.toml import reference_from_dict

        kind = kind.replace("-", "_")  # via-points as via_points
        if kind == "quintic" and "duration" in keys:  # the motion's time: t_end = t_start + it
            keys["t_end"] = float(keys.pop("duration"))
        table = {"type": kind, **keys, **_pairs(pairs, "--reference-param")}
        section = reference_from_dict(table, scenario.T, source="--reference")
        scenario = scenario.replace(reference=section)
    armature = armature_values(getattr(args, "armature", []))
    if armature is not None:
        scenario = scenario.replace(armature=armature)
    return with_plant(_with_effects(scenario, args), args)


def _with_effects(scenario, args: argparse.Namespace):
    """The sensor and actuator flags on top of the scenario's own."""
    from dataclasses import replace

    from hoctl.sim import Actuator, Sensor

    counts, delay = getattr(args, "encoder", None), getattr(args, "sensor_delay", None)
    velocity = getattr(args, "velocity", None)
    if (counts, delay, velocity) != (None, None, None):
        sensor = scenario.sensor or Sensor()
        if counts is not None:
            sensor = replace(sensor, quantization=Sensor.encoder(counts).quantization)
        if delay is not None:
            sensor = replace(sensor, delay=delay)
        if velocity is not None:
            sensor = replace(sensor, velocity=velocity)
        scenario = scenario.replace(sensor=sensor)
    spec = getattr(args, "payload_change", None)
    if spec is not None:
        from hoctl.sim import PayloadChange

        when, _, mass = str(spec).partition(":")
        try:
            change = PayloadChange(t=parse_number(when), mass=parse_number(mass))
        except ValueError:
            raise InvalidParameterError(
                f"--payload-change needs T:MASS ([s]:[kg], e.g. 1.5:0.5), got {spec!r}."
            ) from None
        scenario = scenario.replace(payload_change=change)
    scenario = _with_friction(scenario, args)
    a_delay, lag = getattr(args, "actuator_delay", None), getattr(args, "actuator_lag", None)
    if (a_delay, lag) != (None, None):
        actuator = scenario.actuator or Actuator()
        if a_delay is not None:
            actuator = replace(actuator, delay=a_delay)
        if lag is not None:
            actuator = replace(actuator, lag=lag)
        scenario = scenario.replace(actuator=actuator)
    return scenario


def _with_friction(scenario, args: argparse.Namespace):
    """``--no-friction``, ``--friction-model``, ``--damping`` and ``--coulomb`` on top of the
    scenario's friction."""
    from dataclasses import replace

    from hoctl.sim import Friction

    compensation = getattr(args, "friction_compensation", None)
    if compensation is not None:
        scenario = scenario.replace(friction_compensation=compensation)
    model = getattr(args, "friction_model", None)
    damping = joint_values(getattr(args, "damping", []), "--damping", "N m s/rad", "a damping")
    coulomb = joint_values(getattr(args, "coulomb", []), "--coulomb", "N m", "a friction")
    changed = (model, damping, coulomb) != (None, None, None)
    if getattr(args, "no_friction", False):
        if changed:
            raise InvalidParameterError(
                "--no-friction and --friction-model/--damping/--coulomb: give one or the other."
            )
        return scenario.replace(friction="none")
    if not changed:
        return scenario
    current = scenario.friction
    if not isinstance(current, Friction):
        current = Friction() if current in ("urdf", "none") else Friction(model=current)
    kw = {"model": model, "damping": damping, "coulomb": coulomb}
    return scenario.replace(
        friction=replace(current, **{k: v for k, v in kw.items() if v is not None})
    )


def _reference_flags(args: argparse.Namespace) -> dict:
    """The reference keys given as their own flags (``--amplitude``, ``--goal``, ...)."""
    keys = {}
    for flag in ("amplitude", "omega", "duration"):
        value = getattr(args, flag, None)
        if value is not None:
            keys[flag] = float(value)
    for flag in ("offset", "goal"):
        value = _numbers_or_word(getattr(args, flag, None), f"--{flag}")
        if value is not None:
            keys[flag] = value
    return keys


def _pairs(pairs: list[str], flag: str) -> dict:
    """``KEY=VALUE`` pairs, each value JSON (a bare word: a string)."""
    out: dict = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key:
            raise InvalidParameterError(f"{flag} needs KEY=VALUE, got {pair!r}.")
        try:
            out[key] = json.loads(text)
        except json.JSONDecodeError:
            out[key] = text
        except ValueError:  # an integer of more digits than Python converts
            raise InvalidParameterError(f"{flag} {key}: the number is too long.") from None
        check_numbers(out[key], f"{flag} {key}")
    return out


def check_numbers(value, where: str) -> None:
    """Refuse an integer no float can hold (JSON's integers are exact: 400 digits parse, and
    fail later where the parameter becomes a float)."""
    if isinstance(value, bool):
        return
    if isinstance(value, int):
        if abs(value) > 2**1023:
            raise InvalidParameterError(
                f"{where}: an integer of {len(str(abs(value)))} digits is not a parameter value."
            )
    elif isinstance(value, list):
        for v in value:
            check_numbers(v, where)
    elif isinstance(value, dict):
        for k, v in value.items():
            check_numbers(v, f"{where}.{k}")
