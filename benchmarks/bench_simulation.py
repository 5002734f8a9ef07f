"""Closed-loop simulation speed: hoctl vs a hand-written NumPy + Pinocchio loop vs the floor.

For the paper scenario (10 s, dt = 1 ms, RK4) it prints, per controller, the real-time factor
(simulated seconds per wall second) of ``hoctl.simulate``, of a plain loop a user would write for
the same HOSMC-NNA law and integrator (``pin.crba`` + ``M @ a``, ``pin.aba`` four times a step), and
of the floor: the bare Pinocchio calls one step needs (four ``aba`` and one ``rnea``) with nothing
else. Then it compares a batch of 50 closed loops (one batched simulation, ``abaInParallel``) with
50 sequential single runs, in robot-steps per second.

Goals: hosmc-nna ≥ 100× real time on one core; the batch ≥ 10× the robot-steps/s of sequential runs.
Run: ``python benchmarks/bench_simulation.py [--T 10] [--batch 50]``.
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--T", type=float, default=10.0, help="simulated time [s]")
    parser.add_argument("--batch", type=int, default=50, help="batch size for the batch comparison")
    args = parser.parse_args(argv)
    scenario = paper_scenario(T=args.T)
    robot = scenario.load_robot()
    T, dt = args.T, scenario.dt
    print(f"paper scenario, T = {T:g} s, dt = {dt:g} s, RK4, {round(T / dt)} steps\n")
    print(f"{'what':34s} {'wall [s]':>9s} {'real-time factor':>17s} {'µs/step':>8s}")
    rows = []
    for name in ("smc", "hosmc", "hosmc-nna", "computed-torque"):
        w = wall(lambda name=name: scenario.run(name, robot=robot), repeat=2)
        rows.append((f"hoctl.simulate {name}", w))
    rows.append(
        ("hand-written hosmc-nna loop", wall(lambda: hand_written_hosmc_nna(robot, T, dt), 2))
    )
    rows.append(("floor (4 aba + 1 rnea per step)", wall(lambda: floor(robot, T, dt), 3)))
    for label, w in rows:
        print(f"{label:34s} {w:9.3f} {T / w:17.1f} {w / round(T / dt) * 1e6:8.1f}")
    ours = dict(rows)["hoctl.simulate hosmc-nna"]
    print(
        f"\nhosmc-nna: {dict(rows)['hand-written hosmc-nna loop'] / ours:.2f}× "
        "the hand-written loop's speed, "
        f"{dict(rows)['floor (4 aba + 1 rnea per step)'] / ours:.3f}× the floor's"
    )

    B = args.batch
    short = scenario.replace(T=min(T, 2.0))
    steps = round(short.T / dt)
    q0 = short.initial_state(robot, short.build_reference(robot))[0]
    w_batch = wall(lambda: short.run("hosmc-nna", robot=robot, batch=B, q0=q0), 2)
    w_one = wall(lambda: short.run("hosmc-nna", robot=robot), 2)
    seq = w_one * B
    print(f"\nbatch of {B} closed loops, T = {short.T:g} s, hosmc-nna:")
    print(f"  one batched simulation : {w_batch:7.3f} s  {B * steps / w_batch:12.0f} robot-steps/s")
    print(
        f"  {B} sequential runs    : {seq:7.3f} s  {B * steps / seq:12.0f} robot-steps/s "
        f"(1 run × {B})"
    )
    print(f"  ratio                  : {seq / w_batch:.1f}×  (goal ≥ 10×)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
