"""How often does each controller hold up when the real arm differs from its model? A robustness
study on TALOS's arm, whose URDF declares joint damping and Coulomb friction (the plant applies
both): 4 controllers on sampled plants (masses ±20 %, a 0–1 kg payload, friction and rotor
inertias ±30 %, the disturbance and the initial error varied), on a process pool, with the
report, box plots and an HTML page.

Run: ``python examples/robustness_study.py [--samples 40] [--T 4] [--out talos-study]``
"""

from __future__ import annotations

import argparse

from hoctl.robustness import PlantDistribution, study
from hoctl.scenario import Scenario


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=40, help="sampled plants")
    parser.add_argument("--T", type=float, default=4.0, help="duration of each run [s]")
    parser.add_argument("--out", default="talos-study", help="output folder")
    args = parser.parse_args(argv)
    scenario = Scenario.for_robot("talos_arm", T=args.T)  # gains designed from the model
    plants = PlantDistribution(mass=0.2, payload=(0.0, 1.0), friction=0.3, armature=0.3)
    res = study(
        scenario, controllers=["pd", "computed-torque", "smc", "hosmc-nna"], n=args.samples,
        seed=0, distribution=plants, backend="process",
    )  # fmt: skip
    files = res.write(args.out, f"--robot talos_arm --T {args.T:g}")
    print(files["report"].read_text())
    print("wrote " + ", ".join(str(p) for p in files.values()))
    return 0


if __name__ == "__main__":  # the process pool's workers import this file again
    raise SystemExit(main())
