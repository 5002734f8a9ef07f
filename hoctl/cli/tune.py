"""``hoctl tune``: tune a controller's gains and HOSMC-NNA's initial weights with IPSO or PSO."""

from __future__ import annotations

import argparse
import contextlib
import os
import shlex
import sys

from hoctl.cli._common import add_command, add_import_option, count, finite, print_json
from hoctl.cli._scenario import add_plant_options, plant_flags, with_plant
from hoctl.errors import HoctlError, InvalidParameterError

__all__ = ["register"]

#: Largest swarm ``hoctl tune`` accepts (each particle is one closed loop per iteration).
MAX_PARTICLES = 10_000


def register(sub) -> None:
    p = add_command(
        sub,
        "tune",
        "Tune a controller with IPSO, PSO, CMA-ES or differential evolution on batched "
        "closed-loop simulations: HOSMC-NNA's "
        "initial RBF weights (default: the paper scenario, 5 s horizon), the gains of smc, hosmc "
        "or hosmc-nna around their designed values, or both; checkpoints, resumes, writes a "
        "params file.",
        "hoctl tune --optimizer ipso --particles 20 --iters 20 --out tune-quick\n"
        "  hoctl simulate --controller hosmc-nn-ipso --params tune-quick/hosmc-nn-ipso.json\n"
        "  hoctl tune --robot ur5 --controller hosmc-nna --what all --particles 20 --iters 20",
    )
    p.add_argument(
        "--optimizer",
        default="ipso",
        help="ipso (default), pso, ipso-paper (the paper's IPSO), cma (CMA-ES; pip install "
        "'hoctl[cma]'), de (SciPy's differential evolution), or one an --import file registers "
        "(docs/optim.md)",
    )
    p.add_argument(
        "--particles",
        type=count(2, MAX_PARTICLES),
        default=None,
        help="population per iteration: particles, CMA-ES's lambda, DE's individuals (default "
        "50; 4 + 3 ln(dim) for cma)",
    )
    p.add_argument("--iters", type=count(1, 10**6), default=200, help="iterations (default 200)")
    p.add_argument(
        "--horizon",
        type=finite(0.0, open_min=True),
        default=5.0,
        help="simulated time per evaluation [s] (default 5)",
    )
    p.add_argument(
        "--dt",
        type=finite(0.0, 0.1, open_min=True),
        default=1e-3,
        help="plant and control step [s] (default 0.001)",
    )
    p.add_argument(
        "--backend",
        default="auto",
        help="auto (default: process with a worker per CPU for runs of 100 000 robot-steps an "
        "iteration or more on 2+ CPUs, else batched), serial, batched, process or ray",
    )
    p.add_argument(
        "--workers", type=count(1, 1024), default=None, help="processes for --backend process"
    )
    p.add_argument(
        "--ray-address",
        default=None,
        help="Ray cluster to join (default: RAY_ADDRESS or a local one)",
    )
    p.add_argument("--seed", type=count(0, 2**63 - 1), default=0, help="optimiser seed (default 0)")
    p.add_argument("--robot", default="three_joint_arm", help="robot (default: three_joint_arm)")
    p.add_argument("--joints", nargs="+", metavar="JOINT", help="joints to control")
    p.add_argument(
        "--fixed-base", action="store_true", help="weld a floating base to the world (so100, ...)"
    )
    p.add_argument("--controller", default="hosmc-nna", help="smc, hosmc or hosmc-nna (default)")
    p.add_argument(
        "--what",
        default="weights",
        help="weights (HOSMC-NNA's initial weights; default), gains (factors on the designed "
        "gains, ×1/4…×4) or all",
    )
    p.add_argument("--uncertainty", default="paper", help="paper (default), exact or nominal")
    p.add_argument(
        "--disturbance",
        default=None,
        help="paper, effort or none (default: paper on the paper's arm, effort elsewhere)",
    )
    p.add_argument(
        "--extras", default="", help="also tune: comma-separated log10_gamma,width,a1,a2"
    )
    p.add_argument(
        "--late-start",
        type=finite(0.0),
        default=None,
        help="start of the chattering window [s] (default: 2, or half a shorter horizon)",
    )
    p.add_argument(
        "--out", default="tune-out", metavar="DIR", help="output folder (default tune-out)"
    )
    p.add_argument("--resume", action="store_true", help="continue the checkpoint in --out")
    p.add_argument(
        "--checkpoint-every",
        type=count(1),
        default=1,
        help="iterations between checkpoints (default 1: a crash loses at most one iteration)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_plant_options(p)
    add_import_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from hoctl.optim import METHODS
    from hoctl.tuning import BACKENDS

    if args.optimizer not in METHODS:
        raise InvalidParameterError(
            f"unknown optimizer {args.optimizer!r}; choose one of {', '.join(sorted(METHODS))}, "
            "or register your own in a file given with --import FILE (docs/optim.md)."
        )
    if args.backend not in BACKENDS and args.backend != "auto":
        raise InvalidParameterError(
            f"unknown backend {args.backend!r}; choose one of auto, {', '.join(BACKENDS)}."
        )
    if args.disturbance not in (None, "paper", "effort", "none"):
        raise InvalidParameterError(
            f"--disturbance must be 'paper', 'effort' or 'none', got {args.disturbance!r}."
        )
    from hoctl.tuning.problem import WHAT

    if args.what not in WHAT:
        raise InvalidParameterError(f"unknown --what {args.what!r}; choose one of {list(WHAT)}.")
    from hoctl._io import output_folder, output_lock

    out = output_folder(args.out)
    with output_lock(out, "hoctl tune (--out)"):  # two tunes into one folder: the second refused
        return _tune(args, out)


def _tune(args: argparse.Namespace, out) -> int:
    from hoctl.paper import paper_scenario
    from hoctl.tuning import TuningProblem, tune

    ckpt = out / "checkpoint.npz"
    if ckpt.exists() and not args.resume:
        raise HoctlError(
            f"'{out}' already holds a tuning checkpoint; pass --resume to continue it, or choose "
            "another --out (it is never overwritten by a new run)."
        )
    changes = {
        "joints": tuple(args.joints) if args.joints else None,
        "T": args.horizon,
        "dt": args.dt,
        "uncertainty": args.uncertainty,
    }
    if args.disturbance is not None:
        changes["disturbance"] = args.disturbance
    if args.fixed_base:
        changes["fixed_base"] = True
    if args.robot == "three_joint_arm":
        scenario = paper_scenario(**changes)
    else:
        from hoctl.scenario import Scenario

        scenario = Scenario.for_robot(args.robot, **changes)
    scenario = with_plant(scenario, args)
    late = scenario.late_window() if args.late_start is None else args.late_start
    problem = TuningProblem(
        scenario=scenario,
        controller=args.controller,
        what=args.what,
        extras=args.extras,
        late_start=late,
    )
    backend_options = {}
    if args.backend == "auto":
        from hoctl.optim import METHODS
        from hoctl.tuning.backends import auto_backend

        if args.particles is None:
            args.particles = METHODS[args.optimizer].popsize(problem.dim)
        args.backend, backend_options = auto_backend(problem, args.particles)
    if args.backend == "process" and args.workers:
        backend_options["workers"] = args.workers
    if args.backend == "ray" and args.ray_address:
        backend_options["address"] = args.ray_address
    from hoctl._signals import Interrupted

    try:
        with _stdout_for_json(args.json):
            result = tune(
                problem,
                optimizer=args.optimizer,
                n_particles=args.particles,
                max_iter=args.iters,
                seed=args.seed,
                backend=args.backend,
                backend_options=backend_options,
                checkpoint=ckpt,
                checkpoint_every=args.checkpoint_every,
                resume=args.resume,
                progress=not args.no_progress,
            )
    except KeyboardInterrupt as exc:
        print(f"\nhoctl tune: interrupted; {_resume_hint(ckpt, out)}", file=sys.stderr)
        return exc.exit_code if isinstance(exc, Interrupted) else 130
    except HoctlError as exc:
        from hoctl.tuning import CheckpointRefused

        if isinstance(exc, CheckpointRefused) or not ckpt.is_file():
            raise  # the message says what to do with the checkpoint it refused
        raise HoctlError(f"{exc} {_resume_hint(ckpt, out)}") from exc
    command = "hoctl " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv else None
    legacy = args.controller == "hosmc-nna" and args.what == "weights"
    stem = f"hosmc-nn-{args.optimizer}" if legacy else f"{args.controller}-{args.optimizer}"
    try:
        result.save_params(out / f"{stem}.json", command=command)
    except HoctlError as exc:  # the run is complete in the checkpoint: --resume writes the file
        raise HoctlError(f"{exc} {_resume_hint(ckpt, out)}") from exc
    if args.json:
        print_json(result.summary())
        return 0
    print(
        f"{args.optimizer}: best fitness {result.best_fitness:.6g} "
        f"(untuned {result.baseline_fitness:.6g}) after {result.nit} iterations, "
        f"{result.evaluations} closed-loop runs ({result.diverged} diverged), "
        f"{result.wall_s:.1f} s"
    )
    print(f"wrote {result.params_file}")
    if not result.improved:
        print(
            "the tuning did not beat the untuned controller (fitness "
            f"{result.best_fitness:.6g} >= {result.baseline_fitness:.6g}); keep its gains (the "
            "file is written for inspection, not recommended): try more --particles/--iters."
        )
        return 0
    robot = "" if args.robot == "three_joint_arm" else f" --robot {shlex.quote(args.robot)}"
    if args.joints:
        robot += " --joints " + " ".join(shlex.quote(j) for j in args.joints)
    if args.fixed_base:
        robot += " --fixed-base"
    paper_name = legacy and not robot and args.optimizer in ("ipso", "pso")
    name = f"hosmc-nn-{args.optimizer}" if paper_name else args.controller
    meshes = "".join(f" --package-dir {shlex.quote(d)}" for d in args.package_dir or ())
    meshes += "".join(f" --allow-mesh-dir {shlex.quote(d)}" for d in args.allow_mesh_dir or ())
    meshes += " --no-meshes" if args.no_meshes else ""
    # the command replays the tuned controller on the arm and plant it was tuned on
    print(
        f"use it: hoctl simulate{robot}{meshes} --controller {name} --uncertainty "
        f"{args.uncertainty} --params {shlex.quote(result.params_file)}{plant_flags(args)}"
    )
    return 0


def _resume_hint(ckpt, out) -> str:
    """What is on disk after a run stopped early, and how to continue (true by construction: it
    names the checkpoint only if that file exists and loads)."""
    if not ckpt.is_file():
        return "no iteration was completed, so nothing was saved; run the command again."
    from hoctl.tuning.checkpoints import checkpoint_progress

    try:
        nit, planned = checkpoint_progress(ckpt)
    except HoctlError:
        return f"the checkpoint '{ckpt}' cannot be read; delete it or choose another --out."
    return (
        f"iteration {nit} of {planned} is saved in '{ckpt}'. Continue with: "
        f"hoctl tune --resume --out {shlex.quote(str(out))} (and the same options; a larger "
        "--iters extends the run)."
    )


@contextlib.contextmanager
def _stdout_for_json(enabled: bool):
    """With ``--json``, send everything else written to standard output — by hoctl, by Ray or
    its workers, by C++ libraries — to standard error while the run lasts, so stdout carries the
    JSON object only."""
    if not enabled:
        yield
        return
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        with contextlib.redirect_stdout(sys.stderr):
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
