"""``hoctl robots`` and ``hoctl info ROBOT``."""

from __future__ import annotations

import argparse

from hoctl.cli._common import add_command, finite, format_table, print_json

__all__ = ["register"]


def register(sub) -> None:
    p = add_command(
        sub,
        "robots",
        "List the robots loadable by name (bundled and example-robot-data).",
        "hoctl robots --fixed-base",
    )
    p.add_argument("--fixed-base", action="store_true", help="only fixed-base robots (arms)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run_robots)

    p = add_command(
        sub,
        "info",
        "Show a robot's joints, limits, masses, armature and sizes.",
        "hoctl info panda --joints panda_joint1 panda_joint2 panda_joint3 panda_joint4 "
        "panda_joint5 panda_joint6 panda_joint7",
    )
    p.add_argument("robot", nargs="?", help="bundled or example-robot-data name, or a URDF path")
    p.add_argument(
        "--robot", dest="robot_flag", metavar="ROBOT", default=None,
        help="the same, as the other commands take it",
    )  # fmt: skip
    add_robot_options(p, robot=False)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run_info)


def add_robot_options(p: argparse.ArgumentParser, *, robot: bool = True) -> None:
    """``--robot``, ``--joints``, ``--gravity``, ``--fixed-base``, ``--armature`` (shared by
    subcommands; ``--package-dir`` and ``--no-meshes`` are every command's)."""
    if robot:
        p.add_argument(
            "--robot",
            default="three_joint_arm",
            help="bundled or example-robot-data name, or a URDF path (default: three_joint_arm)",
        )
    p.add_argument("--joints", nargs="+", metavar="JOINT", help="joints to control (others locked)")
    p.add_argument(
        "--gravity", type=finite(0.0, 1000.0), default=None, help="gravity magnitude [m/s^2]"
    )
    p.add_argument(
        "--fixed-base",
        action="store_true",
        help="weld a floating base to the world (so100, so101, ...) and control the other joints",
    )
    from hoctl.cli._scenario import add_armature_option

    add_armature_option(p)


def load_from_args(args: argparse.Namespace, source: str):
    from hoctl.cli._scenario import armature_values
    from hoctl.robot import load_robot

    return load_robot(  # the armature before the model's checks: it is what they ask for
        source,
        joints=args.joints,
        package_dirs=args.package_dir,
        gravity=args.gravity,
        fixed_base=args.fixed_base,
        armature=armature_values(getattr(args, "armature", [])),
    )


def gripper_note(robot) -> str | None:
    """A note naming the gripper joints locked by default, or ``None``."""
    locked = robot.description.gripper_locked
    if not locked:
        return None
    return (
        f"gripper joints locked at their reference posture: {', '.join(locked)} "
        "(name them in --joints to control them)"
    )


def run_robots(args: argparse.Namespace) -> int:
    from hoctl.robot import list_robots

    robots = list_robots(include_floating=not args.fixed_base)
    if args.json:
        print_json(
            {
                "robots": [
                    {
                        "name": r.name,
                        "origin": r.origin,
                        "floating_base": r.floating_base,
                        "description": r.description,
                    }
                    for r in robots
                ]
            }
        )
        return 0
    rows = [
        (
            r.name,
            r.origin,
            "floating (needs --joints)" if r.floating_base else "fixed",
            r.description,
        )
        for r in robots
    ]
    print(format_table(("name", "origin", "base", "description"), rows))
    return 0


def robot_summary(robot) -> dict:
    """Everything ``hoctl info`` shows, as plain data."""
    lo, hi = robot.position_limits
    return {
        "name": robot.name,
        "source": robot.description.source,
        "nq": robot.nq,
        "nv": robot.nv,
        "gravity": robot.gravity_vector,
        "total_mass": robot.total_mass,
        "locked_joints": list(robot.description.locked_joints),
        "gripper_locked": list(robot.description.gripper_locked),
        "joint_types": list(robot.joint_types),
        "tool_frame": robot.tool_frame,
        "frames": list(robot.frames),
        "joints": [
            {
                "name": name,
                "type": robot.joint_types[i],
                "continuous": name in robot.description.continuous,
                "lower": lo[i],
                "upper": hi[i],
                "velocity_limit": robot.velocity_limits[i],
                "effort_limit": robot.effort_limits[i],
                "armature": robot.armature[i],
                "damping": float(robot.model.damping[i]),
                "friction": float(robot.model.friction[i]),
                "body_mass": robot.body_masses[i],
            }
            for i, name in enumerate(robot.joint_names)
        ],
    }


def run_info(args: argparse.Namespace) -> int:
    from hoctl.errors import InvalidParameterError

    given = [r for r in (args.robot, args.robot_flag) if r is not None]
    if not given:
        raise InvalidParameterError("name the robot: hoctl info ROBOT (or --robot ROBOT).")
    if len(set(given)) > 1:
        raise InvalidParameterError(
            f"two robots given ({given[0]!r} and --robot {given[1]!r}); give one."
        )
    robot = load_from_args(args, given[0])
    info = robot_summary(robot)
    if args.json:
        print_json(info)
        return 0
    print(f"robot    {info['name']}")
    print(f"source   {info['source']}")
    print(f"nq = nv  {info['nq']}")
    g = info["gravity"]
    print(f"gravity  ({g[0]:g}, {g[1]:g}, {g[2]:g}) m/s^2")
    print(f"mass     {info['total_mass']:.6g} kg (moving bodies)")
    if info["locked_joints"]:
        print(f"locked   {', '.join(info['locked_joints'])}")
    note = gripper_note(robot)
    if note:
        print(f"note     {note}")
    print()
    rows = [
        (
            j["name"],
            j["type"],
            float(j["lower"]),
            float(j["upper"]),
            float(j["velocity_limit"]),
            float(j["effort_limit"]),
            float(j["armature"]),
            float(j["damping"]),
            float(j["friction"]),
            float(j["body_mass"]),
        )
        for j in info["joints"]
    ]
    prismatic = "prismatic" in robot.joint_types
    revolute = any(t != "prismatic" for t in robot.joint_types)

    def unit(rev: str, pri: str) -> str:  # the units the arm's joint types use
        return f"[{rev} | {pri}]" if revolute and prismatic else f"[{pri if prismatic else rev}]"

    headers = (
        "joint",
        "type",
        f"lower {unit('rad', 'm')}",
        f"upper {unit('rad', 'm')}",
        f"vel. limit {unit('rad/s', 'm/s')}",
        f"effort limit {unit('N·m', 'N')}",
        f"armature {unit('kg·m²', 'kg')}",
        f"damping {unit('N·m·s/rad', 'N·s/m')}",
        f"Coulomb {unit('N·m', 'N')}",
        "body mass [kg]",
    )
    print(format_table(headers, rows))
    if any(j["damping"] or j["friction"] for j in info["joints"]):
        print(
            "\nfriction the URDF's joint damping and Coulomb friction: the plant of every run "
            "applies them (--no-friction: a frictionless plant; docs/simulator.md)"
        )
    print()
    print(f"tool     {info['tool_frame']} (the default frame of kinematics and task-space runs)")
    print(f"frames   {', '.join(info['frames'])}")
    return 0
