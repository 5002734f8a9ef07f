"""Closed-loop simulation speed: the compiled loop, the NumPy loop, a hand-written NumPy +
Pinocchio loop and the floor, in one run.

For the paper scenario (10 s, dt = 1 ms, RK4) it prints, per built-in controller, µs per step of
``hoctl.simulate`` with the compiled loop (Numba kernels) and with the NumPy loop, next to a plain
loop a user would write for the HOSMC-NNA law (``pin.crba`` + ``M @ a``, ``pin.aba`` four times a
step) and the floor: the bare Pinocchio calls one step needs (four ``aba`` and one ``rnea``).
The same on a 7-joint arm (Panda, ``Scenario.for_robot``: the defaults a user gets there),
frictionless and with its URDF's joint friction. Then
a batch of 50 closed loops (one batched simulation, ``abaInParallel``, NumPy loop) against
50 compiled and 50 NumPy single runs, in robot-steps per second, and the cold and warm start of
``hoctl simulate`` end to end.

Goals: single runs of hosmc-nna ≥ 50 % of the floor (≈ 100× real time on an idle 2-core
machine); warm ``hoctl simulate`` ≤ 1.5 s. Run:
``python benchmarks/bench_simulation.py [--T 10] [--batch 50] [--robot panda] [--repeat 7]
[--skip-start]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hoctl.controllers import HOSMCNNA
from hoctl.paper import paper_scenario


def wall(fn, repeat: int = 3) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def interleaved(fns, repeat: int) -> list[float]:
    """The fastest wall time [s] of each of ``fns``, run in turn ``repeat`` times (so a slow
    phase of a shared machine hits every one of them alike)."""
    best = [np.inf] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best


def hand_written_hosmc_nna(robot, T: float, dt: float) -> np.ndarray:
    """The HOSMC-NNA paper loop written directly with NumPy and Pinocchio (no hoctl machinery)."""
    import pinocchio as pin

    m, d = robot.model, robot.data
    ctrl = HOSMCNNA(robot)  # only to read the same gains
    net = ctrl.network
    a1, a2, k1, k2 = 40.0, 15.0, 0.5, 2 / 3
    c0, c1 = net.centers[:, 0], net.centers[:, 1]
    inv_b2 = 1.0 / net.width**2
    p12, p22 = net.P[0, 1], net.P[1, 1]  # unused by the σ law, kept for parity of work
    del p12, p22
    gamma, kappa = 50.0, 1e-3
    n = robot.nv
    steps = round(T / dt)
    q, v = np.full(n, 0.09), np.zeros(n)
    W = np.zeros((n, net.m))
    z, u_ast = np.zeros(n), np.zeros(n)
    alpha, beta = np.full(n, 1.5), np.full(n, 1.5)
    ds0 = None
    lim = robot.effort_limits
    log = np.empty((steps + 1, n))
    m0 = pin.Model(m)
    m0.gravity = pin.Motion.Zero()
    d0 = m0.createData()
    for k in range(steps + 1):
        t = k * dt
        qd, dqd, ddqd = 0.1 * np.sin(t), 0.1 * np.cos(t), -0.1 * np.sin(t)
        e, de = q - qd, v - dqd
        if ds0 is None:
            ds0 = de.copy()
        u_nom = -a1 * np.sign(e) * np.abs(e) ** k1 - a2 * np.sign(de) * np.abs(de) ** k2
        sigma = de - ds0 - z
        ss = np.sign(sigma)
        u = u_nom - alpha * ss * np.sqrt(np.abs(sigma)) + u_ast
        h = np.exp(-((e[:, None] - c0) ** 2 + (de[:, None] - c1) ** 2) * inv_b2)
        fhat = (W * h).sum(axis=1)
        tau = np.clip(pin.crba(m0, d0, q) @ (ddqd + u - fhat), -lim, lim)
        log[k] = q
        z += dt * u_nom
        u_ast -= dt * beta * ss
        alpha = np.clip(
            alpha + dt * 10.0 * np.sqrt(0.5) * np.where(np.abs(sigma) >= 1e-5, 1, -1), 0.1, 10
        )
        beta = np.clip(alpha, 0.1, 20.0)
        W += dt * (gamma * sigma[:, None] * h - gamma * kappa * np.abs(sigma)[:, None] * W)
        if k == steps:
            break
        td = 0.5 * np.sin(t)
        tm = 0.5 * np.sin(t + 0.5 * dt)
        te = 0.5 * np.sin(t + dt)
        ka = pin.aba(m, d, q, v, tau - td)
        q2, v2 = q + 0.5 * dt * v, v + 0.5 * dt * ka
        kb = pin.aba(m, d, q2, v2, tau - tm)
        q3, v3 = q + 0.5 * dt * v2, v + 0.5 * dt * kb
        kc = pin.aba(m, d, q3, v3, tau - tm)
        q4, v4 = q + dt * v3, v + dt * kc
        kd = pin.aba(m, d, q4, v4, tau - te)
        q = q + dt / 6 * (v + 2 * (v2 + v3) + v4)
        v = v + dt / 6 * (ka + 2 * (kb + kc) + kd)
    return log


def floor(robot, T: float, dt: float) -> None:
    """Only the Pinocchio calls a step needs: 4 × ABA (RK4) + 1 × RNEA (the controller's M a)."""
    import pinocchio as pin

    m, d = robot.model, robot.data
    q, v, tau = np.full(robot.nv, 0.09), np.zeros(robot.nv), np.zeros(robot.nv)
    aba, rnea = pin.aba, pin.rnea
    for _ in range(round(T / dt)):
        rnea(m, d, q, v, tau)
        aba(m, d, q, v, tau)
        aba(m, d, q, v, tau)
        aba(m, d, q, v, tau)
        aba(m, d, q, v, tau)


def batch_floor(robot, B: int, steps: int) -> None:
    """Only the batched Pinocchio calls a batch step needs: 4 × abaInParallel + 1 ×
    rneaInParallel on ``(n, B)`` arrays, through the same robot methods the simulator uses."""
    q = np.full((B, robot.nv), 0.09)
    v, tau = np.zeros_like(q), np.zeros_like(q)
    aba, rnea = robot.aba_unchecked, robot.rnea_unchecked
    for _ in range(steps):
        rnea(q, v, tau)
        aba(q, v, tau)
        aba(q, v, tau)
        aba(q, v, tau)
        aba(q, v, tau)


def friction_floor(robot, T: float, dt: float) -> None:
    """The Pinocchio calls of a step with joint friction (the IMEX step): 2 ABA + 2 CRBA, and
    the controller's RNEA."""
    import pinocchio as pin

    m, d = robot.model, robot.data
    q, v, tau = np.full(robot.nv, 0.09), np.zeros(robot.nv), np.zeros(robot.nv)
    aba, crba, rnea = pin.aba, pin.crba, pin.rnea
    for _ in range(round(T / dt)):
        rnea(m, d, q, v, tau)
        aba(m, d, q, v, tau)
        crba(m, d, q)
        aba(m, d, q, v, tau)
        crba(m, d, q)


def other_arm(name: str, T: float, repeat: int) -> None:
    """The same comparison on another arm, with the scenario and the gains a user gets by
    default there (``Scenario.for_robot``), frictionless and with the URDF's joint friction
    (the default plant), each against the floor of its own Pinocchio calls."""
    import hoctl
    from hoctl.scenario import Scenario

    robot = hoctl.load_robot(name)
    scenario = Scenario.for_robot(robot, T=T)
    steps = round(T / scenario.dt)
    print(f"\n{name} ({robot.nv} joints), Scenario.for_robot, T = {T:g} s, {steps} steps; "
          "with friction the floor is 2 aba + 2 crba + 1 rnea per step")  # fmt: skip
    print(f"{'controller':26s} {'compiled':>9s} {'floor':>7s} {'NumPy':>8s} {'speed-up':>9s} "
          f"{'compiled/floor':>15s}   [µs/step]")  # fmt: skip
    for law in ("smc", "hosmc", "hosmc-nna"):
        for friction, floor_fn in (("none", floor), ("urdf", friction_floor)):

            def run(compiled, law=law, friction=friction):
                return scenario.run(law, robot, compiled=compiled, friction=friction)

            run(True)  # compile (or load) the kernels
            base, fast = interleaved(
                [lambda floor_fn=floor_fn: floor_fn(robot, T, scenario.dt),
                 lambda run=run: run(True)], repeat,
            )  # fmt: skip
            slow = wall(lambda run=run: run(False), 2)
            label = law + ("" if friction == "none" else ", URDF friction")
            print(f"{label:26s} {fast / steps * 1e6:9.1f} {base / steps * 1e6:7.1f} "
                  f"{slow / steps * 1e6:8.1f} {slow / fast:8.1f}× {base / fast:14.0%}")  # fmt: skip


def start_times(repeat: int = 3) -> tuple[float, float]:
    """Wall time [s] of ``hoctl simulate --json`` end to end (process start to JSON), cold (an
    empty kernel cache: the kernels compile) and warm (the cache filled), 1 s of the paper
    scenario."""
    import os
    import subprocess
    import sys
    import tempfile

    cmd = [sys.executable, "-m", "hoctl.cli", "simulate", "--controller", "hosmc-nna",
           "--T", "1", "--json"]  # fmt: skip
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "XDG_CACHE_HOME": cache}
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, capture_output=True)
        cold = time.perf_counter() - t0
        warm = np.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            subprocess.run(cmd, env=env, check=True, capture_output=True)
            warm = min(warm, time.perf_counter() - t0)
    return cold, warm


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--T", type=float, default=10.0, help="simulated time [s]")
    parser.add_argument("--batch", type=int, default=50, help="batch size for the batch comparison")
    parser.add_argument("--skip-start", action="store_true", help="skip the cold/warm start")
    parser.add_argument("--repeat", type=int, default=7, help="interleaved repeats per timing")
    parser.add_argument("--robot", default="panda", help="the other arm timed (default panda)")
    args = parser.parse_args(argv)
    scenario = paper_scenario(T=args.T)
    robot = scenario.load_robot()
    T, dt = args.T, scenario.dt
    steps = round(T / dt)
    scenario.run("hosmc-nna", robot=robot, compiled=True)  # compile (or load) the kernels once
    hand = wall(lambda: hand_written_hosmc_nna(robot, T, dt), 2)
    print(f"paper scenario, T = {T:g} s, dt = {dt:g} s, RK4, {steps} steps; hand-written NumPy "
          f"hosmc-nna loop: {hand / steps * 1e6:.1f} µs/step")  # fmt: skip
    print("each compiled run is timed interleaved with the floor (4 aba + 1 rnea per step, "
          f"nothing else), fastest of {args.repeat}\n")  # fmt: skip
    print(f"{'controller':16s} {'compiled':>9s} {'floor':>7s} {'NumPy':>8s} {'speed-up':>9s} "
          f"{'compiled/floor':>15s} {'real time':>10s}   [µs/step]")  # fmt: skip
    for name in ("pd", "computed-torque", "smc", "hosmc", "hosmc-nna"):
        base, fast = interleaved(
            [lambda: floor(robot, T, dt),
             lambda name=name: scenario.run(name, robot=robot, compiled=True)], args.repeat,
        )  # fmt: skip
        slow = wall(lambda name=name: scenario.run(name, robot=robot, compiled=False), 2)
        print(f"{name:16s} {fast / steps * 1e6:9.1f} {base / steps * 1e6:7.1f} "
              f"{slow / steps * 1e6:8.1f} {slow / fast:8.1f}× {base / fast:14.0%} "
              f"{T / fast:9.0f}×")  # fmt: skip

    other_arm(args.robot, min(T, 5.0), args.repeat)

    B = args.batch
    short = scenario.replace(T=min(T, 2.0))
    bsteps = round(short.T / dt)
    q0 = short.initial_state(robot, short.build_reference(robot))[0]
    Q0 = np.tile(q0, (B, 1))
    w_floor, w_batch = interleaved(
        [lambda: batch_floor(robot, B, bsteps),
         lambda: short.run("hosmc-nna", robot=robot, batch=B, q0=Q0, compiled=True)],
        args.repeat,
    )  # fmt: skip
    w_nbatch = wall(lambda: short.run("hosmc-nna", robot=robot, batch=B, q0=Q0, compiled=False), 2)
    w_fast = wall(lambda: short.run("hosmc-nna", robot=robot, compiled=True), 3) * B
    w_slow = wall(lambda: short.run("hosmc-nna", robot=robot, compiled=False), 2) * B
    print(f"\nbatch of {B} closed loops, T = {short.T:g} s, hosmc-nna [robot-steps/s]:")
    for label, w in (
        ("one batched simulation, compiled", w_batch),
        ("one batched simulation, NumPy loop", w_nbatch),
        (f"{B} compiled single runs", w_fast),
        (f"{B} NumPy single runs", w_slow),
        ("batched floor (InParallel calls only)", w_floor),
    ):
        print(f"  {label:38s} {w:7.3f} s  {B * bsteps / w:12.0f}")
    print(f"  compiled batch: {w_floor / w_batch:.0%} of the batched floor (goal ≥ 80 %)")
    if not args.skip_start:
        cold, warm = start_times()
        print(f"\nhoctl simulate --controller hosmc-nna --T 1 --json, end to end: cold (compiling) "
              f"{cold:.2f} s, warm {warm:.2f} s (goal ≤ 1.5 s)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
