"""The MuJoCo plant: hoctl's loop stepping MuJoCo instead of Pinocchio.

Torques enter MuJoCo as generalised forces (``qfrc_applied``) with its actuation disabled, so the
model's own actuators (an MJCF's position servos) never act: zero torque leaves MuJoCo's passive
motion only — gravity, joint damping, ``frictionloss``, springs, gravity compensation the MJCF
states — and the joint limits MuJoCo enforces as constraints. Contacts are off unless asked for.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError, ShapeError
from hoctl.robot import Robot
from hoctl.sim.mujoco import MUJOCO_INTEGRATORS
from hoctl.sim.mujoco.build import TINY_INERTIA as TINY
from hoctl.sim.mujoco.build import from_mjcf, from_robot, require_mujoco
from hoctl.sim.mujoco.mapping import (
    check_zero_posture,
    fit_offsets,
    map_joints,
    parse_joint_map,
    parse_joint_offset,
)
from hoctl.sim.plant import RobotPlant

__all__ = ["MUJOCO_INTEGRATORS", "MujocoPlant"]


def _contiguous(idx: np.ndarray) -> bool:
    """Whether the addresses are one increasing run (``a, a+1, ...``): a slice serves them."""
    return bool(idx.size) and bool(np.all(np.diff(idx) == 1))


class MujocoPlant(RobotPlant):
    """A robot arm simulated by MuJoCo, from the robot's own URDF or from an MJCF file.

    Args:
        robot: The :class:`~hoctl.Robot` the controller is designed on: its joints (names,
            order, types) and effort limits are the plant's coordinates and limits.
        mjcf: An MJCF file of the same arm (somebody else's model: its masses, armature,
            damping, friction), or ``None``: MuJoCo reads ``robot``'s URDF.
        joint_map: ``{robot joint: MuJoCo joint}`` or ``"a=b,c=d"``; default: by name, else by
            order when the chains match.
        joint_offset: ``q_mujoco − q`` per joint [rad or m]: ``"auto"`` (default: detected from
            the two models' zero postures), a number, ``(n,)`` values, ``{joint: value}`` or
            ``"none"``.
        contacts: Let MuJoCo compute contacts (self-collision of the arm); default off.
        integrator: MuJoCo's integrator: ``"rk4"`` (default), ``"implicitfast"``,
            ``"implicit"`` or ``"euler"``.
        timestep: MuJoCo's step [s]; default: hoctl's plant step ``dt`` (a given timestep must
            divide it).
        friction: For a plant from the URDF: the joint friction handed to MuJoCo (``"urdf"``
            default: the URDF's damping and Coulomb friction, the latter as ``frictionloss``;
            ``"none"``; or a :class:`~hoctl.sim.Friction` for its coefficients). An MJCF has its
            own, and refuses this.
    """

    batched = True

    def __init__(
        self,
        robot: Robot,
        mjcf: str | None = None,
        *,
        joint_map: Any = None,
        joint_offset: Any = "auto",
        contacts: bool = False,
        integrator: str = "rk4",
        timestep: float | None = None,
        friction: Any = "urdf",
    ) -> None:
        mujoco = require_mujoco()
        from hoctl.robot.loader import GRIPPER_PATTERN

        if not isinstance(robot, Robot):
            raise InvalidParameterError(
                f"MujocoPlant needs the hoctl.Robot the controller is designed on, got "
                f"{type(robot).__name__}; load one with hoctl.load_robot(...)."
            )
        if integrator not in MUJOCO_INTEGRATORS:
            raise InvalidParameterError(
                f"MuJoCo's integrator must be one of {', '.join(MUJOCO_INTEGRATORS)}, got "
                f"{integrator!r}."
            )
        if timestep is not None:
            timestep = float(timestep)
            if not (math.isfinite(timestep) and timestep > 0):
                raise InvalidParameterError(f"MuJoCo's timestep must be > 0, got {timestep!r}.")
        self.robot = robot
        self.mujoco = mujoco
        self.contacts = bool(contacts)
        self.integrator_name = integrator
        self.timestep = timestep
        if mjcf is None:
            built = from_robot(robot, self.contacts)
        else:
            if not (isinstance(friction, str) and friction == "urdf"):
                raise InvalidParameterError(
                    "an MJCF model has its own joint friction: the MuJoCo plant of an MJCF file "
                    "takes no friction option (edit the MJCF's damping and frictionloss)."
                )
            built = from_mjcf(mjcf)
        spec = built.spec
        jmap = map_joints(spec, robot, parse_joint_map(joint_map), GRIPPER_PATTERN)
        self.friction = None
        if built.source == "urdf":
            self.friction = self._hand_over(spec, jmap, friction)
        opt = spec.option
        opt.integrator = {
            "euler": mujoco.mjtIntegrator.mjINT_EULER,
            "rk4": mujoco.mjtIntegrator.mjINT_RK4,
            "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
            "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
        }[integrator]
        flags = int(opt.disableflags) | int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
        if not self.contacts:
            flags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        opt.disableflags = flags
        try:
            model = spec.compile()
        except Exception as exc:
            raise InvalidParameterError(
                f"MuJoCo cannot compile the plant's model: {' '.join(str(exc).split())}"
            ) from None
        jmap = fit_offsets(model, robot, jmap, parse_joint_offset(joint_offset, robot))
        self.model, self.built, self.joint_map, self._spec = model, built, jmap, spec
        ids = np.array([model.joint(b).id for _, b in jmap.pairs])
        self._qadr = np.asarray(model.jnt_qposadr[ids], dtype=np.intp)
        self._dof = np.asarray(model.jnt_dofadr[ids], dtype=np.intp)
        self._offset = jmap.offset.copy()
        lo = np.where(model.jnt_limited[ids] > 0, model.jnt_range[ids, 0], -np.inf) - self._offset
        hi = np.where(model.jnt_limited[ids] > 0, model.jnt_range[ids, 1], np.inf) - self._offset
        self._limits = np.vstack([lo, hi])
        self._limits.setflags(write=False)
        self.notes = [*built.notes, *jmap.notes, check_zero_posture(jmap)]
        gravcomp = [model.body(b).name for b in range(model.nbody) if model.body_gravcomp[b] > 0]
        if gravcomp:
            self.notes.append(
                "the MJCF's gravity compensation acts on bodies " + ", ".join(gravcomp)
            )
        self.actuator_force_at_zero = self._zero_torque_force()
        self.inertia_ratio = self._inertia_ratio()
        if built.source == "mjcf":
            self._note_inertia(model)
        self._datas: list[Any] = []
        self._sub = 1
        self._dt = None
        self._batched = False

    # -------------------------------------------------------------- building
    def _hand_over(self, spec, jmap, friction):
        """Set the URDF plant's armature, damping, frictionloss and gravity from hoctl's
        robot; return the friction handed over (or ``None``)."""
        from hoctl.sim.friction import as_friction

        fr = as_friction(friction, self.robot)
        arm = np.asarray(self.robot.armature, dtype=float)
        joints = {j.name: j for j in spec.joints}
        for i, (_, b) in enumerate(jmap.pairs):
            j = joints[b]
            j.armature = float(arm[i])
            b_i = 0.0 if fr is None else float(fr.damping[i])
            if np.ndim(j.damping):  # MuJoCo 4: damping [b, higher-order terms]
                damping = np.zeros(np.shape(j.damping))
                damping[0] = b_i
                j.damping = damping
            else:
                j.damping = b_i
            j.frictionloss = 0.0 if fr is None else float(fr.coulomb[i])
        spec.option.gravity = np.asarray(self.robot.gravity_vector, dtype=float)
        return fr

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo's joint-space inertia ``(n, n)`` [kg·m²] at ``q`` (robot coordinates),
        armature included, over the robot's joints."""
        mj = self.mujoco
        d = mj.MjData(self.model)
        d.qpos[self._qadr] = np.asarray(q, dtype=float) + self._offset
        mj.mj_forward(self.model, d)
        full = np.zeros((self.model.nv, self.model.nv))
        try:
            mj.mj_fullM(self.model, d, full)  # MuJoCo 4
        except TypeError:
            mj.mj_fullM(self.model, full, d.qM)  # MuJoCo 3
        return full[np.ix_(self._dof, self._dof)]

    def _inertia_ratio(self) -> np.ndarray:
        """``(n,)`` MuJoCo's diagonal inertia over the robot's at the zero posture (clipped into
        the limits)."""
        lo, hi = self.robot.position_limits
        q = np.clip(np.zeros(self.nv), lo, hi)
        mine = np.diag(self.robot.mass_matrix(q))
        return np.diag(self.mass_matrix(q)) / np.maximum(mine, 1e-300)

    def _note_inertia(self, model) -> None:
        ratio = self.inertia_ratio
        off = [i for i in range(self.nv) if not (0.67 <= ratio[i] <= 1.5)]
        if not off:
            return
        arm = model.dof_armature[self._dof]
        mine = np.asarray(self.robot.armature, dtype=float)
        text = ", ".join(f"{self.joint_names[i]} {ratio[i]:.3g}×" for i in off)
        extra = ""
        unknown = [i for i in off if arm[i] > 2 * mine[i] and arm[i] > 0]
        if unknown:
            extra = (
                "; the MJCF's rotor inertia (armature) is not in the robot's model: "
                + ", ".join(f"{self.joint_names[i]} {arm[i]:g} kg·m²" for i in unknown)
                + " — tell the controller with --armature JOINT=VALUE (Python: "
                "load_robot(..., armature=...))"
            )
        self.notes.append(
            "the MJCF's joint inertia differs from the robot's (diagonal of M at the zero "
            f"posture): {text}{extra}"
        )

    def _zero_torque_force(self) -> float:
        """Largest actuator force [N·m] with zero torque and every control at its range's far
        end (zero when the actuators are bypassed, as they are)."""
        mj = self.mujoco
        d = mj.MjData(self.model)
        if self.model.nu:
            lo, hi = self.model.actuator_ctrlrange[:, 0], self.model.actuator_ctrlrange[:, 1]
            d.ctrl[:] = np.where(self.model.actuator_ctrllimited > 0, hi, 1.0)
            d.ctrl[:] = np.where(np.abs(lo) > np.abs(d.ctrl), lo, d.ctrl)
        mj.mj_forward(self.model, d)
        return float(np.abs(d.qfrc_actuator).max(initial=0.0))

    # -------------------------------------------------------------- variations
    def perturbed(
        self,
        *,
        mass_scale: Any = 1.0,
        payload: float = 0.0,
        armature_scale: Any = 1.0,
        friction_scale: Any = 1.0,
    ) -> MujocoPlant:
        """A copy of this plant with its MuJoCo model changed, as
        :meth:`hoctl.Robot.perturbed` changes hoctl's: each joint's bodies' masses and inertias
        × ``mass_scale`` (one value or ``(n,)``; a joint's bodies: the one it moves and those
        welded to it), a point mass ``payload`` [kg] at the robot's last frame, rotor inertias ×
        ``armature_scale``, damping and ``frictionloss`` × ``friction_scale``."""
        import copy

        n = self.nv
        scales = {}
        for key, value in (("mass_scale", mass_scale), ("armature_scale", armature_scale),
                           ("friction_scale", friction_scale)):  # fmt: skip
            arr = np.broadcast_to(np.asarray(value, dtype=float), (n,))
            if not (np.all(np.isfinite(arr)) and np.all(arr > 0)):
                raise InvalidParameterError(f"{key} must be > 0, got {value!r}.")
            scales[key] = arr
        payload = float(payload)
        if not (math.isfinite(payload) and payload >= 0):
            raise InvalidParameterError(f"payload must be a mass >= 0 [kg], got {payload!r}.")
        spec = self._spec.copy()
        model = self.model
        owner = self._owners()
        bodies = list(spec.bodies)
        by_name = {b.name: b for b in bodies}
        for b in range(1, model.nbody):
            i = owner[b]
            if i < 0:
                continue
            body = by_name[model.body(b).name]
            f = float(scales["mass_scale"][i])
            body.mass = body.mass * f
            body.inertia = np.asarray(body.inertia) * f
            body.fullinertia = np.asarray(body.fullinertia) * f
        joints = {j.name: j for j in spec.joints}
        for i, (_, b) in enumerate(self.joint_map.pairs):
            j = joints[b]
            j.armature = j.armature * float(scales["armature_scale"][i])
            j.damping = np.asarray(j.damping) * float(scales["friction_scale"][i]) if np.ndim(
                j.damping
            ) else j.damping * float(scales["friction_scale"][i])  # fmt: skip
            j.frictionloss = j.frictionloss * float(scales["friction_scale"][i])
        if payload > 0:
            self._add_payload(spec, payload)
        out = copy.copy(self)
        out._spec, out.model = spec, spec.compile()
        out._datas, out._dt = [], None
        out.notes = [*self.notes, "perturbed: " + ", ".join(
            f"{k} {np.round(v, 4).tolist()}" for k, v in scales.items()
        ) + (f", payload {payload:g} kg" if payload else "")]  # fmt: skip
        return out

    def _owners(self) -> np.ndarray:
        """Per MuJoCo body, the robot joint whose body it is (it or a welded ancestor holds
        that joint), or −1 (the base)."""
        model = self.model
        body_joint = {int(model.jnt_bodyid[model.joint(b).id]): i
                      for i, (_, b) in enumerate(self.joint_map.pairs)}  # fmt: skip
        owner = np.full(model.nbody, -1)
        for b in range(1, model.nbody):
            a = b
            while a > 0 and a not in body_joint:
                a = int(model.body_parentid[a])
            owner[b] = body_joint.get(a, -1)
        return owner

    def _add_payload(self, spec, payload: float) -> None:
        """A welded body of mass ``payload`` at the robot's last frame (the place
        :meth:`hoctl.Robot.perturbed` puts it), found at the zero posture."""
        import pinocchio as pin

        mj = self.mujoco
        rm = self.robot.model
        last = rm.njoints - 1
        frames = [f for f in rm.frames if f.parentJoint == last]
        local = frames[-1].placement.translation if frames else np.zeros(3)
        rd = rm.createData()
        q = np.zeros(self.nv)
        pin.forwardKinematics(rm, rd, q)
        world = rd.oMi[last].act(np.asarray(local, dtype=float))
        d = mj.MjData(self.model)
        d.qpos[self._qadr] = q + self._offset
        mj.mj_kinematics(self.model, d)
        jid = self.model.joint(self.joint_map.pairs[-1][1]).id
        b = int(self.model.jnt_bodyid[jid])
        pos = d.xmat[b].reshape(3, 3).T @ (world - d.xpos[b])
        parent = next(x for x in spec.bodies if x.name == self.model.body(b).name)
        child = parent.add_body(name="hoctl_payload")
        child.pos = pos
        child.ipos = [0.0, 0.0, 0.0]
        child.iquat = [1.0, 0.0, 0.0, 0.0]
        child.mass = payload
        child.inertia = [TINY, TINY, TINY]
        child.explicitinertial = True

    # -------------------------------------------------------------- description
    @property
    def label(self) -> str:
        """``"ROBOT (MuJoCo, URDF)"`` or ``"ROBOT (MuJoCo, FILE.xml)"``."""
        src = "URDF" if self.built.source == "urdf" else os.path.basename(self.built.file)
        return f"{self.robot.name} (MuJoCo, {src})"

    @property
    def position_limits(self):
        """The joint limits MuJoCo enforces, in the robot's coordinates (∓inf: none)."""
        return self._limits

    @property
    def integrator(self) -> str:
        return f"mujoco-{self.integrator_name}"

    def describe(self) -> dict[str, Any]:
        mj = self.mujoco
        return {
            "type": "mujoco",
            "name": self.label,
            "integrator": self.integrator,
            "mujoco_version": mj.__version__,
            "source": self.built.source,
            "file": self.built.file,
            "sha256": self.built.sha256,
            "timestep": self.timestep,
            "contacts": self.contacts,
            "joint_limits": "enforced by MuJoCo (constraints)",
            "joint_map": self.joint_map.describe(),
            "friction": self._friction_described(),
            "actuators_bypassed": int(self.model.nu),
            "actuator_force_at_zero": self.actuator_force_at_zero,
            "inertia_ratio": self.inertia_ratio.tolist(),
            "notes": list(self.notes),
        }  # fmt: skip

    def _friction_described(self) -> dict[str, Any] | None:
        """The joint friction MuJoCo applies (its damping and ``frictionloss``), or ``None``."""
        m = self.model
        damping = np.asarray(m.dof_damping[self._dof], dtype=float)
        loss = np.asarray(m.dof_frictionloss[self._dof], dtype=float)
        if not (damping.any() or loss.any()):
            return None
        return {
            "model": "MuJoCo frictionloss (a constraint)",
            "damping": damping.tolist(),
            "coulomb": loss.tolist(),
            "velocity_scale": None,
            "from": "the URDF" if self.built.source == "urdf" else "the MJCF",
        }

    # -------------------------------------------------------------- stepping
    def _prepare(self, dt: float) -> None:
        if self._dt == dt:
            return
        if self.timestep is None:
            self.model.opt.timestep, self._sub = dt, 1
        else:
            sub = round(dt / self.timestep)
            if sub < 1 or abs(sub * self.timestep - dt) > 1e-9 * dt:
                raise InvalidParameterError(
                    f"MuJoCo's timestep {self.timestep:g} s must divide the plant step "
                    f"dt = {dt:g} s."
                )
            self.model.opt.timestep, self._sub = self.timestep, sub
        self._dt = dt

    def reset(self, q0, dq0) -> None:
        q0, dq0 = np.array(q0, dtype=float), np.array(dq0, dtype=float)
        n = self.nv
        if q0.shape[-1] != n or q0.ndim > 2 or dq0.shape != q0.shape:
            raise ShapeError(
                f"the plant has {n} joints: q0 and dq0 must be ({n},) or (B, {n}), got "
                f"{q0.shape} and {dq0.shape}."
            )
        self._batched = q0.ndim == 2
        rows_q, rows_v = q0.reshape(-1, n), dq0.reshape(-1, n)
        mj = self.mujoco
        while len(self._datas) < rows_q.shape[0]:
            self._datas.append(mj.MjData(self.model))
        self._datas = self._datas[: rows_q.shape[0]]
        for d, q, v in zip(self._datas, rows_q, rows_v, strict=True):
            mj.mj_resetData(self.model, d)
            d.qpos[self._qadr] = q + self._offset
            d.qvel[self._dof] = v
            mj.mj_forward(self.model, d)
        self._q, self._dq = q0, dq0
        self._dt = None

    @property
    def state(self):
        return self._q, self._dq

    def set_state(self, q, dq) -> None:
        n = self.nv
        for d, qi, vi in zip(self._datas, np.reshape(q, (-1, n)), np.reshape(dq, (-1, n)),
                             strict=True):  # fmt: skip
            d.qpos[self._qadr] = qi + self._offset
            d.qvel[self._dof] = vi
        self._q, self._dq = np.array(q, dtype=float), np.array(dq, dtype=float)

    def step(self, dt, tau, td, active=None) -> bool:
        self._prepare(dt)
        mj_step, model, sub = self.mujoco.mj_step, self.model, self._sub
        n = self.nv
        force = np.reshape(tau - td[1], (-1, n))  # the disturbance at the step's middle
        if not self._batched:
            d = self._datas[0]
            d.qfrc_applied[self._dof] = force[0]
            for _ in range(sub):
                mj_step(model, d)
            self._q = d.qpos[self._qadr] - self._offset
            self._dq = d.qvel[self._dof].copy()
            return bool(np.isfinite(self._q).all() and np.isfinite(self._dq).all())
        q, dq = self._q.copy(), self._dq.copy()
        for b, d in enumerate(self._datas):
            if active is not None and not active[b]:
                continue
            d.qfrc_applied[self._dof] = force[b]
            for _ in range(sub):
                mj_step(model, d)
            q[b] = d.qpos[self._qadr] - self._offset
            dq[b] = d.qvel[self._dof]
        self._q, self._dq = q, dq
        return True  # the loop tests each run's finiteness itself

    # -------------------------------------------------------------- compiled loop
    def compiled_step(self, w, td, alive, dt, batched):
        """The compiled loop's step: MuJoCo's ``mj_step`` on the torque the loop set in
        ``w[TAU]`` (the disturbance at the step's middle), the state copied back into ``w``."""
        if batched:
            return None
        from hoctl.sim import kernels as kn

        self._prepare(dt)
        mj_step, model, sub, d = self.mujoco.mj_step, self.model, self._sub, self._datas[0]
        qadr, dof, offset = self._qadr, self._dof, self._offset
        q, dq, tau = w[kn.Q, 0], w[kn.DQ, 0], w[kn.TAU, 0]
        qpos, qvel, applied = d.qpos, d.qvel, d.qfrc_applied
        subtract, zeros = np.subtract, np.zeros(self.nv)
        finite = zeros.dot  # x·0 == 0 only for finite x: the cheapest all-finite test
        if _contiguous(qadr) and _contiguous(dof):  # views: no gathering per step
            from hoctl._jit import bound
            from hoctl.sim.mujoco.kernels import state_out, torque_in

            qpos, qvel = qpos[qadr[0] : qadr[-1] + 1], qvel[dof[0] : dof[-1] + 1]
            applied = applied[dof[0] : dof[-1] + 1]
            put = bound(torque_in, tau, td, 1, applied)
            get = bound(state_out, qpos, qvel, offset, q, dq)

            def step(i0, everyone):
                put(tau, td, i0 + 1, applied)
                for _ in range(sub):
                    mj_step(model, d)
                return get(qpos, qvel, offset, q, dq)

            def one_step(i0, everyone):  # MuJoCo's timestep is the plant step
                put(tau, td, i0 + 1, applied)
                mj_step(model, d)
                return get(qpos, qvel, offset, q, dq)

            return one_step if sub == 1 else step
        take = np.take

        def step(i0, everyone):
            applied[dof] = subtract(tau, td[i0 + 1])
            for _ in range(sub):
                mj_step(model, d)
            subtract(take(qpos, qadr), offset, out=q)
            take(qvel, dof, out=dq)
            return finite(q) + finite(dq) == 0.0

        return step

    def __repr__(self) -> str:
        return f"MujocoPlant({self.label!r}, n={self.nv}, integrator={self.integrator!r})"
