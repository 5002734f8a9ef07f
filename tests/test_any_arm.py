"""Any serial arm with the defaults a user gets: `hoctl simulate --robot X --controller C
--uncertainty U --T 5 --json`, nothing else, on every example-robot-data arm of the matrix and on
three URDFs written here. Each run must not diverge, not leave the joint limits, saturate on at
most 1 % of the steps after the first 0.5 s, end with a late error ≤ 1e-3 (rad or m) for hosmc
and hosmc-nna and ≤ 1e-2 for the others, and hosmc-nna's late torque variation must be ≥ 100×
below smc's. The combinations that cannot, for the physical reason measured, are listed in
EXCEPTIONS with that reason, and the test checks that the reason is what happens
(docs/controllers.md states them)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_simulate_limits import SCARA

CONTROLLERS = ("pd", "computed-torque", "smc", "hosmc", "hosmc-nna")
MODES = ("paper", "nominal")

PLANAR = """<?xml version="1.0"?>
<robot name="planar2">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.25 0 0"/><mass value="2.0"/>
    <inertia ixx="0.01" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="1.0"/>
    <inertia ixx="0.005" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100" velocity="5"/></joint>
</robot>
"""


def six_dof_mass_ratio() -> str:
    """A 6-dof arm whose heaviest link weighs 10 times its lightest."""
    links, joints = ['<link name="base"/>'], []
    masses = [10.0, 8.0, 5.0, 2.0, 1.0, 1.0]
    axes = ["0 0 1", "0 1 0", "0 1 0", "1 0 0", "0 1 0", "1 0 0"]
    efforts = [150, 150, 80, 30, 15, 15]
    for i, (m, ax) in enumerate(zip(masses, axes, strict=True)):
        length = 0.3 if i < 3 else 0.08
        inertia = m * length**2 / 12 + 1e-4
        links.append(
            f'<link name="l{i}"><inertial><origin xyz="{length / 2} 0 0"/><mass value="{m}"/>'
            f'<inertia ixx="{min(m * 0.05**2 / 2, 1.9 * inertia)}" iyy="{inertia}" izz="{inertia}" ixy="0" ixz="0" '
            'iyz="0"/></inertial></link>'
        )
        parent = "base" if i == 0 else f"l{i - 1}"
        offset = 0.0 if i == 0 else (0.3 if i < 4 else 0.08)
        joints.append(
            f'<joint name="j{i + 1}" type="revolute"><parent link="{parent}"/>'
            f'<child link="l{i}"/><origin xyz="{offset} 0 0"/><axis xyz="{ax}"/>'
            f'<limit lower="-3" upper="3" effort="{efforts[i]}" velocity="3"/></joint>'
        )
    return '<?xml version="1.0"?>\n<robot name="six10">' + "".join(links + joints) + "</robot>"


URDFS = {"planar2": PLANAR, "scara4": SCARA, "six10": six_dof_mass_ratio()}
ARMS = (
    "ur5",
    "ur10",
    "panda",
    "kinova",
    "xarm7",
    "z1",
    "bravo7_no_ee",
    "talos_arm",
    "double_pendulum",
    *URDFS,
)

#: (arm, controller, mode) -> why the criteria cannot be met, and the failing criterion.
EXCEPTIONS = {
    ("ur5", "smc", "paper"): (
        "saturation",
        "with gravity unknown the switching term must hold the shoulder: Σ|M| ε exceeds its "
        "150 N·m limit even at a 2 % margin",
    ),
    ("ur10", "smc", "paper"): ("saturation", "as UR5: the switching torque exceeds the limit"),
    ("six10", "smc", "paper"): ("saturation", "the 10:1 arm's shoulder: switching > limit"),
    ("six10", "smc", "nominal"): (
        "saturation",
        "the 25 % model error of the heavy links needs a switching torque above the limit",
    ),
}
#: Extra flags per arm (none: every arm runs with the defaults a user gets).
ARM_FLAGS: dict[str, list[str]] = {}
#: (arm, mode) -> (the smallest ratio, why not 100). Where smc is effort-limited in the paper
#: mode its ε is cut to fit the limits, so its torque variation is not the chattering baseline
#: the 100× ratio compares with. On the light wrists of z1 (7.6e-4 kg·m²) and xarm7
#: (1.4e-4 kg·m²) smc's switching torque M ε is tiny, and hosmc-nna's torque varies by the
#: Coulomb friction it compensates flipping (2 f_c = 2 N·m) at each velocity reversal: torque
#: the motion needs, not chattering.
RATIO_EXCEPTIONS = {
    **{(arm, "paper"): (10, "effort-limited smc") for arm in ("ur5", "ur10", "six10")},
    **{
        (arm, mode): (5, "the compensated Coulomb friction flips on a light wrist")
        for arm in ("z1", "xarm7")
        for mode in ("paper", "nominal")
    },
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from hoctl.cli import main

    folder = tmp_path_factory.mktemp("arms")
    paths = {}
    for name, text in URDFS.items():
        paths[name] = folder / f"{name}.urdf"
        paths[name].write_text(text)
    out = {}
    import contextlib
    import io

    for arm in ARMS:
        robot = str(paths.get(arm, arm))
        for mode in MODES:
            for ctrl in CONTROLLERS:
                buf = io.StringIO()
                with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
                    code = main(
                        [
                            "simulate",
                            "--robot",
                            robot,
                            "--controller",
                            ctrl,
                            "--uncertainty",
                            mode,
                            "--T",
                            "5",
                            *ARM_FLAGS.get(arm, []),
                            "--json",
                            "--out",
                            str(folder / arm / mode),
                        ]
                    )
                data = json.loads(buf.getvalue())
                data["code"] = code
                out[(arm, ctrl, mode)] = data
    return out, folder


def saturation_after(folder, arm, mode, ctrl, start=0.5) -> float:
    from hoctl.sim import SimResult

    r = SimResult.load(folder / arm / mode / f"{ctrl}.npz")
    k = r.t >= start
    return float(np.mean(np.any(r.tau[k] != r.tau_cmd[k], axis=-1)))


def failures(data, folder, arm, ctrl, mode) -> set[str]:
    bad = set()
    if data["diverged"]:
        bad.add("divergence")
    if data["limits_violated"]:
        bad.add("limits")
    if saturation_after(folder, arm, mode, ctrl) > 0.01:
        bad.add("saturation")
    bound = 1e-3 if ctrl.startswith("hosmc") else 1e-2
    if max(data["metrics"]["max_error_late"]) > bound:
        bad.add("error")
    return bad


@pytest.mark.slow
@pytest.mark.parametrize("arm", ARMS)
def test_every_controller_tracks_with_the_defaults(runs, arm):
    results, folder = runs
    problems = []
    for mode in MODES:
        for ctrl in CONTROLLERS:
            data = results[(arm, ctrl, mode)]
            bad = failures(data, folder, arm, ctrl, mode)
            expected = EXCEPTIONS.get((arm, ctrl, mode))
            if expected is None:
                if bad:
                    late = max(data["metrics"]["max_error_late"])
                    problems.append(
                        f"{ctrl}/{mode}: {sorted(bad)} (late {late:.2g}) {data['message']}"
                    )
            else:
                reason, why = expected
                # the documented reason is what happens, and nothing worse
                assert reason in bad, f"{arm} {ctrl}/{mode} now passes; drop the exception ({why})"
                assert "divergence" not in bad and "limits" not in bad, (arm, ctrl, mode, bad)
    assert not problems, f"{arm}: " + "; ".join(problems)


@pytest.mark.slow
@pytest.mark.parametrize("arm", ARMS)
def test_hosmc_nna_chatters_100x_less_than_smc(runs, arm):
    results, _ = runs
    for mode in MODES:
        smc = np.array(results[(arm, "smc", mode)]["metrics"]["tv_rate_late"])
        nna = np.array(results[(arm, "hosmc-nna", mode)]["metrics"]["tv_rate_late"])
        ratio = float(np.min(smc / np.maximum(nna, 1e-12)))
        least = RATIO_EXCEPTIONS.get((arm, mode), (100, ""))[0]
        assert ratio >= least, (arm, mode, ratio)


@pytest.mark.slow
def test_designed_gains_are_in_the_results(runs):
    from hoctl.sim import SimResult

    _, folder = runs
    r = SimResult.load(folder / "ur5" / "paper" / "smc.npz")
    design = r.meta["design"]
    np.testing.assert_allclose(r.meta["params"]["epsilon"], design["params"]["epsilon"])
    assert design["bounds"]["unknown"][1] > 10  # the shoulder's unknown gravity [rad/s²]
    assert any("shoulder_lift_joint" in w for w in design["warnings"])


def _simulate_json(*args):
    import contextlib
    import io

    from hoctl.cli import main

    buf, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(err):
        code = main(["simulate", *args, "--json"])
    return code, json.loads(buf.getvalue())


def test_friction_dominated_joints_are_compensated_by_default():
    """xarm7 with its URDF's friction and no rotor inertia: the controller compensates the
    friction, so nothing is left to warn about."""
    code, data = _simulate_json("--robot", "xarm7", "--controller", "pd", "--T", "0.1")
    assert code == 0
    assert data["friction"]["damping"] == [10.0, 10.0, 5.0, 5.0, 5.0, 2.0, 2.0]
    assert not any("dominates" in w for w in data["design_warnings"])


def test_friction_dominated_joints_left_uncompensated_are_named_with_the_fix():
    code, data = _simulate_json(
        "--robot", "xarm7", "--controller", "pd", "--T", "0.1", "--friction-compensation", "off"
    )
    assert code == 0
    warned = [w for w in data["design_warnings"] if "dominates" in w]
    assert "joint joint7" in [w.split(":")[0] for w in warned]
    assert all("--friction-compensation on" in w and "--armature" in w for w in warned)
