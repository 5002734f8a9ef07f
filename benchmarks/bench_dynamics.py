"""Cost of hoctl's dynamics wrapper next to the bare Pinocchio calls, measured in the same run.

Prints, per robot and call, the time per robot-state of ``hoctl.Robot`` methods and of the bare
Pinocchio call they wrap, and their ratio. Goals: single states ≤ 1.5× the bare call; batches reach
≥ 80 % of ``abaInParallel``/``rneaInParallel`` throughput (ratio ≤ 1.25).

Run: ``python benchmarks/bench_dynamics.py [--quick]``. Timings are the minimum over repeats of
interleaved measurements (robust against a noisy shared machine).
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np

import hoctl

PANDA_ARM = [f"panda_joint{i}" for i in range(1, 8)]


def best_time(fn, number: int, repeat: int) -> float:
    """Minimum over ``repeat`` runs of the mean time of one call [s]."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def bench_robot(robot, batches, number, repeat, rng):
    import pinocchio as pin

    m, d, n = robot.model, robot.data, robot.nv
    pool = pin.ModelPool(m, robot.n_threads)
    nt = robot.n_threads
    rows = []
    q, v, tau = rng.uniform(-1, 1, (3, n))

    single = {
        "mass_matrix": (lambda: robot.mass_matrix(q), lambda: pin.crba(m, d, q)),
        "nonlinear_effects": (
            lambda: robot.nonlinear_effects(q, v),
            lambda: pin.nonLinearEffects(m, d, q, v),
        ),
        "forward_dynamics": (
            lambda: robot.forward_dynamics(q, v, tau),
            lambda: pin.aba(m, d, q, v, tau),
        ),
    }
    for name, (ours, bare) in single.items():
        t_ours = best_time(ours, number, repeat)
        t_bare = best_time(bare, number, repeat)
        rows.append((robot.name, name, "single", t_ours, t_bare))

    for B in batches:
        Q, V, T = rng.uniform(-1, 1, (3, B, n))
        QT, VT, TT = (np.asfortranarray(X.T) for X in (Q, V, T))
        Z = np.zeros((n, B), order="F")
        out = np.empty((n, B), order="F")
        nb = max(1, number // B)

        def crba_loop(Q=Q):
            M = np.empty((Q.shape[0], n, n))
            for i in range(Q.shape[0]):
                M[i] = pin.crba(m, d, Q[i])
            return M

        batch = {
            "mass_matrix": (lambda Q=Q: robot.mass_matrix(Q), crba_loop),
            "nonlinear_effects": (
                lambda Q=Q, V=V: robot.nonlinear_effects(Q, V),
                lambda QT=QT, VT=VT, Z=Z, out=out: pin.rneaInParallel(nt, pool, QT, VT, Z, out),
            ),
            "forward_dynamics": (
                lambda Q=Q, V=V, T=T: robot.forward_dynamics(Q, V, T),
                lambda QT=QT, VT=VT, TT=TT, out=out: pin.abaInParallel(nt, pool, QT, VT, TT, out),
            ),
        }
        for name, (ours, bare) in batch.items():
            t_ours = best_time(ours, nb, repeat) / B
            t_bare = best_time(bare, nb, repeat) / B
            rows.append((robot.name, name, f"B={B}", t_ours, t_bare))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = parser.parse_args(argv)
    number, repeat = (2000, 3) if args.quick else (20000, 7)
    rng = np.random.default_rng(0)
    robots = [hoctl.load_robot("three_joint_arm"), hoctl.load_robot("panda", joints=PANDA_ARM)]
    print(f"threads for batches: {robots[0].n_threads}")
    header = (
        f"{'robot':16s} {'call':18s} {'mode':7s} {'hoctl [µs]':>11s} {'bare [µs]':>10s} "
        f"{'ratio':>6s}"
    )
    print(header)
    print("-" * len(header))
    for robot in robots:
        for rname, call, mode, t_ours, t_bare in bench_robot(
            robot, (1, 50, 500), number, repeat, rng
        ):
            print(
                f"{rname:16s} {call:18s} {mode:7s} {t_ours * 1e6:11.3f} {t_bare * 1e6:10.3f} "
                f"{t_ours / t_bare:6.2f}"
            )
    print(
        "\nbare: pin.crba / pin.nonLinearEffects / pin.aba for single states; for batches a Python"
    )
    print("loop of pin.crba (Pinocchio has no parallel CRBA), rneaInParallel and abaInParallel.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
