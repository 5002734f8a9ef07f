"""Where robot descriptions come from: bundled URDFs, example-robot-data, or a file path."""

from __future__ import annotations

import difflib
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from hoctl.errors import RobotNotFoundError, URDFError

__all__ = [
    "BUNDLED_ROBOTS",
    "RobotDescription",
    "RobotInfo",
    "RobotSource",
    "list_robots",
    "resolve_source",
]


@dataclass(frozen=True)
class RobotDescription:
    """Where a :class:`Robot` came from, enough to rebuild its geometry for visualisation.

    Attributes:
        source: The URDF file (``None`` when built from a bare ``pin.Model``).
        xml: Sanitised URDF text (absolute mesh paths), or ``None``.
        package_dirs: Folders searched for ``package://`` meshes.
        locked_joints: Names of the joints locked by :func:`~hoctl.load_robot`.
        q_reference: Configuration of the full model used to lock them (Pinocchio layout).
        continuous: Names of the joints that are continuous in the URDF.
        origin: ``"bundled"``, ``"example-robot-data"`` or ``"urdf"`` (a file path).
        name: The name the robot was loaded by (bundled or example-robot-data), or the file stem.
        sha256: SHA-256 of the URDF file's bytes, or ``None``.
        locked_values: Position of each scalar locked joint [rad or m], by name.
        gripper_locked: The gripper joints locked because ``joints`` was not given.
        gripper_links: The links those joints (and the joints mimicking them) move: a finger
            is never the default tool frame.
    """

    source: str | None = None
    xml: str | None = None
    package_dirs: tuple[str, ...] = ()
    locked_joints: tuple[str, ...] = ()
    q_reference: tuple[float, ...] = ()
    continuous: tuple[str, ...] = ()
    origin: str = "urdf"
    name: str | None = None
    sha256: str | None = None
    locked_values: tuple[tuple[str, float], ...] = ()
    gripper_locked: tuple[str, ...] = ()
    gripper_links: tuple[str, ...] = ()


@dataclass(frozen=True)
class RobotInfo:
    """A robot hoctl can load by name.

    Attributes:
        name: The name to pass to :func:`hoctl.load_robot`.
        origin: ``"bundled"`` or ``"example-robot-data"``.
        floating_base: True if the robot is a floating-base robot (it then needs ``joints=``).
        description: One line about the robot.
    """

    name: str
    origin: str
    floating_base: bool
    description: str = ""


@dataclass(frozen=True)
class RobotSource:
    """A resolved robot description.

    Attributes:
        name: Robot name (bundled/example-robot-data name, or the file stem).
        urdf: Path of the URDF file.
        package_dirs: Folders searched for ``package://`` meshes.
        srdf: Path of an SRDF with reference postures, or ``None``.
        ref_posture: Name of the SRDF posture used for locked joints, or ``None``.
        rotor_srdf: True if the SRDF carries rotor inertias/gear ratios.
        floating_base: True if the robot is meant to have a free-flyer base.
        gravity: Default gravity magnitude [m/s²] along −z.
        origin: ``"bundled"``, ``"example-robot-data"`` or ``"urdf"``.
    """

    name: str
    urdf: Path
    package_dirs: tuple[str, ...] = ()
    srdf: Path | None = None
    ref_posture: str | None = None
    rotor_srdf: bool = False
    floating_base: bool = False
    gravity: float = 9.81
    origin: str = "urdf"


@dataclass(frozen=True)
class _Bundled:
    file: str
    gravity: float
    description: str


#: Robots that ship with hoctl (URDFs in the top-level ``urdf/`` folder, package ``hoctl.urdf``).
BUNDLED_ROBOTS: dict[str, _Bundled] = {
    "three_joint_arm": _Bundled(
        file="three_joint_arm.urdf",
        gravity=9.8,
        description="3-joint arm of Zhang et al. 2022 (paper's reference robot, g = 9.8)",
    ),
}


def _erd_robots() -> dict[str, type]:
    try:
        import example_robot_data
    except ImportError:  # pragma: no cover - a hard dependency
        return {}
    return dict(example_robot_data.ROBOTS)


def list_robots(*, include_floating: bool = True) -> list[RobotInfo]:
    """Robots loadable by name: hoctl's bundled ones, then example-robot-data's.

    Args:
        include_floating: Also list floating-base robots (legged robots, humanoids, drones),
            which load only with ``joints=`` selecting a chain.

    Returns:
        One :class:`RobotInfo` per robot, bundled first, then example-robot-data by name.
    """
    out = [RobotInfo(n, "bundled", False, b.description) for n, b in BUNDLED_ROBOTS.items()]
    for name, cls in sorted(_erd_robots().items()):
        if not getattr(cls, "urdf_filename", ""):
            continue  # SDF-only descriptions
        floating = bool(getattr(cls, "free_flyer", False))
        if floating and not include_floating:
            continue
        out.append(RobotInfo(name, "example-robot-data", floating, getattr(cls, "path", "")))
    return out


def _known_names() -> list[str]:
    return [r.name for r in list_robots()]


def _unknown(name: str) -> RobotNotFoundError:
    names = _known_names()
    close = difflib.get_close_matches(name, names, n=3)
    hint = f" Did you mean {', '.join(repr(c) for c in close)}?" if close else ""
    return RobotNotFoundError(
        f"unknown robot '{name}' (not a file path either).{hint} Known robots: {', '.join(names)}. "
        "Run `hoctl robots` for the list, or pass the path of a URDF file."
    )


def _bundled_source(name: str) -> RobotSource:
    b = BUNDLED_ROBOTS[name]
    path = Path(str(resources.files("hoctl.urdf").joinpath(b.file)))
    return RobotSource(name=name, urdf=path, gravity=b.gravity, origin="bundled")


def _erd_source(name: str, cls: type) -> RobotSource:
    from example_robot_data.robots_loader import getModelPath

    urdf_file = getattr(cls, "urdf_filename", "")
    if not urdf_file:
        raise URDFError(
            f"example-robot-data describes '{name}' only as SDF; hoctl reads URDF. "
            "Pass the path of a URDF of this robot instead."
        )
    rel = os.path.join(cls.path, cls.urdf_subpath, urdf_file)
    try:
        model_path = getModelPath(rel)
    except OSError as exc:
        raise URDFError(
            f"example-robot-data knows '{name}' but its file '{rel}' is not installed ({exc}); "
            "reinstall the package `example-robot-data`."
        ) from exc
    srdf = None
    if getattr(cls, "srdf_filename", ""):
        candidate = Path(model_path, cls.path, cls.srdf_subpath, cls.srdf_filename)
        srdf = candidate if candidate.is_file() else None
    return RobotSource(
        name=name,
        urdf=Path(model_path, rel).resolve(),
        package_dirs=(str(Path(model_path, "..", "..").resolve()),),
        srdf=srdf,
        ref_posture=getattr(cls, "ref_posture", None),
        rotor_srdf=bool(getattr(cls, "has_rotor_parameters", False)),
        floating_base=bool(getattr(cls, "free_flyer", False)),
        origin="example-robot-data",
    )


def resolve_source(source: str | os.PathLike) -> RobotSource:
    """Turn a robot name or URDF path into a :class:`RobotSource`.

    A string is first taken as a bundled name, then an example-robot-data name, then a path.

    Raises:
        RobotNotFoundError: Neither a known name nor an existing file.
    """
    if isinstance(source, str) and source in BUNDLED_ROBOTS:
        return _bundled_source(source)
    if isinstance(source, str):
        erd = _erd_robots()
        if source in erd:
            return _erd_source(source, erd[source])
    path = Path(source).expanduser()
    looks_like_path = (
        not isinstance(source, str)
        or os.sep in source
        or source.endswith((".urdf", ".xml"))
        or path.exists()
    )
    if not looks_like_path:
        raise _unknown(str(source))
    if not path.exists():
        raise URDFError(f"URDF file '{path}' does not exist; check the path.")
    return RobotSource(name=path.stem, urdf=path.resolve(), origin="urdf")
