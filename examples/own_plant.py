"""Your own plant: the paper's 3-joint arm written in closed form in plain Python, stepped by
hoctl's loop under a built-in controller — first as it is, then with a dead band of ±δ N·m in
joint 1's transmission (a torque below δ does not reach the link: a crude model of gear play
that hoctl's Pinocchio plant does not have).

The controller is designed on the arm's URDF (``hoctl.load_robot("three_joint_arm")``); only the
plant is yours. Run:

    python examples/own_plant.py [--T 10] [--dead-band 20]
"""

from __future__ import annotations

import argparse

import numpy as np

import hoctl
from hoctl.paper import arm as closed_form  # M(q), C(q, q̇) q̇, G(q) written out by hand
from hoctl.paper import paper_scenario


class ClosedFormArm(hoctl.Plant):
    """The paper's arm, ``M(q) q̈ = τ − τ_d − C(q, q̇) q̇ − G(q)``, by the classic RK4 step.

    Args:
        dead_band: ``(3,)`` torques [N·m] joint by joint that the transmission swallows:
            the link receives ``sign(τ) max(|τ| − δ, 0)``.
    """

    def __init__(self, dead_band=(0.0, 0.0, 0.0)) -> None:
        self.dead_band = np.asarray(dead_band, dtype=float)
        self.q = self.dq = None

    # what the loop needs to know of the arm
    joint_names = ("joint1", "joint2", "joint3")
    effort_limits = np.full(3, 150.0)  # [N·m], as the URDF's
    integrator = "rk4"

    def reset(self, q0, dq0):
        self.q, self.dq = np.array(q0, dtype=float), np.array(dq0, dtype=float)

    @property
    def state(self):
        return self.q, self.dq

    def acceleration(self, q, dq, tau):
        """``q̈`` [rad/s²] under the torque ``tau`` [N·m] at the motors."""
        through = np.sign(tau) * np.maximum(np.abs(tau) - self.dead_band, 0.0)
        rhs = through - closed_form.coriolis_times_velocity(q, dq) - closed_form.gravity(q)
        return np.linalg.solve(closed_form.mass_matrix(q), rhs)

    def step(self, dt, tau, td, active=None):
        q, v, f, h = self.q, self.dq, self.acceleration, 0.5 * dt
        a1 = f(q, v, tau - td[0])  # td: the disturbance at the start, middle and end of the step
        v2 = v + h * a1
        a2 = f(q + h * v, v2, tau - td[1])
        v3 = v + h * a2
        a3 = f(q + h * v2, v3, tau - td[1])
        v4 = v + dt * a3
        a4 = f(q + dt * v3, v4, tau - td[2])
        self.q = q + dt / 6.0 * (v + 2.0 * (v2 + v3) + v4)
        self.dq = v + dt / 6.0 * (a1 + 2.0 * (a2 + a3) + a4)
        return bool(np.isfinite(self.q).all() and np.isfinite(self.dq).all())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--T", type=float, default=10.0, help="duration [s]")
    parser.add_argument("--dead-band", type=float, default=20.0, help="joint 1's dead band [N·m]")
    parser.add_argument("--controller", default="hosmc-nna")
    args = parser.parse_args()

    urdf_arm = hoctl.load_robot("three_joint_arm")  # what the controller is designed on
    scenario = paper_scenario(T=args.T)
    plants = {
        "Pinocchio (URDF)": urdf_arm,
        "closed form": ClosedFormArm(),
        f"closed form, dead band {args.dead_band:g} N·m": ClosedFormArm([args.dead_band, 0, 0]),
    }
    late = scenario.late_window()  # its late_start, at most half the run
    print(
        f"{args.controller} on the paper's scenario, T = {args.T:g} s; max |e| for t >= {late:g} s"
    )
    runs = {}
    for label, plant in plants.items():
        controller = scenario.controller(args.controller, urdf_arm)
        runs[label] = r = scenario.run(controller, plant)
        err = hoctl.metrics.max_abs_error(r, late)
        print(f"  {label:34s} {np.array2string(err, precision=2)} rad   ({r.meta['integrator']})")
    a, b = runs["Pinocchio (URDF)"], runs["closed form"]
    print(f"Pinocchio vs closed form, largest difference of q: {np.abs(a.q - b.q).max():.2e} rad")


if __name__ == "__main__":
    main()
