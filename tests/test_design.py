"""Controller design from the model: the bounds (known values on the paper's arm), the gains,
the warnings, the soft start, and `hoctl design`."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hoctl
from hoctl.controllers import as_knowledge
from hoctl.controllers.design import DESIGNED, DesignProblem, design, design_bounds


def problem(robot, mode="paper", **kw):
    scenario = (
        hoctl.paper_scenario()
        if robot.name == "three_joint_arm"
        else hoctl.Scenario.for_robot(robot)
    )
    base = scenario.design_problem(robot, mode)
    return DesignProblem(**{**base.__dict__, **kw})


def test_paper_arm_bound_is_the_papers(arm):
    """f + d on the paper's arm: 4.09 rad/s² on joint 2 along the paper scenario (the ε = 5 of its
    scenario file is 1.2 × that), well below 1 on joints 1 and 3."""
    b = design_bounds(problem(arm))
    assert 4.0 < b.unknown[1] < 4.3
    assert b.unknown[0] < 0.2 and b.unknown[2] < 1.0
    np.testing.assert_allclose(b.initial_error, 0.09)
    eps = design("smc", problem(arm)).params["epsilon"]
    # the margin, or reaching the surface (|s(0)| = 10 × 0.09) within 1 s of the 10 s run
    np.testing.assert_allclose(eps, np.maximum(1.2 * b.unknown + 0.05, b.unknown + 0.9))
    assert eps[1] == pytest.approx(5.0, rel=0.01)  # the paper's ε on its joint 2


def test_what_the_controller_knows_sets_the_bound(arm):
    exact = design_bounds(problem(arm, "exact"))
    paper = design_bounds(problem(arm, "paper"))
    nominal = design_bounds(problem(arm, "nominal"))
    # exact: only the disturbance, 0.5 N·m through M⁻¹ (M_22 ≈ 13 kg·m²)
    assert np.all(exact.unknown < 0.2)
    assert np.all(paper.unknown >= exact.unknown)
    # nominal: the 25 % model error of gravity on joint 2, between the two
    assert exact.unknown[1] < nominal.unknown[1] < paper.unknown[1]
    assert as_knowledge(arm, "nominal").model_error == pytest.approx(0.25)


def test_design_is_deterministic_and_covers_every_designed_controller(ur5):
    p = problem(ur5)
    for name in DESIGNED:
        a, b = design(name, p), design(name, p)
        assert a.params.keys() == b.params.keys()
        for k in a.params:
            np.testing.assert_array_equal(np.asarray(a.params[k]), np.asarray(b.params[k]))
        if name.startswith("hosmc-nn-"):  # their Ŵ(0) comes from a file tuned for the paper's arm
            continue
        ctrl = hoctl.make_controller(name, ur5, **a.params, uncertainty="paper")
        assert ctrl.n == 6


def test_stiffness_is_capped_for_the_control_period(ur5):
    d = design("computed-torque", problem(ur5, tolerance=1e-7))
    assert np.all(np.asarray(d.params["kp"]) <= (0.2 / 1e-3) ** 2 + 1e-6)
    assert any("capped" in w for w in d.warnings)


def test_effort_limits_are_checked_before_the_run(tmp_path):
    from test_any_arm import PLANAR

    weak = tmp_path / "weak.urdf"
    weak.write_text(PLANAR.replace('effort="100"', 'effort="2"'))
    robot = hoctl.load_robot(weak)
    # the robot-aware reference hangs the arm where gravity needs less than the limits ...
    scenario = hoctl.Scenario.for_robot(robot)
    assert np.all(np.abs(robot.gravity(np.asarray(scenario.reference.offset))) < 0.8 * 2)
    # ... a reference about the horizontal posture cannot be followed, and the design says so
    from dataclasses import replace

    level = scenario.replace(reference=replace(scenario.reference, offset=[0.0, 0.0]))
    d = design("smc", problem(robot, reference=level.build_reference(robot)))
    assert any("joint j1" in w and "effort limit is 2 N·m" in w for w in d.warnings)
    assert any("joint j2" in w and "switching term" in w for w in d.warnings)


def test_soft_start_ramps_the_gains(arm):
    ctrl = hoctl.make_controller(
        "computed-torque", arm, kp=400.0, kd=40.0, kp0=100.0, kd0=20.0, soft_start=0.5
    )
    p = ctrl.params
    assert p.gains(0.0) == (100.0, 20.0)
    kp, kd = p.gains(0.25)
    assert kp == pytest.approx(250.0) and kd == pytest.approx(30.0)  # 3s² − 2s³ = 1/2
    assert p.gains(0.5) == (p.kp, p.kd) and p.gains(3.0) == (p.kp, p.kd)
    # off by default: the constant law
    plain = hoctl.make_controller("computed-torque", arm)
    assert plain.params.gains(0.0) == (plain.params.kp, plain.params.kd)


def test_designed_controller_rebuilds_from_its_metadata(ur5):
    scenario = hoctl.Scenario.for_robot(ur5, T=1.0)
    first = scenario.run("pd", robot=ur5)
    assert first.meta["design"]["params"].keys() <= first.meta["params"].keys()
    rebuilt = hoctl.make_controller("pd", ur5, **first.meta["params"])
    again = scenario.replace(design=False).run(rebuilt, robot=ur5)
    np.testing.assert_array_equal(again.q, first.q)


def test_unknown_controller_has_no_design(arm):
    with pytest.raises(hoctl.InvalidParameterError, match="no design for controller 'magic'"):
        design("magic", problem(arm))


def test_cli(capsys):
    from hoctl.cli import main

    assert main(["design", "--robot", "ur5", "--controller", "smc", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robot"] == "ur5" and len(out["params"]["epsilon"]) == 6
    assert out["bounds"]["unknown"][1] > 10 and out["warnings"]
    assert main(["design", "--controller", "hosmc"]) == 0
    text = capsys.readouterr().out
    assert "designed parameters" in text and "alpha0" in text and "joint2" in text
    assert main(["design", "--controller", "nope"]) == 2
    assert "no design for controller" in capsys.readouterr().err


def test_design_takes_the_robot_and_scenario_options_of_simulate(capsys):
    """`hoctl design` with simulate's options: the friction, the rotor inertia, the joints."""
    from hoctl.cli import main

    def designed(*flags):
        assert main(["design", "--robot", "xarm7", "--controller", "pd", "--T", "2", *flags,
                     "--json"]) == 0  # fmt: skip
        return json.loads(capsys.readouterr().out)

    blind = designed("--friction-compensation", "off")
    assert any(w.startswith("joint joint7: its friction") for w in blind["warnings"])
    for fix in (["--no-friction"], ["--armature", "joint7=0.01"], []):
        d = designed("--friction-compensation", "off", *fix) if fix else designed()
        assert not any(w.startswith("joint joint7: its friction") for w in d["warnings"]), fix
    four = designed("--joints", "joint1", "joint2", "joint3", "joint4")
    assert four["joint_names"] == ["joint1", "joint2", "joint3", "joint4"]
    assert len(four["params"]["kp"]) == 4


def test_the_table_of_a_friction_arm_shows_per_joint_gain_floors(capsys):
    """On a friction arm the adapted gains' lower bounds are per joint and the upper ones
    common: the table shows them on two rows (the command used to crash on the mixed pair)."""
    from hoctl.cli import main

    assert main(["design", "--robot", "xarm7", "--controller", "hosmc", "--T", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    lower = next(line for line in lines if line.startswith("alpha_bounds (lower)"))
    upper = next(line for line in lines if line.startswith("alpha_bounds (upper)"))
    assert len(lower.split()) == 2 + 7  # the name's two words, then one value per joint
    assert len(upper.split()) == 2 + 1  # one common value
    assert any(line.startswith("beta_bounds (lower)") for line in lines)


def test_a_sign_law_band_beyond_the_divergence_bound_foretells_the_divergence():
    """SMC on xArm7 against MuJoCo's frictionloss: the light wrist's switching gain makes the
    quasi-sliding band ε h / c larger than the bound at which a run counts as diverged (|e(0)| +
    1 rad); the design says the run will likely diverge, and it does, on that joint."""
    from hoctl.scenario import PlantChoice, Scenario

    sc = Scenario.for_robot("xarm7", T=0.5, plant=PlantChoice(kind="mujoco"))
    robot = sc.load_robot()
    d = sc.design_controller("smc", robot)
    doomed = [w for w in d.warnings if "will likely diverge" in w]
    assert len(doomed) == 1 and doomed[0].startswith("joint joint7:")
    assert "beyond the 1.09 rad" in doomed[0]
    others = [w for w in d.warnings if "ε h / c" in w and w not in doomed]
    assert others and all("above the 0.002 aimed at" in w for w in others)
    result = sc.run("smc", robot)
    assert result.diverged and "on joint joint7" in result.message
