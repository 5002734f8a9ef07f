"""A scenario written as a scenario file: :func:`scenario_toml` gives the TOML text that
:func:`~hoctl.scenario.load_scenario` reads back into an equal scenario (every field, floats to
the last bit), :func:`save_scenario` writes it atomically. ``hoctl simulate --save-scenario FILE``
and ``hoctl compare --save-scenario FILE`` write the scenario a command ran, so that ``--scenario
FILE`` runs it again with the same numbers."""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = ["save_scenario", "scenario_toml"]


def _value(v: Any, where: str) -> str:
    """One TOML value: a string, boolean, number, array or inline table."""
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise InvalidParameterError(f"{where} is {v}: a scenario file holds finite numbers.")
        return repr(v)  # the shortest text that reads back to the same float
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # a TOML basic string
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, where) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x, where)}" for k, x in v.items()) + " }"
    raise InvalidParameterError(
        f"{where} is a {type(v).__name__}, which a scenario file cannot hold."
    )


def _key(k: str) -> str:
    k = str(k)
    bare = k and all(c.isascii() and (c.isalnum() or c in "-_") for c in k)
    return k if bare else json.dumps(k, ensure_ascii=False)


def _table(lines: list[str], name: str, items: dict[str, Any]) -> None:
    items = {k: v for k, v in items.items() if v is not None}
    lines += ["", f"[{name}]"]
    lines += [f"{_key(k)} = {_value(v, f'{name}.{k}')}" for k, v in items.items()]


def _reference(section) -> dict[str, Any]:
    out: dict[str, Any] = {"type": section.kind}
    for f in dataclasses.fields(section):
        out[f.name] = getattr(section, f.name)
    return out


def _friction(scenario) -> dict[str, Any] | None:
    from hoctl.sim.friction import Friction

    f, comp = scenario.friction, scenario.friction_compensation
    if isinstance(f, Friction):
        return {
            "model": f.model,
            "damping": f.damping,
            "coulomb": f.coulomb,
            "velocity_scale": float(f.velocity_scale),
            "compensation": comp,
        }
    if f == "urdf" and comp == "auto":
        return None
    return {"model": f, "compensation": comp}


def scenario_toml(scenario, *, comment: str | None = None) -> str:
    """The scenario file of ``scenario`` (docs/scenarios.md): every field, so that
    ``load_scenario`` of the text gives the same scenario and the same runs.

    Raises:
        InvalidParameterError: A field a scenario file cannot express (a Python object as a
            parameter, a non-finite number).
    """
    s = scenario
    lines = [f"# {line}" for line in (comment or "").splitlines()]
    top: dict[str, Any] = {
        "name": s.name,
        "T": float(s.T),
        "dt": float(s.dt),
        "control_dt": None if s.control_dt is None else float(s.control_dt),
        "integrator": s.integrator,
        "uncertainty": s.uncertainty,
        "late_start": float(s.late_start),
        "design": bool(s.design),
        "controllers": list(s.controllers),
    }
    if not s.check_limits:
        top["check_limits"] = False
    if s.imports:
        top["import"] = list(s.imports)
    lines += [f"{_key(k)} = {_value(v, k)}" for k, v in top.items() if v is not None]
    robot = {"name": s.robot, "joints": list(s.joints) if s.joints else None}
    if s.fixed_base:
        robot["fixed_base"] = True
    if s.armature is not None:
        robot["armature"] = s.armature
    _table(lines, "robot", robot)
    _table(lines, "reference", _reference(s.reference))
    _table(lines, "initial", {"error": np.asarray(s.initial_error, dtype=float).tolist()})
    dist: dict[str, Any] = {"type": s.disturbance}
    if s.disturbance == "effort":
        dist["scale"] = float(s.disturbance_scale)
    _table(lines, "disturbance", dist)
    friction = _friction(s)
    if friction is not None:
        _table(lines, "friction", friction)
    if s.sensor is not None:
        sn = s.sensor
        _table(lines, "sensor", {
            "quantization": sn.quantization, "delay": int(sn.delay), "velocity": sn.velocity,
            "cutoff": float(sn.cutoff),
        })  # fmt: skip
    if s.actuator is not None:
        _table(lines, "actuator", {"delay": int(s.actuator.delay), "lag": float(s.actuator.lag)})
    if s.payload_change is not None:
        pc = s.payload_change
        _table(lines, "payload", {"t": float(pc.t), "mass": float(pc.mass), "offset": pc.offset})
    if s.plant.kind != "pinocchio":
        p = s.plant
        offset = p.joint_offset
        if isinstance(offset, tuple):
            offset = offset[0][1] if offset and offset[0][0] == "*" else dict(offset)
        _table(lines, "plant", {
            "type": p.kind, "mjcf": p.mjcf, "joint_map": dict(p.joint_map) if p.joint_map else None,
            "joint_offset": offset, "contacts": bool(p.contacts), "integrator": p.integrator,
            "timestep": p.timestep,
        })  # fmt: skip
    for name, params in s.controller_params.items():
        if params:
            _table(lines, f"params.{_key(name)}", dict(params))
    return "\n".join(lines).lstrip("\n") + "\n"


def save_scenario(scenario, path: str | os.PathLike, *, comment: str | None = None) -> Path:
    """Write :func:`scenario_toml` of ``scenario`` to ``path`` (atomically); the path."""
    from hoctl._io import write_text

    return write_text(path, scenario_toml(scenario, comment=comment))
