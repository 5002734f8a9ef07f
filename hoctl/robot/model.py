"""The :class:`Robot`: one serial arm, its Pinocchio model and its rigid-body dynamics.

Dynamics follow ``M(q) q̈ + C(q, q̇) q̇ + G(q) = τ`` with ``M`` including the rotor inertias
(``model.armature``) on its diagonal. Every method accepts one state ``(n,)`` or a batch ``(B, n)``
and returns the matching shape; batches use Pinocchio's ``ModelPool`` with
``rneaInParallel``/``abaInParallel`` (OpenMP threads), single states the plain calls.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from hoctl.errors import HoctlError, InvalidParameterError, ShapeError
from hoctl.robot import variants
from hoctl.robot._checks import ArgumentChecks
from hoctl.robot.kinematics import Kinematics
from hoctl.robot.sources import RobotDescription

if TYPE_CHECKING:  # pragma: no cover
    import pinocchio as pin

__all__ = ["Robot"]

# Joint models with one configuration and one velocity coordinate (nq = nv = 1).
_SCALAR_JOINTS = (
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelPX",
    "JointModelPY",
    "JointModelPZ",
    "JointModelPrismaticUnaligned",
)


# Errors Pinocchio/eigenpy raise on arguments of the wrong size or type (the lean paths fall back
# to full validation on them, which raises a ShapeError naming the argument).
# (Boost.Python's ArgumentError is a TypeError.)
_PIN_ERRORS = (ValueError, RuntimeError, TypeError, ArithmeticError)


def _default_threads() -> int:
    # One thread: OpenMP's fork-join per call (≈ 20 µs of work for a 50-robot batch) stalls when
    # another process holds a core — measured 5× slower with 2 threads on a 2-core machine running
    # one other job. More threads pay only on an otherwise idle machine: pass n_threads=.
    return 1


class Robot(ArgumentChecks, Kinematics):
    """A fixed-base serial (or tree) arm with ``nq = nv = n`` scalar joints.

    Build one with :func:`hoctl.load_robot`; the constructor wraps an existing ``pin.Model``.
    The model is owned by the robot and treated as immutable: derive variants with
    :meth:`perturbed`, :meth:`with_gravity` or :meth:`with_armature`.

    Args:
        model: A Pinocchio model whose joints are all revolute or prismatic (one coordinate each).
        name: Robot name.
        position_limits: ``(2, n)`` lower/upper position limits [rad or m]; default from the model.
        velocity_limits: ``(n,)`` velocity limits [rad/s or m/s]; default from the model.
        effort_limits: ``(n,)`` effort limits [N·m or N]; default from the model (0 → ``inf``).
        description: Provenance (URDF text, locked joints) for visualisation.
        n_threads: OpenMP threads of the batched calls (default 1; more help only on an idle
            machine, see docs/performance.md).

    Raises:
        InvalidParameterError: The model has a joint hoctl cannot control as a plain coordinate
            (free-flyer, planar, spherical, unbounded revolute with (cos, sin) coordinates).
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str | None = None,
        position_limits: np.ndarray | None = None,
        velocity_limits: np.ndarray | None = None,
        effort_limits: np.ndarray | None = None,
        description: RobotDescription | None = None,
        n_threads: int | None = None,
    ) -> None:
        import pinocchio as pin

        if not isinstance(model, pin.Model):
            raise InvalidParameterError(
                f"Robot() needs a pinocchio.Model, got {type(model).__name__}; "
                "use hoctl.load_robot(...) to load a URDF or a robot name."
            )
        bad = [
            (model.names[j], model.joints[j].shortname())
            for j in range(1, model.njoints)
            if model.joints[j].shortname() not in _SCALAR_JOINTS
        ]
        if bad:
            raise InvalidParameterError(
                f"the model has joints hoctl cannot use as plain coordinates: {bad}. "
                "hoctl controls "
                "fixed-base arms with revolute/prismatic joints: load the URDF with "
                "hoctl.load_robot(...), which rewrites continuous joints and locks the others."
            )
        if model.nv == 0:
            raise InvalidParameterError("the model has no moving joint; nothing to control.")
        self._model = model
        self._data = model.createData()
        self._name = name or model.name or "robot"
        n = model.nv
        self._n = n
        self._zeros = np.zeros(n)
        self._joint_names = tuple(model.names[j] for j in range(1, model.njoints))
        continuous = set((description or RobotDescription()).continuous)
        self._joint_types = tuple(
            "prismatic"
            if model.joints[j].shortname().startswith(("JointModelP", "JointModelPrismatic"))
            else ("continuous" if model.names[j] in continuous else "revolute")
            for j in range(1, model.njoints)
        )

        def _vec(value, default, what, shape):
            arr = np.array(default if value is None else value, dtype=float)
            if arr.shape != shape:
                raise ShapeError(f"{what} must have shape {shape}, got {arr.shape}.")
            arr.setflags(write=False)
            return arr

        self._position_limits = _vec(
            position_limits,
            np.vstack([model.lowerPositionLimit, model.upperPositionLimit]),
            "position_limits",
            (2, n),
        )
        eff = np.array(model.effortLimit, dtype=float)
        eff[eff <= 0] = np.inf
        vel = np.array(model.velocityLimit, dtype=float)
        vel[vel <= 0] = np.inf
        self._velocity_limits = _vec(velocity_limits, vel, "velocity_limits", (n,))
        self._effort_limits = _vec(effort_limits, eff, "effort_limits", (n,))
        self._description = description or RobotDescription()
        self._pin = pin
        self._crba, self._rnea, self._aba = pin.crba, pin.rnea, pin.aba
        self._nle, self._gravity = pin.nonLinearEffects, pin.computeGeneralizedGravity
        self._n_threads = int(n_threads) if n_threads else _default_threads()
        if self._n_threads < 1:
            raise InvalidParameterError(f"n_threads must be >= 1, got {n_threads}.")
        self._pool = None
        self._zeros_cache: dict[tuple[int, int], np.ndarray] = {}

    # ------------------------------------------------------------------ properties
    @property
    def name(self) -> str:
        """Robot name."""
        return self._name

    @property
    def model(self) -> pin.Model:
        """The Pinocchio model (do not modify it: derive a new robot instead)."""
        return self._model

    @property
    def data(self) -> pin.Data:
        """The Pinocchio data used by single-state calls."""
        return self._data

    @property
    def nq(self) -> int:
        """Number of configuration coordinates (equals :attr:`nv`)."""
        return self._n

    @property
    def nv(self) -> int:
        """Number of velocity coordinates (joints)."""
        return self._n

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the controlled joints, in the order of every ``(n,)`` array."""
        return self._joint_names

    @property
    def joint_types(self) -> tuple[str, ...]:
        """``"revolute"`` [rad], ``"continuous"`` [rad, no limits] or ``"prismatic"`` [m], per
        joint."""
        return self._joint_types

    @property
    def position_limits(self) -> np.ndarray:
        """``(2, n)`` lower and upper position limits [rad or m] (±inf for continuous joints)."""
        return self._position_limits

    @property
    def velocity_limits(self) -> np.ndarray:
        """``(n,)`` velocity limits [rad/s or m/s] (inf where the URDF gives none)."""
        return self._velocity_limits

    @property
    def effort_limits(self) -> np.ndarray:
        """``(n,)`` effort limits [N·m or N] (inf where the URDF gives none)."""
        return self._effort_limits

    @property
    def armature(self) -> np.ndarray:
        """``(n,)`` rotor inertias added to the diagonal of M [kg·m² or kg]."""
        return np.array(self._model.armature, dtype=float)

    @property
    def gravity_vector(self) -> np.ndarray:
        """``(3,)`` gravity acceleration in the world frame [m/s²]."""
        return np.array(self._model.gravity.linear, dtype=float)

    @property
    def body_masses(self) -> np.ndarray:
        """``(n,)`` mass carried by each joint's body [kg] (fixed children merged in)."""
        return np.array([self._model.inertias[j].mass for j in range(1, self._model.njoints)])

    @property
    def total_mass(self) -> float:
        """Total moving mass [kg]."""
        return float(self.body_masses.sum())

    @property
    def description(self) -> RobotDescription:
        """Provenance of the robot (URDF text, locked joints)."""
        return self._description

    @property
    def n_threads(self) -> int:
        """Threads used by batched calls."""
        return self._n_threads

    def __repr__(self) -> str:
        return f"Robot({self._name!r}, n={self._n}, joints={list(self._joint_names)})"

    # ------------------------------------------------------------------ batch engine
    def pool(self):
        """Pinocchio's ``ModelPool`` of this robot for its batched (``...InParallel``) calls,
        made on first use."""
        if self._pool is None:
            import pinocchio as pin

            self._pool = pin.ModelPool(self._model, self._n_threads)
        return self._pool

    def _rnea_batch(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        out = np.empty(q.shape)
        c = np.ascontiguousarray
        self._pin.rneaInParallel(self._n_threads, self.pool(), c(q).T, c(v).T, c(a).T, out.T)
        return out

    def _aba_batch(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        out = np.empty(q.shape)
        c = np.ascontiguousarray
        self._pin.abaInParallel(self._n_threads, self.pool(), c(q).T, c(v).T, c(tau).T, out.T)
        return out

    # ------------------------------------------------------------------ unchecked (inner loops)
    def rnea_unchecked(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """RNEA on already-validated float arrays ``(n,)`` or ``(B, n)``, without any checks.

        For inner loops (simulator, controllers): a NaN in one batch row stays in that row.
        """
        if q.ndim == 1:
            return self._rnea(self._model, self._data, q, v, a)
        return self._rnea_batch(q, v, a)

    def aba_unchecked(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """ABA on already-validated float arrays ``(n,)`` or ``(B, n)``, without any checks."""
        if q.ndim == 1:
            return self._aba(self._model, self._data, q, v, tau)
        return self._aba_batch(q, v, tau)

    # ------------------------------------------------------------------ dynamics
    # Each public call first tries a lean path for the common case (1-D float arrays of the right
    # size): Pinocchio checks sizes itself, and NaN/inf inputs are caught from the non-finite
    # result (x·0 is 0 only for finite x). Anything else goes through full validation, which
    # produces the precise error message and handles batches.

    def mass_matrix(self, q: Any) -> np.ndarray:
        """Joint-space inertia matrix M(q), armature included (CRBA).

        Args:
            q: ``(n,)`` or ``(B, n)`` joint positions [rad or m].

        Returns:
            ``(n, n)`` or ``(B, n, n)`` symmetric positive-definite M [kg·m²].
        """
        if type(q) is np.ndarray and q.ndim == 1:
            try:
                if q.dot(self._zeros) == 0.0:
                    return self._crba(self._model, self._data, q)
            except _PIN_ERRORS:
                pass
        q, batched = self._arg(q, "q")
        m, d = self._model, self._data
        if not batched:
            return self._crba(m, d, q)
        out = np.empty((q.shape[0], self._n, self._n))
        for i, qi in enumerate(q):
            out[i] = self._crba(m, d, qi)
        return out

    def coriolis_matrix(self, q: Any, dq: Any) -> np.ndarray:
        """Coriolis/centrifugal matrix C(q, q̇) with Ṁ = C + Cᵀ (Pinocchio's factorisation).

        C is not unique; only C(q, q̇) q̇ is.

        Args:
            q: ``(n,)`` or ``(B, n)`` joint positions [rad or m].
            dq: Joint velocities, same shape as ``q`` [rad/s or m/s].

        Returns:
            ``(n, n)`` or ``(B, n, n)`` matrix [kg·m²/s].
        """
        (q, dq), batched = self._args((q, "q"), (dq, "dq"))
        m, d = self._model, self._data
        coriolis = self._pin.computeCoriolisMatrix
        if not batched:
            return coriolis(m, d, q, dq)
        out = np.empty((q.shape[0], self._n, self._n))
        for i in range(q.shape[0]):
            out[i] = coriolis(m, d, q[i], dq[i])
        return out

    def gravity(self, q: Any) -> np.ndarray:
        """Generalised gravity G(q) = RNEA(q, 0, 0).

        Args:
            q: ``(n,)`` or ``(B, n)`` joint positions [rad or m].

        Returns:
            ``(n,)`` or ``(B, n)`` gravity torques [N·m or N].
        """
        if type(q) is np.ndarray and q.ndim == 1:
            try:
                out = self._gravity(self._model, self._data, q)
            except _PIN_ERRORS:
                pass
            else:
                if out.dot(self._zeros) == 0.0:
                    return out
        q, batched = self._arg(q, "q", batch_finite=False)
        if not batched:
            out = self._gravity(self._model, self._data, q)
            if out.dot(self._zeros) != 0.0:
                raise self._nonfinite("G(q)", (q, "q"))
            return out
        z = self._zeros_batch(q.shape)
        return self._checked_batch(self._rnea_batch(q, z, z), "G(q)", (q, "q"))

    def nonlinear_effects(self, q: Any, dq: Any) -> np.ndarray:
        """Bias torques C(q, q̇) q̇ + G(q) = RNEA(q, q̇, 0).

        Args:
            q: ``(n,)`` or ``(B, n)`` joint positions [rad or m].
            dq: Joint velocities, same shape [rad/s or m/s].

        Returns:
            ``(n,)`` or ``(B, n)`` torques [N·m or N].
        """
        if type(q) is np.ndarray and type(dq) is np.ndarray and q.ndim == 1 and dq.ndim == 1:
            try:
                out = self._nle(self._model, self._data, q, dq)
            except _PIN_ERRORS:
                pass
            else:
                if out.dot(self._zeros) == 0.0:
                    return out
        elif self._is_plain_batch(q, dq):
            out = self._rnea_batch(q, dq, self._zeros_batch(q.shape))
            if math.isfinite(out.sum()):
                return out
        (q, dq), batched = self._args((q, "q"), (dq, "dq"), batch_finite=False)
        if not batched:
            out = self._nle(self._model, self._data, q, dq)
            if out.dot(self._zeros) != 0.0:
                raise self._nonfinite("C(q, dq) dq + G(q)", (q, "q"), (dq, "dq"))
            return out
        out = self._rnea_batch(q, dq, self._zeros_batch(q.shape))
        return self._checked_batch(out, "C(q, dq) dq + G(q)", (q, "q"), (dq, "dq"))

    def inverse_dynamics(self, q: Any, dq: Any, ddq: Any) -> np.ndarray:
        """Joint torques τ = M q̈ + C q̇ + G (RNEA).

        Args:
            q: ``(n,)`` or ``(B, n)`` joint positions [rad or m].
            dq: Joint velocities, same shape [rad/s or m/s].
            ddq: Joint accelerations, same shape [rad/s² or m/s²].

        Returns:
            ``(n,)`` or ``(B, n)`` torques [N·m or N].
        """
        return self._call3(self._rnea, self._rnea_batch, "RNEA", q, dq, ddq, "ddq")

    def forward_dynamics(self, q: Any, dq: Any, tau: Any) -> np.ndarray:
        """Joint accelerations q̈ = M⁻¹(τ − C q̇ − G) (ABA).

        Args:
            q: ``(n,)`` or ``(B, n)`` joint positions [rad or m].
            dq: Joint velocities, same shape [rad/s or m/s].
            tau: Joint torques, same shape [N·m or N].

        Returns:
            ``(n,)`` or ``(B, n)`` accelerations [rad/s² or m/s²].
        """
        return self._call3(self._aba, self._aba_batch, "ABA", q, dq, tau, "tau")

    def _call3(self, single, batch, what: str, q: Any, dq: Any, x: Any, name: str) -> np.ndarray:
        """RNEA or ABA on ``(q, q̇, x)``: the lean path for plain arrays, else full validation."""
        nd = np.ndarray
        if type(q) is nd and type(dq) is nd and type(x) is nd and q.ndim == dq.ndim == x.ndim == 1:
            try:
                out = single(self._model, self._data, q, dq, x)
            except _PIN_ERRORS:
                pass
            else:
                if out.dot(self._zeros) == 0.0:
                    return out
        elif self._is_plain_batch(q, dq, x):
            out = batch(q, dq, x)
            if math.isfinite(out.sum()):
                return out
        pairs = (q, "q"), (dq, "dq"), (x, name)
        (q, dq, x), batched = self._args(*pairs, batch_finite=False)
        if not batched:
            out = single(self._model, self._data, q, dq, x)
            if out.dot(self._zeros) != 0.0:
                raise self._nonfinite(what, *pairs)
            return out
        return self._checked_batch(batch(q, dq, x), what, *pairs)

    # ------------------------------------------------------------------ variants
    def _derive(self, model: pin.Model, name: str | None = None) -> Robot:
        return Robot(
            model,
            name=name or self._name,
            position_limits=self._position_limits,
            velocity_limits=self._velocity_limits,
            effort_limits=self._effort_limits,
            description=self._description,
            n_threads=self._n_threads,
        )

    def with_armature(self, armature: float | Sequence[float] | Mapping[str, float]) -> Robot:
        """A copy with other rotor inertias.

        Args:
            armature: One value for every joint, ``(n,)`` values, or a mapping joint name → value
                (joints not named keep theirs) [kg·m²].
        """
        return self._derive(variants.with_armature(self._model, self._joint_names, armature))

    def with_gravity(self, gravity: float | Sequence[float]) -> Robot:
        """A copy with another gravity: a magnitude along −z [m/s²] or a ``(3,)`` vector."""
        return self._derive(variants.with_gravity(self._model, gravity))

    def perturbed(
        self,
        *,
        mass_scale: float | Sequence[float] = 1.0,
        inertia_scale: float | Sequence[float] | None = None,
        payload: float = 0.0,
        payload_offset: Sequence[float] | None = None,
        armature_scale: float | Sequence[float] = 1.0,
        damping_scale: float | Sequence[float] = 1.0,
        friction_scale: float | Sequence[float] = 1.0,
        mass_std: float = 0.0,
        rng: int | np.random.Generator | None = None,
    ) -> Robot:
        """A copy with changed inertial parameters, for plant/model mismatch.

        Args:
            mass_scale: Factor on each body's mass (one value or ``(n,)``, one per joint's body).
            inertia_scale: Factor on each body's rotational inertia (default: ``mass_scale``).
            payload: Extra point mass on the last body [kg].
            payload_offset: ``(3,)`` payload position in the last joint's frame [m]; default: the
                origin of the last frame attached to that joint (for example the tool link).
            armature_scale: Factor on the rotor inertias (one value or ``(n,)``).
            damping_scale: Factor on the joints' viscous damping (``model.damping``, the URDF's
                ``<dynamics damping>``).
            friction_scale: Factor on the joints' Coulomb friction (``model.friction``).
            mass_std: Relative standard deviation of a random mass factor per body
                (``1 + mass_std·N(0, 1)``, clipped to [0.1, 10]), applied on top of ``mass_scale``.
            rng: Seed or generator for ``mass_std`` (required when ``mass_std > 0``).

        Returns:
            A new :class:`Robot`; this one is unchanged.
        """
        model = variants.perturbed(
            self._model,
            self._joint_names,
            mass_scale=mass_scale,
            inertia_scale=inertia_scale,
            payload=payload,
            payload_offset=payload_offset,
            armature_scale=armature_scale,
            damping_scale=damping_scale,
            friction_scale=friction_scale,
            mass_std=mass_std,
            rng=rng,
        )
        return self._derive(model, name=f"{self._name} (perturbed)")

    def provenance(self) -> dict[str, Any]:
        """Where this robot came from, as plain data (stored in every result's metadata as
        ``robot_source``; :func:`hoctl.robot.load_recorded` loads the robot back from it).

        Returns:
            ``{"name", "origin", "urdf", "sha256", "joints", "locked"}``: the name it was loaded by,
            ``"bundled"``/``"example-robot-data"``/``"urdf"``, the URDF path and its SHA-256, the
            controlled joints and the positions of the locked joints [rad or m].
        """
        d = self._description
        return {
            "name": d.name or self._name,
            "origin": d.origin if d.source else "model",
            "urdf": d.source,
            "sha256": d.sha256,
            "joints": list(self._joint_names),
            "locked": dict(d.locked_values),
        }

    # ------------------------------------------------------------------ geometry
    def visual_model(self):
        """Build the visual ``pin.GeometryModel`` matching this robot (locked joints applied).

        Returns:
            ``(model, geometry_model)``: a Pinocchio model with this robot's joints and the
            visual geometry placed on it.

        Raises:
            InvalidParameterError: The robot was not loaded from a URDF.
        """
        import pinocchio as pin

        desc = self._description
        if desc.xml is None:
            raise InvalidParameterError(
                f"robot '{self._name}' was not loaded from a URDF; it has no visual geometry."
            )
        full = pin.buildModelFromXML(desc.xml)
        from hoctl.robot.meshes import drawn_instead, readable_visuals

        xml = readable_visuals(desc.xml, self._name)
        self._drawn_instead = drawn_instead(xml)
        try:
            geom = pin.buildGeomFromUrdfString(
                full, xml, pin.GeometryType.VISUAL, package_dirs=list(desc.package_dirs)
            )
        except Exception as exc:  # the mesh loader's errors (RuntimeError, ValueError, ...)
            raise HoctlError(
                f"robot '{self._name}': its visual geometry cannot be built "
                f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})."
            ) from exc
        if desc.locked_joints:
            ids = [full.getJointId(n) for n in desc.locked_joints]
            _, geom = pin.buildReducedModel(full, geom, ids, np.array(desc.q_reference))
        return self._model, geom

    def drawn_instead(self) -> dict[str, tuple[str, ...]]:
        """The links the last :meth:`visual_model` draws with something else than their URDF
        visual, by what: ``"inertia"`` (their mesh was not found: the box of their inertia) and
        ``"collision"`` (it cannot be read: their collision geometry)."""
        return dict(getattr(self, "_drawn_instead", {}))
