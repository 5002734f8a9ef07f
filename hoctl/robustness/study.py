"""A robustness study: each controller of a scenario on N sampled plants that differ from the
model the controller believes, and how often, and by how much, it holds up.

A :class:`PlantDistribution` draws N plant variations reproducibly from a seed (a Latin hypercube
over the unit cube, mapped to each parameter's range): the bodies' masses and inertias (one
relative factor per body), a payload at the tool, the disturbance's amplitude, the initial error,
each joint's friction and rotor inertia.
The controller is built on the scenario's robot (what it believes) and runs on each sampled plant
(``robot.perturbed(...)``), as a single run on the compiled loop. Per sample and controller the
study keeps the RMS and late errors, the torque's variation and peak, the saturated share and a
success flag (no divergence, no limit violation, late error below ``success_bound``); any sample
re-runs alone with :func:`run_sample` (CLI: ``hoctl simulate --plant-sample STUDY.json:K``).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import HoctlError, InvalidParameterError
from hoctl.robustness.outcomes import (
    OUTCOMES,
    PRISMATIC_PER_RAD,
    _late_score,
    _outcome,
    _p95,
    initial_error_for,
)

__all__ = [
    "OUTCOMES",
    "PlantDistribution",
    "StudyResult",
    "check_sample",
    "load_study",
    "plant_sample",
    "run_sample",
    "study",
]


def _range(value, what: str, limit: float = 1e6) -> tuple[float, float]:
    try:
        lo, hi = (float(value), float(value)) if np.ndim(value) == 0 else map(float, value)
    except (TypeError, ValueError, OverflowError):
        raise InvalidParameterError(
            f"{what} must be a number or a range (lo, hi), got {value!r}."
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise InvalidParameterError(f"{what} must be a number or a range (lo, hi), got {value!r}.")
    if max(abs(lo), abs(hi)) > limit:
        raise InvalidParameterError(f"{what} must be within ±{limit:g}, got {value!r}.")
    return lo, hi


@dataclass(frozen=True)
class PlantDistribution:
    """How the sampled plants differ from the scenario's robot (uniform in each range).

    Attributes:
        mass: Relative spread of each body's mass and inertia: a factor in ``[1 − mass, 1 +
            mass]`` per body (one per joint).
        payload: Range of the payload at the tool [kg].
        disturbance: Range of a factor on the scenario's disturbance amplitude.
        initial_error: Range of ``q(0) − q_d(0)`` [rad or m], the same on every joint.
        friction: Relative spread of each joint's friction (one factor in ``[1 − friction,
            1 + friction]`` per joint on both its viscous damping and its Coulomb friction; a
            frictionless plant stays frictionless).
        armature: Relative spread of each joint's rotor inertia (one factor per joint).
    """

    mass: float = 0.2
    payload: Any = (0.0, 2.0)
    disturbance: Any = (0.5, 1.5)
    initial_error: Any = (0.03, 0.15)
    friction: float = 0.3
    armature: float = 0.3

    def __post_init__(self) -> None:
        for what in ("mass", "friction", "armature"):
            v = getattr(self, what)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and 0 <= v < 1):
                raise InvalidParameterError(f"{what} spread must be in [0, 1), got {v!r}.")
        if _range(self.payload, "payload", 1e4)[0] < 0:
            raise InvalidParameterError("payload must be >= 0 [kg].")
        _range(self.disturbance, "disturbance")
        _range(self.initial_error, "initial_error", 10.0)

    def sample(self, n_joints: int, n: int, seed: int) -> list[dict]:
        """``n`` plant variations, the same for the same seed (Latin hypercube sampling)."""
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=3 * n_joints + 3, seed=np.random.default_rng(seed)).random(n)
        pl, dl, el = (
            _range(self.payload, "payload", 1e4),
            _range(self.disturbance, "disturbance"),
            _range(self.initial_error, "initial_error", 10.0),
        )
        out = []
        for k, row in enumerate(u):
            out.append(
                {
                    "index": k,
                    "mass_scale": [float(1 + self.mass * (2 * x - 1)) for x in row[:n_joints]],
                    "payload": float(pl[0] + (pl[1] - pl[0]) * row[n_joints]),
                    "disturbance_scale": float(dl[0] + (dl[1] - dl[0]) * row[n_joints + 1]),
                    "initial_error": float(el[0] + (el[1] - el[0]) * row[n_joints + 2]),
                    "friction_scale": [
                        float(1 + self.friction * (2 * x - 1))
                        for x in row[n_joints + 3 : 2 * n_joints + 3]
                    ],
                    "armature_scale": [
                        float(1 + self.armature * (2 * x - 1)) for x in row[2 * n_joints + 3 :]
                    ],
                }
            )
        return out


def _disturbance(scenario, robot, scale: float):
    from hoctl.sim import SinusoidDisturbance, paper_disturbance

    d = scenario.disturbance_for(robot)
    if d is None:
        return None
    if isinstance(d, str) and d == "paper":
        d = paper_disturbance(robot.nv)
    if not isinstance(d, SinusoidDisturbance):
        raise HoctlError(f"a robustness study scales sinusoidal disturbances, not {d!r}.")
    return SinusoidDisturbance(d.amplitude * scale, d.omega, d.phase, n=robot.nv)


def run_sample(scenario, controller, sample: dict, robot=None, **simulate_options):
    """One sample of a study, alone: ``controller`` (a name, built on the scenario's robot, or a
    controller) on the sampled plant. Returns the :class:`~hoctl.sim.SimResult`."""
    robot = scenario.load_robot() if robot is None else robot
    ctrl = scenario.controller(controller, robot) if isinstance(controller, str) else controller
    reference = scenario.build_reference(robot)  # built once per robot (IK)
    error = initial_error_for(robot, reference(0.0)[0], sample["initial_error"])
    sc = scenario.replace(initial_error=error)
    meta = {"scenario": sc.describe(), "plant_sample": sample}
    if scenario.plant.kind == "mujoco":  # the MuJoCo model perturbed as hoctl's would be
        plant = scenario.make_plant(robot).perturbed(
            mass_scale=sample["mass_scale"], payload=sample["payload"],
            armature_scale=sample.get("armature_scale", 1.0),
            friction_scale=sample.get("friction_scale", 1.0),
        )  # fmt: skip
        return sc.run(
            ctrl, plant, reference=reference,
            disturbance=_disturbance(scenario, robot, sample["disturbance_scale"]), meta=meta,
            **simulate_options,
        )  # fmt: skip
    plant = robot.perturbed(
        mass_scale=sample["mass_scale"], payload=sample["payload"],
        armature_scale=sample.get("armature_scale", 1.0),
    )  # fmt: skip
    return sc.run(
        ctrl, plant, reference=reference,
        disturbance=_disturbance(scenario, plant, sample["disturbance_scale"]),
        friction=_friction(scenario, robot, sample.get("friction_scale", 1.0)),
        meta=meta, **simulate_options,
    )  # fmt: skip


def _friction(scenario, robot, scale):
    """The scenario's friction on ``robot``, each joint's coefficients × ``scale``."""
    from hoctl.sim import Friction

    fr = scenario.plant_friction(robot)
    if fr is None:
        return "none"
    scale = np.broadcast_to(np.asarray(scale, dtype=float), fr.damping.shape)
    return Friction(
        model=fr.model, damping=fr.damping * scale, coulomb=fr.coulomb * scale,
        velocity_scale=fr.velocity_scale,
    )  # fmt: skip


def _plant_text(plant: dict | None) -> str:
    """The study's plant in words."""
    if not plant or plant.get("type", "pinocchio") == "pinocchio":
        return "hoctl's Pinocchio plant"
    src = plant.get("mjcf") or "the robot's URDF"
    return (
        f"MuJoCo's model of {src} (each sample's masses, payload, friction and rotor inertias "
        "applied to it)"
    )


def run_job(scenario, name: str, samples: list[dict], late: float, bound: float) -> list[dict]:
    """One job of a study: controller ``name`` (built once) on each of ``samples``; their
    outcomes."""
    robot = scenario.load_robot()
    controller = scenario.controller(name, robot)
    return [_outcome(run_sample(scenario, controller, smp, robot), late, bound) for smp in samples]


@dataclass
class StudyResult:
    """A robustness study.

    Attributes:
        scenario: The scenario's description. controllers: Their names. samples: The plant
        variations. outcomes: Per controller, per sample, the values of :data:`OUTCOMES` and
        ``success``. seed, success_bound [rad], late_start [s]: The study's settings.
    """

    scenario: dict
    controllers: list[str]
    samples: list[dict]
    outcomes: dict[str, list[dict]]
    seed: int
    success_bound: float
    late_start: float
    distribution: dict = field(default_factory=dict)
    scenario_args: list = field(default_factory=list)

    def summary(self) -> dict[str, dict]:
        """Per controller: success rate, medians and 95th percentiles, the worst sample."""
        out = {}
        for name in self.controllers:
            rows = self.outcomes[name]
            success = sum(r["success"] for r in rows)
            late = np.array([r["max_error_late"] for r in rows])
            score = np.array([_late_score(r) for r in rows])
            worst = int(np.argmax(np.where(np.isfinite(score), score, np.inf)))
            keys = ["rmse", "max_error_late", "tv_rate_late", "peak_torque"]
            if all("max_error_late_m" in r for r in rows):
                keys += ["rmse_m", "max_error_late_m", "tv_rate_late_m", "peak_force"]
            out[name] = {
                "success": success,
                "n": len(rows),
                **{f"median_{k}": float(np.median([r[k] for r in rows])) for k in keys},
                "p95_max_error_late": _p95(late),
                "median_late_score": float(np.median(score)),
                "worst": worst,
                "saturated_plants": sum(r.get("saturated", 0.0) > 0 for r in rows),
                "median_saturated": float(np.median([r.get("saturated", 0.0) for r in rows])),
            }
            if "max_error_late_m" in keys:
                out[name]["p95_max_error_late_m"] = _p95(
                    np.array([r["max_error_late_m"] for r in rows])
                )
        return out

    def ranking(self, summary: dict | None = None) -> list[str]:
        """The controllers by success count, then median late error (best first)."""
        summ = self.summary() if summary is None else summary
        return sorted(
            self.controllers,
            key=lambda c: (-summ[c]["success"], summ[c]["median_late_score"]),
        )

    def ranking_table(self, summary: dict | None = None) -> str:
        """The Markdown table of the controllers, ranked: success, medians, 95th percentile of
        the late error, the worst sample."""
        summ = self.summary() if summary is None else summary
        both = all("median_max_error_late_m" in v for v in summ.values())
        rev = " (revolute joints)" if both else ""
        extra = " median late max [m] | 95th pct late max [m] | median peak f [N] |" if both else ""
        lines = [
            f"| controller | success | median RMSE [rad] | median late max [rad]{rev} | 95th "
            "pct late max [rad] | median TV [N·m/s] | median peak τ [N·m] |"
            f"{extra} at the effort limit | worst sample |",
            "|---|---:|---:|---:|---:|---:|---:|" + ("---:|" * 3 if both else "") + "---:|---:|",
        ]
        for c in self.ranking(summ):
            s = summ[c]
            more = (
                f" {s['median_max_error_late_m']:.3g} | {s['p95_max_error_late_m']:.3g} | "
                f"{s['median_peak_force']:.3g} |"
                if both
                else ""
            )
            lines.append(
                f"| {c} | {s['success']}/{s['n']} | {s['median_rmse']:.3g} | "
                f"{s['median_max_error_late']:.3g} | {s['p95_max_error_late']:.3g} | "
                f"{s['median_tv_rate_late']:.3g} | {s['median_peak_torque']:.3g} |{more} "
                f"{s['saturated_plants']}/{s['n']} plants | {s['worst']} |"
            )
        return "\n".join(lines)

    def report(self, path: str = "STUDY.json", scenario_flags: str = "") -> str:
        """A Markdown report ranking the controllers by success rate, then median late error;
        ``scenario_flags``: the command-line flags that rebuild the scenario (for the commands
        that re-run a sample)."""
        summ = self.summary()
        order = self.ranking(summ)
        prismatic = any("max_error_late_m" in r for rows in self.outcomes.values() for r in rows)
        k = PRISMATIC_PER_RAD
        prismatic_note = (
            f" (on a prismatic joint the initial error is × {k:g} m/rad, in m)" if prismatic else ""
        )
        bound_m = f" ({self.success_bound * k:g} m on a prismatic joint)" if prismatic else ""
        applies = self.distribution.get("applies")
        lines = [
            f"# Robustness study: {len(self.samples)} plants, seed {self.seed}",
            "",
            f"Plants: {_describe(self.distribution, prismatic_note)}. Success: no divergence, "
            f"no limit violation and max |e| ≤ {self.success_bound:g} rad{bound_m} for t ≥ "
            f"{self.late_start:g} s.",
            "",
            f"Simulated on: {_plant_text(self.scenario.get('plant'))}.",
            "",
            self.ranking_table(summ),
        ]
        limited = [c for c in order if summ[c]["saturated_plants"]]
        if limited:
            each = "; ".join(
                f"{c} reaches its effort limit on {summ[c]['saturated_plants']} of "
                f"{summ[c]['n']} plants (a median {100 * summ[c]['median_saturated']:.3g} % of "
                "the control steps on its most saturated joint)"
                for c in limited
            )
            lines += ["", f"Saturation: {each}. On those plants the errors are a saturated "
                      "loop's, not the law's alone."]  # fmt: skip
        lines += ["", "Worst samples, each re-run alone by its command:", ""]
        for c in order:
            w = summ[c]["worst"]
            smp = self.samples[w]
            lines.append(
                f"- {c}, sample {w} (payload {smp['payload']:.3g} kg, disturbance "
                f"×{smp['disturbance_scale']:.3g}, initial error {smp['initial_error']:.3g} rad, "
                f"masses ×{', '.join(f'{m:.3g}' for m in smp['mass_scale'])}"
                f"{_scales(smp, 'friction_scale', 'friction', applies)}"
                f"{_scales(smp, 'armature_scale', 'rotor inertias', applies)}): late max "
                f"{self.outcomes[c][w]['max_error_late']:.3g} rad"
                f"{_metres(self.outcomes[c][w])} — `hoctl simulate "
                f"{scenario_flags + ' ' if scenario_flags else ''}--plant-sample {path}:{w} "
                f"--controller {c}`"
            )
        return "\n".join(lines) + "\n"

    def write(self, folder: str | os.PathLike, scenario_flags: str = "") -> dict[str, Path]:
        """The study's files in ``folder`` (each written atomically): ``study.json``,
        ``report.md``, and with matplotlib the box plots ``study.png`` and ``report.html`` (the
        report with the figure inlined).

        Args:
            folder: The output folder (created if missing).
            scenario_flags: As for :meth:`report`.

        Returns:
            The paths by kind: ``study``, ``report``, and ``figure``, ``html``.
        """
        from hoctl._io import make_folder, write_text

        folder = make_folder(folder)
        path = self.save(folder / "study.json")
        text = self.report(str(path), scenario_flags)
        files = {"study": path, "report": write_text(folder / "report.md", text)}
        try:
            import matplotlib  # noqa: F401
        except ImportError:  # the figures need hoctl[viz]
            return files
        from hoctl.robustness.report import plot_study, study_html

        plot_study(self, folder / "study.png")
        files["figure"] = folder / "study.png"
        files["html"] = write_text(folder / "report.html", study_html(self, text, files["figure"]))
        return files

    def save(self, path: str | os.PathLike) -> Path:
        """The study as JSON (written atomically); :func:`load_study` reads it back."""
        from hoctl._io import jsonable, write_text

        return write_text(Path(path), json.dumps(jsonable(asdict(self)), indent=1))


def _scales(sample: dict, key: str, what: str, applies: dict | None = None) -> str:
    """``", friction ×0.8–1.2"`` (the range of a sample's per-joint factors), or nothing (none
    sampled, or the arm has none of it: ``applies``)."""
    v = sample.get(key)
    if not v or not (applies or {}).get(key.removesuffix("_scale"), True):
        return ""
    return f", {what} ×{min(v):.3g}–{max(v):.3g}"


def _metres(row: dict) -> str:
    m = row.get("max_error_late_m")
    return "" if m is None else f", {m:.3g} m on the prismatic joints"


def _describe(d: dict, prismatic_note: str = "") -> str:
    if not d:
        return "as sampled"

    def rng(v, unit=""):
        lo, hi = (v, v) if np.ndim(v) == 0 else v
        return f"{lo:g}{unit}" if lo == hi else f"{lo:g}–{hi:g}{unit}"

    applies = d.get("applies") or {"friction": True, "armature": True}
    friction = (
        f"joint friction ±{100 * d.get('friction', 0):g} %"
        if applies.get("friction", True)
        else "no joint friction (the model has none)"
    )
    armature = (
        f"rotor inertias ±{100 * d.get('armature', 0):g} %"
        if applies.get("armature", True)
        else "no rotor inertias (the model has none)"
    )
    return (
        f"masses and inertias ±{100 * d['mass']:g} % per body, payload {rng(d['payload'], ' kg')}"
        f", disturbance ×{rng(d['disturbance'])}, initial error "
        f"{rng(d['initial_error'], ' rad')}{prismatic_note}, {friction}, {armature} (Latin "
        "hypercube)"
    )


def load_study(path: str | os.PathLike) -> StudyResult:
    """A study saved by :meth:`StudyResult.save`."""
    from hoctl._io import read_json

    data = read_json(Path(path), "robustness study")
    try:
        return StudyResult(**data)
    except TypeError as exc:
        raise HoctlError(f"'{path}' is not a hoctl robustness study ({exc}).") from None


def plant_sample(spec: str) -> dict:
    """The sample ``K`` of ``STUDY.json:K``."""
    path, sep, index = str(spec).rpartition(":")
    if not sep or not index.isdigit():
        raise InvalidParameterError(f"--plant-sample needs STUDY.json:INDEX, got {spec!r}.")
    st = load_study(path)
    if not isinstance(st.samples, list):
        raise HoctlError(f"'{path}' is not a hoctl robustness study (its samples are not a list).")
    k = int(index)
    if not k < len(st.samples):
        raise InvalidParameterError(
            f"'{path}' has {len(st.samples)} samples (0 to {len(st.samples) - 1}), not {k}."
        )
    return check_sample(st.samples[k], f"'{path}' sample {k}")


#: A sample's per-joint factors and its scalars, as :meth:`PlantDistribution.sample` writes them.
_SAMPLE_LISTS = ("mass_scale", "friction_scale", "armature_scale")
_SAMPLE_NUMBERS = ("payload", "disturbance_scale", "initial_error")


def check_sample(sample, where: str) -> dict:
    """A plant sample read from a file, checked: a table with finite positive factors per joint
    and finite scalars (a payload ≥ 0)."""
    if not isinstance(sample, dict):
        raise HoctlError(f"{where} is not a table of plant values; was the study edited?")
    missing = [k for k in ("mass_scale", *_SAMPLE_NUMBERS) if k not in sample]
    if missing:
        raise HoctlError(f"{where} lacks {', '.join(missing)}; was the study edited?")

    def finite(v) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(float(v))

    for key in _SAMPLE_LISTS:
        if key not in sample:
            continue
        values = sample[key]
        if not (isinstance(values, list) and values and all(finite(v) and v > 0 for v in values)):
            raise HoctlError(f"{where}: {key} must be a list of numbers > 0, got {values!r}.")
    for key in _SAMPLE_NUMBERS:
        if not finite(sample[key]):
            raise HoctlError(f"{where}: {key} must be a number, got {sample[key]!r}.")
    if sample["payload"] < 0 or abs(sample["initial_error"]) > 10 or sample["payload"] > 1e4:
        raise HoctlError(f"{where}: its payload or initial error is out of range.")
    return sample


def study(
    scenario,
    *,
    controllers=None,
    n: int = 200,
    seed: int = 0,
    distribution: PlantDistribution | None = None,
    success_bound: float = 1e-2,
    progress=None,
    backend: str = "serial",
    workers: int | None = None,
    address: str | None = None,
) -> StudyResult:
    """Run each controller on ``n`` sampled plants.

    Args:
        scenario: A :class:`~hoctl.Scenario` (its robot is what the controllers believe).
        controllers: Names (default: the scenario's).
        n: Number of plants.
        seed: Seed of the sampling (the same seed, the same plants and results).
        distribution: The :class:`PlantDistribution` (default: ±20 % masses, 0–2 kg payload,
            0.5–1.5× disturbance, 0.03–0.15 rad initial error).
        success_bound: Late error bound of a success [rad].
        progress: Optional ``progress(message)``.
        backend: ``"serial"`` (this process), ``"process"`` (a local pool) or ``"ray"``
            (:mod:`hoctl.robustness.backends`); every backend gives the same numbers.
        workers: Processes of the ``"process"`` backend (default: one per CPU).
        address: The Ray cluster to join (default: a local instance for the study).

    Returns:
        The :class:`StudyResult`.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InvalidParameterError(f"n must be a whole number >= 1, got {n!r}.")
    names = list(controllers or scenario.controllers)
    from hoctl.controllers.registry import check_known

    check_known(names)
    dist = distribution or PlantDistribution()
    robot = scenario.load_robot()
    samples = dist.sample(robot.nv, n, seed)
    late = scenario.late_window()
    from hoctl.robustness.backends import CHUNK, run_jobs

    jobs, owners = [], []
    for name in names:
        for k in range(0, n, CHUNK):
            jobs.append((scenario, name, samples[k : k + CHUNK], late, float(success_bound)))
            owners.append(name)
    parts = run_jobs(
        run_job, jobs, backend, workers=workers, address=address, progress=progress,
        started=f"{len(names)} controllers × {n} plants, {len(jobs)} jobs on {backend}",
    )  # fmt: skip
    outcomes: dict[str, list[dict]] = {name: [] for name in names}
    for name, part in zip(owners, parts, strict=False):
        outcomes[name].extend(part)
    described = asdict(dist)
    described["applies"] = {  # spreads of what the arm does not have change nothing: not said
        "friction": scenario.plant_friction(robot) is not None,
        "armature": bool(np.any(np.asarray(robot.armature) > 0)),
    }
    return StudyResult(
        scenario=scenario.describe(), controllers=names, samples=samples, outcomes=outcomes,
        seed=int(seed), success_bound=float(success_bound), late_start=late,
        distribution=described,
    )  # fmt: skip
