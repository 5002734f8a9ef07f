"""Derived models: the same arm with other rotor inertias, another gravity, or changed inertial
parameters (plant/model mismatch). Each function returns a new ``pin.Model``; :class:`~hoctl.Robot`
wraps them as ``with_armature``, ``with_gravity`` and ``perturbed``."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError

__all__ = ["gravity_vector", "per_joint", "perturbed", "with_armature", "with_gravity"]


def per_joint(value: Any, joint_names: Sequence[str], what: str) -> np.ndarray:
    """``(n,)`` values from a number, ``(n,)`` values or a mapping joint name → value (joints not
    named: NaN).

    Raises:
        InvalidParameterError: An unknown joint name.
        ShapeError: Another number of values.
    """
    n = len(joint_names)
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - set(joint_names))
        if unknown:
            raise InvalidParameterError(
                f"{what}: unknown joint names {unknown}; the joints are {list(joint_names)}."
            )
        return np.array([float(value.get(j, np.nan)) for j in joint_names])
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.shape != (n,):
        raise ShapeError(
            f"{what} must be a number, a mapping joint → value or have shape ({n},); "
            f"got shape {arr.shape}."
        )
    return arr


def with_armature(model, joint_names: Sequence[str], armature) -> Any:
    """A copy of ``model`` with other rotor inertias [kg·m²] (joints not named keep theirs)."""
    import pinocchio as pin

    values = per_joint(armature, joint_names, "armature")
    values = np.where(np.isnan(values), np.asarray(model.armature), values)
    if not np.all(np.isfinite(values)) or np.any(values < 0):
        raise InvalidParameterError(f"armature must be finite and >= 0, got {values.tolist()}.")
    out = pin.Model(model)
    out.armature = values
    return out


def with_gravity(model, gravity: float | Sequence[float]) -> Any:
    """A copy of ``model`` with another gravity: a magnitude along −z [m/s²] or a ``(3,)``."""
    import pinocchio as pin

    out = pin.Model(model)
    out.gravity = pin.Motion(np.r_[gravity_vector(gravity), 0.0, 0.0, 0.0])
    return out


def perturbed(
    model,
    joint_names: Sequence[str],
    *,
    mass_scale=1.0,
    inertia_scale=None,
    payload: float = 0.0,
    payload_offset=None,
    armature_scale=1.0,
    damping_scale=1.0,
    friction_scale=1.0,
    mass_std: float = 0.0,
    rng=None,
) -> Any:
    """A copy of ``model`` with changed inertial parameters (see :meth:`hoctl.Robot.perturbed`
    for the arguments)."""
    import pinocchio as pin

    n = len(joint_names)
    ms = per_joint(mass_scale, joint_names, "mass_scale")
    isc = ms if inertia_scale is None else per_joint(inertia_scale, joint_names, "inertia_scale")
    asc = per_joint(armature_scale, joint_names, "armature_scale")
    dsc = per_joint(damping_scale, joint_names, "damping_scale")
    fsc = per_joint(friction_scale, joint_names, "friction_scale")
    for what, arr in (
        ("mass_scale", ms), ("inertia_scale", isc), ("armature_scale", asc),
        ("damping_scale", dsc), ("friction_scale", fsc),
    ):  # fmt: skip
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise InvalidParameterError(f"{what} must be finite and >= 0, got {arr.tolist()}.")
    if mass_std < 0 or not math.isfinite(mass_std):
        raise InvalidParameterError(f"mass_std must be >= 0, got {mass_std}.")
    if mass_std > 0:
        if rng is None:
            raise InvalidParameterError("mass_std > 0 needs an explicit rng (seed or Generator).")
        gen = np.random.default_rng(rng)
        factor = np.clip(1.0 + mass_std * gen.standard_normal(n), 0.1, 10.0)
        ms, isc = ms * factor, isc * factor
    if not math.isfinite(payload) or payload < 0:
        raise InvalidParameterError(f"payload must be a mass >= 0 [kg], got {payload}.")
    out = pin.Model(model)
    for k, j in enumerate(range(1, out.njoints)):
        inertia = out.inertias[j]
        out.inertias[j] = pin.Inertia(inertia.mass * ms[k], inertia.lever, inertia.inertia * isc[k])
    if payload > 0:
        last = out.njoints - 1
        if payload_offset is None:
            frames = [f for f in out.frames if f.parentJoint == last]
            offset = frames[-1].placement.translation if frames else np.zeros(3)
        else:
            offset = np.asarray(payload_offset, dtype=float)
            if offset.shape != (3,) or not np.all(np.isfinite(offset)):
                raise ShapeError(f"payload_offset must be 3 finite numbers [m], got {offset}.")
        out.inertias[last] = out.inertias[last] + pin.Inertia(
            payload, np.array(offset, dtype=float), np.zeros((3, 3))
        )
    out.armature = np.asarray(out.armature) * asc
    out.damping = np.asarray(out.damping) * dsc
    out.friction = np.asarray(out.friction) * fsc
    return out


def gravity_vector(gravity: float | Sequence[float]) -> np.ndarray:
    """``(3,)`` gravity vector from a magnitude along −z [m/s²] or a 3-vector."""
    g = np.asarray(gravity, dtype=float)
    if g.ndim == 0:
        g = np.array([0.0, 0.0, -float(g)])
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise InvalidParameterError(
            f"gravity must be a magnitude [m/s²] or a vector of 3 finite numbers, got {gravity!r}."
        )
    return g
