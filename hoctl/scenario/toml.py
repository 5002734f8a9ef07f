"""Scenario files: a TOML file read into a :class:`~hoctl.scenario.Scenario`.

Every key is checked: an unknown key or a value of the wrong type is refused with its key path
named (``reference.amplitude must be a number, got a string``). The format is documented in
docs/scenarios.md; ``scenarios/paper.toml`` is the paper's scenario.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import HoctlError, InvalidParameterError
from hoctl.scenario.scenario import (
    DEFAULT_CONTROLLERS,
    QuinticSection,
    Scenario,
    SinusoidSection,
    ViaPointsSection,
)

__all__ = ["load_scenario", "reference_from_dict", "scenario_from_dict"]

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

    def number(self, key: str, default, *, positive: bool = False, limit: float | None = None):
        v = self.get(key, _NUM, default, what="a number")
        if v is not None:
            try:
                v = float(v)
            except OverflowError:  # an integer no float holds
                raise self.error(key, "is too large a number") from None
            if not math.isfinite(v):
                raise self.error(key, f"must be a finite number, got {v}")
            if positive and not v > 0:
                raise self.error(key, f"must be > 0, got {v:g}")
            if limit is not None and abs(v) > limit:
                raise self.error(key, f"must be within ±{limit:g}, got {v:g}")
        return v

    def numbers(self, key: str, default=None):
        v = self.get(key, (list, *_NUM), default, what="a number or an array of numbers")
        if isinstance(v, list):
            flat = np.asarray(v, dtype=object).ravel()
            if not all(isinstance(x, _NUM) and not isinstance(x, bool) for x in flat):
                raise self.error(key, "must contain numbers only")
            try:
                arr = np.asarray(v, dtype=float)
            except OverflowError:
                raise self.error(key, "holds too large a number") from None
            if not np.all(np.isfinite(arr)):
                raise self.error(key, "must contain finite numbers only")
            return arr
        if v is not None and not isinstance(v, bool):
            return self.number(key, default)
        return v

    def table_of(self, key: str) -> _Reader:
        t = self.get(key, dict, {}, what="a table")
        return _Reader(t, self._key(key), self.source)

    def finish(self) -> None:
        unknown = sorted(set(self.table) - self.used)
        if unknown:
            import difflib

            known = ", ".join(sorted(self.used))
            close = difflib.get_close_matches(unknown[0], sorted(self.used), n=1, cutoff=0.6)
            hint = f"; did you mean {self._key(close[0])!r}?" if close else ""
            raise InvalidParameterError(
                f"{self.source}: unknown key {self._key(unknown[0])!r}{hint}"
                f"{f' (this table knows: {known})' if known else ''}"
            )


def reference_from_dict(data: dict, T: float, source: str = "reference") -> Any:
    """A reference section from a ``[reference]``-style table (``{"type": "circle", ...}``),
    checked as in a scenario file; ``T`` [s] sets the defaults that depend on the horizon."""
    return _reference_section(_Reader(data, "reference", source), T)


def _reference_section(ref: _Reader, T: float):
    """The ``[reference]`` table (docs/scenarios.md)."""
    kind = ref.get("type", str, "sinusoid")
    offset = ref.get("offset", (str, list), "home", what="'home', 'zero' or an array of numbers")
    if isinstance(offset, str) and offset not in ("home", "zero"):
        raise ref.error("offset", f"must be 'home', 'zero' or an array of numbers, got {offset!r}")
    if isinstance(offset, list):
        offset = ref.numbers("offset")
    if kind == "sinusoid":
        amplitude = ref.get("amplitude", (list, *_NUM), 0.1, what="a number or an array")
        amplitude = ref.numbers("amplitude") if isinstance(amplitude, list) else ref.number(
            "amplitude", 0.1)  # fmt: skip
        reference = SinusoidSection(
            offset=offset, amplitude=amplitude, omega=ref.number("omega", 1.0)
        )
    elif kind == "quintic":
        reference = QuinticSection(
            offset=offset,
            start=ref.numbers("start", 0.0),
            goal=ref.numbers("goal", 0.5),
            t_start=ref.number("t_start", 0.0),
            t_end=ref.number("t_end", 0.5 * T, positive=True),
        )
    elif kind == "via_points":
        times = ref.numbers("times")
        points = ref.numbers("points")
        ref.finish()  # a misspelt key is named before the missing one
        if times is None or points is None:
            raise ref.error("times", "and reference.points are required for type = 'via_points'")
        reference = ViaPointsSection(offset=offset, times=times, points=points)
    elif kind in ("circle", "line"):
        reference = _cartesian_section(ref, kind, offset)
    else:
        raise ref.error(
            "type",
            f"must be 'sinusoid', 'quintic', 'via_points', 'circle' or 'line', got {kind!r}",
        )
    ref.finish()
    return reference


def _effects(top: _Reader):
    """The ``[sensor]`` and ``[actuator]`` tables (docs/scenarios.md), or ``None`` each."""
    from hoctl.sim import Actuator, Sensor

    sensor = actuator = None
    if "sensor" in top.table:
        t = top.table_of("sensor")
        counts = t.get("encoder_counts", int, None, what="a whole number")
        quant = t.numbers("quantization", None)
        if counts is not None and quant is not None:
            raise t.error("encoder_counts", "and sensor.quantization: give one of them")
        delay = t.get("delay", int, 0, what="a whole number of control periods")
        velocity = t.get("velocity", str, "true")
        cutoff = t.number("cutoff", 50.0, positive=True)
        t.finish()
        try:
            if counts is not None:
                sensor = Sensor.encoder(counts, delay=delay, velocity=velocity, cutoff=cutoff)
            else:
                sensor = Sensor(quantization=quant, delay=delay, velocity=velocity, cutoff=cutoff)
        except InvalidParameterError as exc:
            raise InvalidParameterError(f"{top.source}: [sensor] {exc}") from None
    if "actuator" in top.table:
        t = top.table_of("actuator")
        delay = t.get("delay", int, 0, what="a whole number of control periods")
        lag = t.number("lag", 0.0)
        t.finish()
        try:
            actuator = Actuator(delay=delay, lag=lag)
        except InvalidParameterError as exc:
            raise InvalidParameterError(f"{top.source}: [actuator] {exc}") from None
    return sensor, actuator


def _cartesian_section(ref: _Reader, kind: str, offset):
    """A ``circle`` or ``line`` reference table (docs/scenarios.md)."""
    from hoctl.scenario.cartesian import ORIENTATIONS, CircleSection, LineSection

    common = {
        "offset": offset,
        "frame": ref.get("frame", str, None),
        "orientation": ref.get("orientation", str, "auto"),
    }
    if common["orientation"] not in ORIENTATIONS:
        raise ref.error(
            "orientation",
            f"must be one of {', '.join(ORIENTATIONS)}, got {common['orientation']!r}",
        )
    if kind == "line":
        disp = ref.numbers("displacement", [0.1, 0.0, 0.0])
        if np.shape(disp) != (3,):
            raise ref.error("displacement", "must be 3 numbers (x, y, z) [m]")
        return LineSection(
            displacement=disp,
            duration=ref.number("duration", 2.0, positive=True),
            t_start=ref.number("t_start", 0.0),
            **common,
        )
    centre = ref.numbers("centre", None)
    if centre is not None and np.shape(centre) != (3,):
        raise ref.error("centre", "must be 3 numbers (x, y, z) [m]")
    plane = ref.get("plane", (str, list), "xy", what="'xy', 'xz', 'yz' or a normal vector")
    if isinstance(plane, list):
        plane = ref.numbers("plane")
        if np.shape(plane) != (3,):
            raise ref.error("plane", "must be 'xy', 'xz', 'yz' or 3 numbers (a normal vector)")
    elif plane not in ("xy", "xz", "yz"):
        raise ref.error("plane", f"must be 'xy', 'xz', 'yz' or a normal vector, got {plane!r}")
    ramp = ref.number("ramp", 0.5)
    if ramp < 0:
        raise ref.error("ramp", f"must be >= 0 [s], got {ramp}")
    return CircleSection(
        radius=ref.number("radius", 0.1, positive=True),
        centre=centre,
        plane=plane,
        period=ref.number("period", 4.0, positive=True),
        ramp=ramp,
        start_angle=ref.number("start_angle", 0.0),
        **common,
    )


def _kinds_text(kinds) -> str:
    if kinds == _NUM:
        return "a number"
    kinds = kinds if isinstance(kinds, tuple) else (kinds,)
    return " or ".join(_type_name(k()) if k is not type(None) else "nothing" for k in kinds)


def scenario_from_dict(
    data: dict, source: str = "scenario", *, trust_imports: bool = False
) -> Scenario:
    """Build a :class:`~hoctl.scenario.Scenario` from the tables of a scenario file
    (docs/scenarios.md; ``scenarios/paper.toml``).

    A scenario file is data: the code its ``import = [...]`` names runs only when the user says
    so — ``trust_imports=True`` (the command line's ``--trust-imports``), or each entry already
    imported by the user (``--import FILE``, :func:`~hoctl.controllers.plugins.import_controllers`).

    Raises:
        InvalidParameterError: Unknown keys or wrong types, naming the key path.
        HoctlError: The file names code to import and the user has not said to run it.
    """
    from hoctl.controllers import available_controllers
    from hoctl.controllers.knowledge import UNCERTAINTY_MODES
    from hoctl.controllers.plugins import ImportCycleError, import_controllers

    top = _Reader(data, "", source)
    imports = top.get("import", list, [], what="an array of .py files or module names")
    if not all(isinstance(x, str) for x in imports):
        raise top.error("import", "must be an array of .py files or module names (strings)")
    folder = Path(source).parent if Path(source).is_file() else None
    if imports and not trust_imports:
        from hoctl.controllers.plugins import imported

        untrusted = [spec for spec in imports if not imported(spec, base=folder)]
        if untrusted:
            raise HoctlError(
                f"{source}: the scenario names code to run (import = {untrusted}); hoctl runs "
                "code a scenario file names only when you say so: add --trust-imports "
                "(Python: load_scenario(path, trust_imports=True)), or import it yourself "
                f"with --import {untrusted[0]}."
            )
    resolved = []
    for spec in imports:
        try:
            import_controllers(spec, base=folder)
        except ImportCycleError:
            raise  # said once, where it happened
        except HoctlError as exc:
            raise top.error("import", f"entry {spec!r}: {exc}") from None
        as_path = Path(spec).expanduser()
        if spec.endswith(".py") or "/" in spec:
            as_path = as_path if as_path.is_absolute() or folder is None else folder / as_path
            spec = str(as_path.resolve())
        resolved.append(spec)
    name = top.get("name", str, "scenario")
    T = top.number("T", 10.0, positive=True)
    dt = top.number("dt", 1e-3, positive=True)
    control_dt = top.number("control_dt", None, positive=True)
    integrator = top.get("integrator", str, "rk4")
    from hoctl.sim.integrators import INTEGRATORS

    if integrator not in INTEGRATORS:
        raise top.error("integrator", f"must be one of {list(INTEGRATORS)}, got {integrator!r}")
    uncertainty = top.get("uncertainty", str, "paper")
    if uncertainty not in UNCERTAINTY_MODES:
        raise top.error(
            "uncertainty", f"must be one of {list(UNCERTAINTY_MODES)}, got {uncertainty!r}"
        )
    late_start = top.number("late_start", 2.0)
    design = top.get("design", bool, False, what="true or false")
    check_limits = top.get("check_limits", bool, True, what="true or false")

    rob = top.table_of("robot")
    robot = rob.get("name", str, "three_joint_arm")
    joints = rob.get("joints", list, None)
    if joints is not None and not all(isinstance(j, str) for j in joints):
        raise rob.error("joints", "must be an array of joint names (strings)")
    fixed_base = rob.get("fixed_base", bool, False, what="true or false")
    armature = _joint_numbers(rob, "armature")
    rob.finish()

    reference = _reference_section(top.table_of("reference"), T)

    init = top.table_of("initial")
    error = init.get("error", (list, *_NUM), 0.09, what="a number or an array (one per joint)")
    initial_error = (
        init.numbers("error") if isinstance(error, list) else init.number("error", 0.09, limit=10.0)
    )  # as --initial-error
    if isinstance(initial_error, np.ndarray) and np.any(np.abs(initial_error) > 10.0):
        raise init.error("error", "must be within ±10 [rad or m]")
    init.finish()

    sensor, actuator = _effects(top)
    friction, compensation = _friction(top)
    plant = _plant(top, folder)
    payload_change = None
    if "payload" in top.table:
        from hoctl.sim import PayloadChange

        t = top.table_of("payload")
        when, mass = t.number("t", None), t.number("mass", None)
        offset = t.numbers("offset", None)
        t.finish()
        if when is None or mass is None:
            raise t.error("t", "and payload.mass are required for a payload change")
        if offset is not None and np.shape(offset) != (3,):
            raise t.error("offset", "must be 3 numbers (x, y, z) [m]")
        try:
            payload_change = PayloadChange(t=when, mass=mass, offset=offset)
        except InvalidParameterError as exc:
            raise InvalidParameterError(f"{top.source}: [payload] {exc}") from None

    dist = top.table_of("disturbance")
    disturbance = dist.get("type", str, "paper")
    if disturbance not in ("paper", "effort", "none"):
        raise dist.error("type", f"must be 'paper', 'effort' or 'none', got {disturbance!r}")
    scale = dist.number("scale", None, positive=True)
    if scale is not None and (disturbance != "effort" or scale > 1.0):
        raise dist.error("scale", "is the 'effort' disturbance's fraction of the effort limits, "
                         "in (0, 1]")  # fmt: skip
    dist.finish()

    names = top.get(
        "controllers", list, list(DEFAULT_CONTROLLERS), what="an array of controller names"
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
        reference=reference,
        initial_error=initial_error,
        disturbance=disturbance,
        **({} if scale is None else {"disturbance_scale": scale}),
        fixed_base=fixed_base,
        armature=armature,
        uncertainty=uncertainty,
        T=T,
        dt=dt,
        control_dt=control_dt,
        integrator=integrator,
        controller_params=controller_params,
        controllers=tuple(names),
        late_start=late_start,
        design=design,
        name=name,
        imports=tuple(resolved),
        sensor=sensor,
        actuator=actuator,
        payload_change=payload_change,
        friction=friction,
        friction_compensation=compensation,
        plant=plant,
        check_limits=check_limits,
    )


def _joint_numbers(t: _Reader, key: str):
    """A number, an array of numbers or a table ``joint = number`` (``None``: not given)."""
    value = t.get(
        key, (dict, list, *_NUM), None, what="a number, an array or a table joint = value"
    )
    if isinstance(value, dict):
        for joint, v in value.items():
            if not isinstance(v, _NUM) or isinstance(v, bool):
                raise t.error(f"{key}.{joint}", f"must be a number, got {_type_name(v)}")
        return {k: float(v) for k, v in value.items()}
    if isinstance(value, list):
        if not all(isinstance(v, _NUM) and not isinstance(v, bool) for v in value):
            raise t.error(key, "must contain numbers only")
        return [float(v) for v in value]
    return None if value is None else float(value)


def _friction(top: _Reader):
    """The ``[friction]`` table (docs/scenarios.md): the plant's joint friction and whether the
    controllers compensate it, as ``(friction, compensation)``."""
    if "friction" not in top.table:
        return "urdf", "auto"
    from hoctl.scenario.scenario import FRICTION_COMPENSATION
    from hoctl.sim import Friction

    t = top.table_of("friction")
    model = t.get("model", str, "urdf")
    damping, coulomb = _joint_numbers(t, "damping"), _joint_numbers(t, "coulomb")
    vs = t.number("velocity_scale", None, positive=True)
    compensation = t.get("compensation", str, "auto")
    t.finish()
    if compensation not in FRICTION_COMPENSATION:
        raise t.error(
            "compensation",
            f"must be one of {', '.join(FRICTION_COMPENSATION)}, got {compensation!r}",
        )
    if model not in ("urdf", "none", "smooth", "stick-slip"):
        raise t.error("model", f"must be 'urdf', 'none', 'smooth' or 'stick-slip', got {model!r}")
    if model == "none":
        if (damping, coulomb, vs) != (None, None, None):
            raise t.error("model", "= 'none' takes no damping, coulomb or velocity_scale")
        return "none", compensation
    if (damping, coulomb, vs) == (None, None, None):
        return model, compensation
    try:
        return Friction(
            model="smooth" if model == "urdf" else model,
            damping=damping,
            coulomb=coulomb,
            velocity_scale=0.01 if vs is None else vs,
        ), compensation
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"{top.source}: [friction] {exc}") from None


def _plant(top: _Reader, folder: Path | None):
    """The ``[plant]`` table (docs/scenarios.md): which plant the runs step."""
    from hoctl.scenario.plant import PlantChoice

    if "plant" not in top.table:
        return PlantChoice()
    t = top.table_of("plant")
    kind = t.get("type", str, "pinocchio")
    mjcf = t.get("mjcf", str, None)
    if mjcf is not None:
        p = Path(mjcf).expanduser()
        mjcf = str(p if p.is_absolute() or folder is None else (folder / p).resolve())
    jmap = t.get("joint_map", dict, None, what="a table robot_joint = mujoco_joint")
    if jmap is not None:
        bad = [k for k, v in jmap.items() if not isinstance(v, str)]
        if bad:
            raise t.error(f"joint_map.{bad[0]}", "must be a MuJoCo joint name (a string)")
        jmap = tuple(jmap.items())
    offset = t.get(
        "joint_offset", (str, dict, *_NUM), "auto",
        what="'auto', 'none', a number or a table joint = offset",
    )  # fmt: skip
    if isinstance(offset, str) and offset not in ("auto", "none"):
        raise t.error(
            "joint_offset", f"must be 'auto', 'none', a number or a table, got {offset!r}"
        )
    if isinstance(offset, dict):
        offset = tuple((k, float(v)) for k, v in _joint_numbers(t, "joint_offset").items())
    elif not isinstance(offset, str):
        if not math.isfinite(offset):
            raise t.error("joint_offset", f"must be finite, got {offset!r}")
        offset = (("*", float(offset)),)
    contacts = t.get("contacts", bool, False, what="true or false")
    integrator = t.get("integrator", str, "rk4")
    timestep = t.number("timestep", None, positive=True)
    t.finish()
    try:
        return PlantChoice(
            kind=kind, mjcf=mjcf, joint_map=jmap, joint_offset=offset, contacts=contacts,
            integrator=integrator, timestep=timestep,
        )  # fmt: skip
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"{top.source}: [plant] {exc}") from None


#: Largest scenario file read [characters] (real ones are a few hundred).
MAX_SCENARIO_CHARS = 1_000_000
#: Deepest nesting of arrays, inline tables and dotted keys in a scenario file.
MAX_NESTING = 16
_STRINGS = re.compile(r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:[^"\\\n]|\\.)*"|\'[^\'\n]*\'')


def _nesting(text: str) -> int:
    """Deepest bracket nesting or dotted-key depth of TOML text, strings and comments ignored
    (checked before the parser, which recurses on nesting)."""
    text = _STRINGS.sub('""', text)
    text = re.sub(r"#[^\n]*", "", text)
    depth = deepest = 0
    for ch in text:
        if ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth = max(depth - 1, 0)
    keys = max((line.split("=", 1)[0].count(".") + 1 for line in text.splitlines()), default=0)
    return max(deepest, keys)


def load_scenario(path, *, trust_imports: bool = False) -> Scenario:
    """Read a TOML scenario file.

    Args:
        path: The file.
        trust_imports: Run the code its ``import = [...]`` names (default: refuse a file that
            names code the user has not imported; docs/security.md).

    Raises:
        HoctlError: Missing file, invalid TOML, unknown keys or wrong types (key path named),
            code to import without ``trust_imports``.
    """
    from hoctl._io import read_text
    from hoctl.errors import HoctlError

    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib

    text = read_text(path, "scenario file")
    if len(text) > MAX_SCENARIO_CHARS:
        raise HoctlError(
            f"{path}: {len(text):,} characters; a scenario file has at most "
            f"{MAX_SCENARIO_CHARS:,} (they are a few hundred). Is this the right file?"
        )
    depth = _nesting(text)
    if depth > MAX_NESTING:
        raise HoctlError(
            f"{path}: arrays, tables or dotted keys nested {depth} levels deep; a scenario "
            f"nests at most {MAX_NESTING}."
        )
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise HoctlError(f"{path}: invalid TOML: {exc}") from exc
    except (RecursionError, MemoryError):
        raise HoctlError(f"{path}: nested too deeply to be a scenario file.") from None
    return scenario_from_dict(data, source=str(path), trust_imports=trust_imports)
