"""``hoctl robustness``: each controller on N sampled plants; success rates, medians, the worst
sample with the command that re-runs it."""

from __future__ import annotations

import argparse
import shlex
import sys

from hoctl.cli._common import add_command, add_import_option, count, finite, print_json
from hoctl.cli._scenario import add_scenario_options, scenario_from_args

__all__ = ["register"]

#: The scenario flags a study passes on to the command that re-runs one of its samples.
_SCENARIO_FLAGS = (
    "scenario", "robot", "joints", "fixed_base", "T", "dt", "control_dt", "integrator",
    "uncertainty", "disturbance", "initial_error", "reference", "reference_param", "amplitude",
    "omega", "offset", "goal", "duration", "armature", "imports", "encoder", "sensor_delay",
    "velocity", "actuator_delay", "actuator_lag", "payload_change", "no_friction",
    "friction_model", "damping", "coulomb", "friction_compensation", "plant", "joint_map",
    "joint_offset", "contacts", "mujoco_integrator", "mujoco_timestep", "trust_imports",
)  # fmt: skip


def register(sub) -> None:
    p = add_command(
        sub,
        "robustness",
        "Run each controller of a scenario on N plants that differ from the model it believes "
        "(masses, payload, disturbance, initial error, joint friction, rotor inertias) and report "
        "how often, and by how much, it holds up.",
        "hoctl robustness --samples 200 --seed 0 --out study",
    )
    p.add_argument(
        "--controllers", nargs="+", metavar="NAME", help="controllers (default: the scenario's)"
    )
    add_scenario_options(p)
    p.add_argument("--samples", type=count(1, 100_000), default=200, help="plants (default 200)")
    p.add_argument("--seed", type=count(0, 2**63 - 1), default=0, help="sampling seed (default 0)")
    p.add_argument(
        "--mass-spread",
        type=finite(0.0, 0.99),
        default=0.2,
        help="relative spread of each body's mass and inertia (default 0.2: ±20 %%)",
    )
    p.add_argument(
        "--payload",
        type=finite(0.0),
        nargs=2,
        default=(0.0, 2.0),
        metavar=("LO", "HI"),
        help="payload range at the tool [kg] (default 0 2)",
    )
    p.add_argument(
        "--friction-spread",
        type=finite(0.0, 0.99),
        default=0.3,
        help="relative spread of each joint's damping and Coulomb friction (default 0.3)",
    )
    p.add_argument(
        "--armature-spread",
        type=finite(0.0, 0.99),
        default=0.3,
        help="relative spread of each joint's rotor inertia (default 0.3)",
    )
    p.add_argument(
        "--backend",
        choices=("serial", "process", "ray"),
        default="serial",
        help="where the runs execute: this process, a local process pool, or Ray (same numbers)",
    )
    p.add_argument(
        "--workers", type=count(1, 1024), default=None,
        help="processes of --backend process (default: one per CPU)",
    )  # fmt: skip
    p.add_argument(
        "--ray-address", default=None, metavar="ADDRESS",
        help="Ray cluster to join (default: a local instance for the study)",
    )  # fmt: skip
    p.add_argument(
        "--success-bound",
        type=finite(0.0, open_min=True),
        default=1e-2,
        help="late max |e| of a success [rad] (default 0.01)",
    )
    p.add_argument("--out", default="robustness-out", metavar="DIR", help="output folder")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    add_import_option(p)
    p.set_defaults(run=run)


def _scenario_argv(args: argparse.Namespace) -> list[str]:
    """The command-line flags that rebuild the study's scenario."""
    out: list[str] = []
    for name in _SCENARIO_FLAGS:
        value = getattr(args, name, None)
        flag = "--" + ("import" if name == "imports" else name.replace("_", "-"))
        if value in (None, False, [], ()):
            continue
        if value is True:
            out.append(flag)
        elif isinstance(value, (list, tuple)):
            if name in ("joints",):
                out += [flag, *map(str, value)]
            else:
                for v in value:
                    out += [flag, str(v)]
        else:
            out += [flag, str(value)]
    return out


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from hoctl._io import output_folder
    from hoctl.robustness import PlantDistribution, study

    scenario = scenario_from_args(args)
    out = output_folder(Path(args.out))
    dist = PlantDistribution(
        mass=args.mass_spread, payload=tuple(args.payload), friction=args.friction_spread,
        armature=args.armature_spread,
    )  # fmt: skip

    def progress(msg: str) -> None:
        if not args.json:
            print(f"hoctl robustness: {msg}", file=sys.stderr)

    from hoctl._io import output_lock

    with output_lock(out, "hoctl robustness (--out)"):
        res = study(
            scenario, controllers=args.controllers, n=args.samples, seed=args.seed,
            distribution=dist, success_bound=args.success_bound, progress=progress,
            backend=args.backend, workers=args.workers, address=args.ray_address,
        )  # fmt: skip
        res.scenario_args = _scenario_argv(args)
        prefix = " ".join(shlex.quote(a) for a in res.scenario_args)
        written = res.write(out, prefix)
    if "figure" not in written:
        progress("no figure: matplotlib is missing (pip install hoctl[viz])")
    files = {k: str(v) for k, v in written.items()}
    report = Path(files["report"]).read_text()
    if args.json:
        print_json({"summary": res.summary(), "files": files})
    else:
        print(report)
        for f in files.values():
            print(f"wrote {f}")
    return 0
