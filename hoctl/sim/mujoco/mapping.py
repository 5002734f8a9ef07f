"""Which MuJoCo joint is which of the robot's joints, and where their zeros differ.

The robot's joints (``robot.joint_names``, the controller's order) are found in the MuJoCo model
by name; where the names differ and the chains match joint for joint, by order (the pairs are
stated); or as the user says (``joint_map``). MuJoCo joints left over that move a gripper are
welded (deleted from the model, with what refers to them); any other left-over joint, a joint of
another type, or an axis that points elsewhere is refused. The zero postures are then compared:
each joint's world position and the centre of mass of the links it moves, at the same joint
angles. A constant offset between the two zero conventions (``q_mujoco = q + offset``) is
detected — a search over each joint's offset, then a joint least-squares fit — or given.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = ["JointMap", "check_zero_posture", "map_joints", "parse_joint_map"]

#: Angles tried per joint by the offset search [rad] (1° apart).
_GRID = np.deg2rad(np.arange(0.0, 360.0, 1.0))
#: A zero posture is "the same" when every joint position and subtree centre of mass agrees within
#: this [m] (masses may differ between models; positions of joints may not).
ANCHOR_TOL = 1e-3
#: Weight [m] of a joint axis's direction against the positions in the offset fit.
AXIS_WEIGHT = 0.1


@dataclass(frozen=True)
class JointMap:
    """The robot's joints in the MuJoCo model.

    Attributes:
        pairs: ``(robot joint, MuJoCo joint)`` per robot joint, in the robot's order.
        how: ``"name"``, ``"order"`` or ``"given"``.
        welded: MuJoCo joints welded (left out of the plant's coordinates).
        offset: ``(n,)`` ``q_mujoco − q`` [rad or m] at the same posture.
        offset_how: ``"none"``, ``"detected"`` or ``"given"``.
        anchor_error: Largest distance between the two models' joint positions at the mapped
            posture [m] (after the offsets).
        com_error: Largest distance between the subtree centres of mass [m].
        mass_ratio: ``(n,)`` MuJoCo's mass moved by each joint over the robot's.
        notes: Sentences for the result and the report.
    """

    pairs: tuple[tuple[str, str], ...]
    how: str
    welded: tuple[str, ...] = ()
    offset: np.ndarray = field(default_factory=lambda: np.zeros(0))
    offset_how: str = "none"
    anchor_error: float = 0.0
    com_error: float = 0.0
    mass_ratio: np.ndarray = field(default_factory=lambda: np.zeros(0))
    notes: tuple[str, ...] = ()

    def describe(self) -> dict[str, Any]:
        """As plain data (a result's ``meta["plant"]["joint_map"]``)."""
        return {
            "pairs": [list(p) for p in self.pairs],
            "how": self.how,
            "welded": list(self.welded),
            "offset": self.offset.tolist(),
            "offset_how": self.offset_how,
            "anchor_error": self.anchor_error,
            "com_error": self.com_error,
            "mass_ratio": self.mass_ratio.tolist(),
        }


def parse_joint_map(text: str | dict | None) -> dict[str, str] | None:
    """``"a=b,c=d"`` (robot joint = MuJoCo joint) or a mapping, checked."""
    if text is None or isinstance(text, dict):
        return None if text is None else {str(k): str(v) for k, v in text.items()}
    out: dict[str, str] = {}
    for item in str(text).split(","):
        item = item.strip()
        if not item:
            continue
        a, sep, b = item.partition("=")
        if not sep or not a.strip() or not b.strip():
            raise InvalidParameterError(
                f"--joint-map takes ROBOT_JOINT=MUJOCO_JOINT pairs separated by commas, got "
                f"{item!r}."
            )
        if a.strip() in out:
            raise InvalidParameterError(f"--joint-map names joint {a.strip()!r} twice.")
        out[a.strip()] = b.strip()
    if not out:
        raise InvalidParameterError("--joint-map is empty; give ROBOT_JOINT=MUJOCO_JOINT pairs.")
    return out


def parse_joint_offset(value, robot) -> np.ndarray | str:
    """``"auto"``, ``"none"``, one number, ``(n,)`` numbers, ``"a=0.1,b=-0.2"`` or a mapping
    joint → offset [rad or m], as ``(n,)`` (or ``"auto"``)."""
    n, names = robot.nv, list(robot.joint_names)
    if value is None or (isinstance(value, str) and value.strip() == "auto"):
        return "auto"
    if isinstance(value, str) and value.strip() == "none":
        return np.zeros(n)
    if isinstance(value, str):
        items = {}
        for item in value.split(","):
            a, sep, b = item.strip().partition("=")
            if not sep:
                raise InvalidParameterError(
                    f"--joint-offset takes 'auto', 'none' or JOINT=OFFSET pairs [rad or m] "
                    f"separated by commas, got {item!r}."
                )
            items[a.strip()] = b.strip()
        value = items
    out = np.zeros(n)
    if isinstance(value, dict):
        for k, v in value.items():
            if k not in names:
                raise InvalidParameterError(
                    f"--joint-offset names joint {k!r}, which the robot does not have; its "
                    f"joints: {names}."
                )
            out[names.index(k)] = _finite(v, f"the offset of {k}")
        return out
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.shape not in ((1,), (n,)) or not np.all(np.isfinite(arr)):
        raise InvalidParameterError(
            f"joint_offset must be 'auto', one number or {n} finite numbers, got {value!r}."
        )
    return np.broadcast_to(arr, (n,)).copy()


def _finite(v, what: str) -> float:
    if not re.fullmatch(r"\s*[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?\s*", str(v), re.ASCII):
        raise InvalidParameterError(f"{what} must be a number, got {v!r}.")
    x = float(v)
    if not math.isfinite(x):
        raise InvalidParameterError(f"{what} must be finite, got {v!r}.")
    return x


# ---------------------------------------------------------------- the mapping
def _mj_joints(model) -> list[tuple[str, int]]:
    """``(name, type)`` of the model's joints."""
    return [(model.joint(i).name, int(model.jnt_type[i])) for i in range(model.njnt)]


def _kind(robot_type: str) -> str:
    return "slide" if robot_type == "prismatic" else "hinge"


def map_joints(spec, robot, joint_map: dict[str, str] | None, gripper_pattern) -> JointMap:
    """Pair the robot's joints with the MuJoCo model's joints, and weld the left-over gripper
    joints in ``spec`` (see the module's description; offsets are set by :func:`fit_offsets`)."""
    import mujoco

    model = spec.compile()
    joints = _mj_joints(model)
    names = [j for j, _ in joints]
    types = dict(joints)
    free = [j for j, t in joints if t in (mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL)]
    ours = list(robot.joint_names)
    if joint_map is not None:
        unknown = [k for k in joint_map if k not in ours]
        if unknown:
            raise InvalidParameterError(
                f"--joint-map names {unknown}, which the robot does not have; its joints: {ours}."
            )
        missing = [k for k in ours if k not in joint_map]
        if missing:
            raise InvalidParameterError(
                f"--joint-map leaves out the robot's joints {missing}: give every joint's "
                "MuJoCo name."
            )
        absent = [v for v in joint_map.values() if v not in names]
        if absent:
            raise InvalidParameterError(
                f"--joint-map names MuJoCo joints {absent} the model does not have; its joints: "
                f"{names}."
            )
        pairs, how = [(k, joint_map[k]) for k in ours], "given"
    elif all(k in names for k in ours):
        pairs, how = [(k, k) for k in ours], "name"
    else:
        scalar = [j for j, t in joints if j not in free]
        arm = [j for j in scalar if not gripper_pattern.search(j)]
        if len(arm) != len(ours):
            raise InvalidParameterError(
                f"the MuJoCo model's joints do not match the robot's: the robot has {len(ours)} "
                f"({ours}), the model {len(arm)} arm joints ({arm}"
                + (f"; gripper joints {sorted(set(scalar) - set(arm))}" if len(arm) < len(scalar)
                   else "")
                + "). Say which is which with --joint-map ROBOT_JOINT=MUJOCO_JOINT,... "
                "(Python: joint_map={...})."
            )  # fmt: skip
        pairs, how = list(zip(ours, arm, strict=True)), "order"
    mapped = [b for _, b in pairs]
    dup = sorted({b for b in mapped if mapped.count(b) > 1})
    if dup:
        raise InvalidParameterError(f"MuJoCo joints {dup} are mapped to more than one joint.")
    for (a, b), kind in zip(pairs, robot.joint_types, strict=True):
        want = mujoco.mjtJoint.mjJNT_SLIDE if kind == "prismatic" else mujoco.mjtJoint.mjJNT_HINGE
        if types[b] != want:
            got = {0: "free", 1: "ball", 2: "slide", 3: "hinge"}.get(types[b], str(types[b]))
            raise InvalidParameterError(
                f"the chains differ: robot joint {a!r} is {kind}, MuJoCo joint {b!r} is a {got} "
                "joint."
            )
    if free:
        raise InvalidParameterError(
            f"the MuJoCo model has free or ball joints {free}: the MuJoCo plant drives fixed-base "
            "arms (weld the base in the MJCF, or remove the free joint)."
        )
    rest = [j for j in names if j not in mapped]
    others = [j for j in rest if not gripper_pattern.search(j)]
    if others and how != "given":
        raise InvalidParameterError(
            f"the MuJoCo model has joints the robot does not: {others}. The chains differ; weld "
            "them in the MJCF, or give --joint-map to say which joints are the robot's (the "
            "others are then welded)."
        )
    notes = []
    if how == "order":
        notes.append(
            "joints mapped by order (the names differ): "
            + ", ".join(f"{a} = {b}" for a, b in pairs if a != b)
        )
    if rest:
        _weld(spec, model, rest)
        notes.append(f"MuJoCo joints welded at their zero (not the robot's): {', '.join(rest)}")
    return JointMap(pairs=tuple(pairs), how=how, welded=tuple(rest), notes=tuple(notes))


def _weld(spec, model, joints: list[str]) -> None:
    """Delete ``joints`` from ``spec``, with the equality constraints, tendons, actuators,
    sensors and keyframes that refer to them (``model``: ``spec`` compiled, which names a fixed
    tendon's joints; the spec does not)."""
    gone = set(joints)
    uses = {}
    for t in range(model.ntendon):
        adr, num = model.tendon_adr[t], model.tendon_num[t]
        js = {
            model.joint(int(model.wrap_objid[adr + k])).name
            for k in range(num)
            if model.wrap_type[adr + k] == 1  # mjWRAP_JOINT
        }
        uses[model.tendon(t).name] = js
    dead_tendons = {name for name, js in uses.items() if js & gone}
    for eq in list(spec.equalities):
        if eq.name1 in gone or eq.name2 in gone:
            spec.delete(eq)
    for act in list(spec.actuators):
        if act.target in gone or act.target in dead_tendons:
            spec.delete(act)
    for sensor in list(spec.sensors):
        if sensor.objname in gone or sensor.objname in dead_tendons:
            spec.delete(sensor)
    for tendon in list(spec.tendons):
        if tendon.name in dead_tendons:
            spec.delete(tendon)
    for key in list(spec.keys):
        spec.delete(key)
    for joint in list(spec.joints):
        if joint.name in gone:
            spec.delete(joint)


# ---------------------------------------------------------------- zero postures
class _Kinematics:
    """Joint positions, world axes and subtree centres of mass of both models at a posture."""

    def __init__(self, model, robot, jmap: JointMap) -> None:
        import mujoco
        import pinocchio as pin

        self.mj, self.pin = mujoco, pin
        self.model, self.data = model, mujoco.MjData(model)
        self.robot = robot
        self.rmodel = robot.model
        self.rdata = self.rmodel.createData()
        ids = [model.joint(b).id for _, b in jmap.pairs]
        self.jid = np.array(ids)
        self.qadr = model.jnt_qposadr[self.jid]
        self.body = model.jnt_bodyid[self.jid]
        self.mass_mj = model.body_subtreemass[self.body]

    def mujoco(self, q_mj: np.ndarray):
        d = self.data
        d.qpos[:] = self.model.qpos0
        d.qpos[self.qadr] = q_mj
        self.mj.mj_kinematics(self.model, d)
        self.mj.mj_comPos(self.model, d)
        return d.xanchor[self.jid].copy(), d.xaxis[self.jid].copy(), d.subtree_com[self.body].copy()

    def robot_side(self, q: np.ndarray):
        pin, m, d = self.pin, self.rmodel, self.rdata
        pin.computeJointJacobians(m, d, q)  # and the joint placements
        n = self.robot.nv
        anchors = np.array([d.oMi[j].translation for j in range(1, n + 1)])
        # each body's centre of mass in the world, summed over the joint's subtree
        world = np.array([d.oMi[j].act(m.inertias[j].lever) for j in range(m.njoints)])
        masses = np.array([m.inertias[j].mass for j in range(m.njoints)])
        coms, moved = np.empty((n, 3)), np.empty(n)
        for j in range(1, n + 1):
            sub = list(m.subtrees[j])
            moved[j - 1] = masses[sub].sum()
            coms[j - 1] = (masses[sub, None] * world[sub]).sum(axis=0) / max(moved[j - 1], 1e-300)
        axes = np.empty((n, 3))
        for j in range(1, n + 1):
            J = pin.getJointJacobian(m, d, j, pin.LOCAL_WORLD_ALIGNED)
            col = J[:, m.joints[j].idx_v]
            if self.robot.joint_types[j - 1] == "prismatic":
                axes[j - 1] = col[:3]
                # MuJoCo's anchor of a slide joint is where its body sits before the slide's
                # own travel; Pinocchio's joint placement includes it
                anchors[j - 1] -= col[:3] * q[m.joints[j].idx_q]
            else:
                axes[j - 1] = col[3:]
        return anchors, axes, coms, moved


def _postures(robot, count: int = 3) -> np.ndarray:
    """Zero and a few fixed postures inside the limits (no randomness: the same every time)."""
    lo, hi = robot.position_limits
    lo = np.where(np.isfinite(lo), lo, -math.pi)
    hi = np.where(np.isfinite(hi), hi, math.pi)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    n = robot.nv
    out = [np.clip(np.zeros(n), lo, hi)]
    for k in range(1, count):
        phase = np.sin(1.7 * k + 0.9 * np.arange(n) * k)
        out.append(mid + 0.5 * half * phase)
    return np.array(out)


def fit_offsets(model, robot, jmap: JointMap, given) -> JointMap:
    """Set the mapping's offsets (``given``: ``(n,)``, or ``"auto"`` to detect them) and its
    zero-posture errors; refuse axes that differ."""
    import dataclasses

    kin = _Kinematics(model, robot, jmap)
    postures = _postures(robot)
    targets = [kin.robot_side(q) for q in postures]
    for _, axes, _, _ in targets:
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    n = robot.nv
    revolute = np.array([t != "prismatic" for t in robot.joint_types])

    def residual(offset, upto=None):
        r = []
        for q, (anchors, axes, coms, _) in zip(postures, targets, strict=True):
            a, ax, c = kin.mujoco(q + offset)
            na = len(a) if upto is None else min(upto + 2, len(a))  # joint upto+1's position
            nc = len(c) if upto is None else upto + 1  # and the subtree of joint upto
            r.append((a - anchors)[:na].ravel())
            r.append(AXIS_WEIGHT * (ax - axes)[:na].ravel())  # and its axis
            r.append(0.3 * (c - coms)[:nc].ravel())
        return np.concatenate(r)

    offset = np.zeros(n)
    how = "none"
    unobservable: list[str] = []
    if isinstance(given, str):  # detect
        base = np.abs(residual(offset)).max()
        if base > ANCHOR_TOL:
            trial = np.zeros(n)
            for i in range(n):  # each joint's offset moves joint i+1's position and subtree i
                if not revolute[i]:
                    continue
                upto = i
                costs = []
                for angle in _GRID:
                    trial[i] = angle
                    costs.append(float(np.sum(residual(trial, upto) ** 2)))
                trial[i] = _GRID[int(np.argmin(costs))]
            from scipy.optimize import least_squares

            fit = least_squares(residual, trial, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
            cand = np.where(revolute, np.mod(fit.x + math.pi, 2 * math.pi) - math.pi, fit.x)
            cand[np.abs(cand) < 1e-9] = 0.0
            if np.abs(residual(cand)).max() < 0.5 * base:
                offset, how = cand, "detected"
                blind = []
                for i in np.flatnonzero(revolute):
                    probe = offset.copy()
                    probe[i] += 0.5
                    if np.abs(residual(probe) - residual(offset)).max() < ANCHOR_TOL:
                        blind.append(jmap.pairs[i][0])
                if blind:
                    unobservable = blind
    else:
        offset, how = np.asarray(given, dtype=float), "given"
    anchors_err = coms_err = 0.0
    axes_bad = []
    for q, (anchors, axes, coms, _) in zip(postures, targets, strict=True):
        a, ax, c = kin.mujoco(q + offset)
        anchors_err = max(anchors_err, float(np.linalg.norm(a - anchors, axis=1).max()))
        coms_err = max(coms_err, float(np.linalg.norm(c - coms, axis=1).max()))
        cos = np.einsum("ij,ij->i", ax, axes / np.linalg.norm(axes, axis=1, keepdims=True))
        axes_bad.extend(int(i) for i in np.flatnonzero(cos < 0.999))
    if axes_bad:
        i = min(axes_bad)
        a, b = jmap.pairs[i]
        raise InvalidParameterError(
            f"the chains differ: the axis of robot joint {a!r} and of MuJoCo joint {b!r} point "
            "different ways at the same posture"
            + (" (with the joint offsets found)" if how == "detected" else "")
            + "; check the joint mapping (--joint-map) and the offsets (--joint-offset)."
        )
    if anchors_err > 10 * ANCHOR_TOL:
        raise InvalidParameterError(
            f"the chains differ: at the same joint angles the two models' joints are up to "
            f"{anchors_err:.3g} m apart (the kinematics are not the same arm's"
            + ("" if how != "none" else ", and no constant joint offset explains it")
            + "); check the joint mapping (--joint-map) and give the offsets with --joint-offset."
        )
    notes = list(jmap.notes)
    if how != "none":
        stated = ", ".join(
            f"{a} {o:+.4g}" for (a, _), o in zip(jmap.pairs, offset, strict=True) if o != 0
        )
        notes.append(f"joint zero offsets {how} (q_mujoco = q + offset): {stated or 'none'}")
    if unobservable:
        notes.append(
            "the zero offsets of " + ", ".join(unobservable) + " cannot be detected (turning "
            "them moves no joint and no mass off their axis): give them with --joint-offset if "
            "the models' zeros differ there"
        )
    ratio = kin.mass_mj / np.maximum(targets[0][3], 1e-300)
    return dataclasses.replace(
        jmap,
        offset=offset,
        offset_how=how,
        anchor_error=anchors_err,
        com_error=coms_err,
        mass_ratio=ratio,
        notes=tuple(notes),
    )


def check_zero_posture(jmap: JointMap) -> str:
    """One line on how the two models' zero postures agree."""
    return (
        f"zero posture: joints within {jmap.anchor_error:.2g} m, subtree centres of mass within "
        f"{jmap.com_error:.2g} m; moved masses {np.min(jmap.mass_ratio):.3g}–"
        f"{np.max(jmap.mass_ratio):.3g} × the robot's"
    )
