"""The joint friction a controller knows and compensates (docs/controllers.md, "Joint
friction"): the law and its timing over a control period, the modes that know it, a plant step
that moves a friction-dominated joint as asked, the compiled loop = the NumPy loop, results that
rebuild their controller, and the options that choose it."""

from __future__ import annotations

import numpy as np
import pytest

import hoctl
from hoctl.controllers import Knowledge, KnownFriction, as_knowledge
from hoctl.errors import HoctlError
from hoctl.scenario import Scenario

ONE_JOINT = """<?xml version="1.0"?>
<robot name="wrist">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0"/><mass value="0.1"/>
    <inertia ixx="{I}" iyy="{I}" izz="{I}" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="5"/>
    <dynamics damping="{b}" friction="{f}"/></joint>
</robot>
"""


def one_joint(tmp_path, inertia, damping, coulomb=0.0):
    path = tmp_path / f"wrist_{inertia}_{damping}_{coulomb}.urdf"
    path.write_text(ONE_JOINT.format(I=inertia, b=damping, f=coulomb))
    return hoctl.load_robot(path)


def test_the_law_and_its_timing(tmp_path):
    robot = one_joint(tmp_path, 1e-4, 2.0, 0.5)
    k = KnownFriction.of("urdf", robot)
    assert k.damping.tolist() == [2.0] and k.coulomb.tolist() == [0.5]
    np.testing.assert_allclose(k.inertia, [1e-4])
    dq = np.array([0.03])
    np.testing.assert_allclose(k.torque(dq), 2.0 * 0.03 + 0.5 * np.tanh(3.0), rtol=1e-15)
    # a joint its friction holds (x = c h / m = 20 and more): the final velocity, q̇ + h a
    a, h = np.array([40.0]), 1e-3
    v_end = dq + h * a
    np.testing.assert_allclose(k.torque(dq, a, h), 2.0 * v_end + 0.5 * np.tanh(v_end / 0.01),
                               rtol=0.06)  # fmt: skip
    # a joint its inertia moves (x → 0): the period's mean velocity, q̇ + h a / 2
    light = KnownFriction(np.array([1e-3]), np.array([0.0]), 0.01, np.array([10.0]))
    np.testing.assert_allclose(light.torque(dq, a, h), 1e-3 * (dq + 0.5 * h * a), rtol=1e-6)


@pytest.mark.parametrize(("inertia", "damping"), [(1e-4, 2.0), (1e-2, 0.5), (1.0, 0.1)])
def test_one_period_moves_the_joint_as_asked(tmp_path, inertia, damping):
    """The plant over one 1 ms control period (in 20 steps, each accurate for the stiff
    friction): with the compensation the velocity changes by h a (within 3 %), whatever m / b;
    without it, a joint whose friction time constant is 20 times below the period moves ~1/20
    of that."""
    robot = one_joint(tmp_path, inertia, damping)
    plant = hoctl.PinocchioPlant(robot, friction="urdf")
    known = Knowledge.exact(robot)
    blind = Knowledge.exact(robot, friction="none")
    h, a = 1e-3, np.array([5.0])
    q0, dq0 = np.array([0.1]), np.array([0.2])
    moved = {}
    for name, kn in (("known", known), ("blind", blind)):
        plant.reset(q0, dq0)
        tau = kn.torque(q0, dq0, a, h)
        for _ in range(20):
            assert plant.step(h / 20, tau, np.zeros((3, 1)))
        moved[name] = float(plant.state[1][0] - dq0[0])
    np.testing.assert_allclose(moved["known"], h * a[0], rtol=0.03)
    if damping * h / inertia > 10:
        assert abs(moved["blind"] - h * a[0]) > 0.5 * h * a[0]


def test_every_mode_knows_it():
    z1 = hoctl.load_robot("z1")
    for mode in ("exact", "nominal", "paper"):
        kn = as_knowledge(z1, mode)
        np.testing.assert_array_equal(kn.friction.damping, z1.model.damping[:6])
        np.testing.assert_array_equal(kn.friction.coulomb, z1.model.friction[:6])
        assert kn.rebuild_friction() is None  # the default
        blind = as_knowledge(z1, mode, friction="none")
        assert blind.friction is None and blind.rebuild_friction() == "none"
    assert hoctl.load_robot("ur5").model.damping.sum() == 0
    assert as_knowledge(hoctl.load_robot("ur5"), "exact").friction is None  # nothing to know
    arm = hoctl.load_robot("three_joint_arm")  # the paper's arm: frictionless
    assert as_knowledge(arm, "paper").friction is None


def test_bad_known_friction_is_refused():
    z1 = hoctl.load_robot("z1")
    with pytest.raises(HoctlError, match="'urdf', 'none'"):
        KnownFriction.of("guess", z1)
    with pytest.raises(HoctlError, match="6 damping"):
        KnownFriction.of({"damping": [1.0], "coulomb": [1.0]}, z1)
    with pytest.raises(HoctlError, match="finite and >= 0"):
        KnownFriction.of({"damping": [-1.0] * 6, "coulomb": [0.0] * 6}, z1)
    with pytest.raises(HoctlError, match="missing"):
        KnownFriction.of({"damping": [1.0] * 6}, z1)
    kn = Knowledge.exact(z1)
    with pytest.raises(HoctlError, match="carries its own known friction"):
        as_knowledge(kn, None, friction="none")
    with pytest.raises(HoctlError, match="friction_compensation"):
        Scenario(friction_compensation="sometimes")


def _same(a, b):
    for key in ("q", "dq", "tau", "tau_cmd"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    for key in a.signals:
        np.testing.assert_array_equal(a.signals[key], b.signals[key], err_msg=key)


@pytest.mark.parametrize("name", ["pd", "smc", "hosmc-nna"])
def test_compiled_loop_is_the_numpy_loop(name, monkeypatch):
    import hoctl.sim.compiled as compiled_mod

    z1 = hoctl.load_robot("z1")
    sc = Scenario.for_robot(z1, T=0.3, uncertainty="nominal")
    ctrl = sc.controller(name, z1)
    assert ctrl.knowledge.friction is not None
    runs = []
    real = compiled_mod._single_loop, compiled_mod._batch_loop
    monkeypatch.setattr(compiled_mod, "_single_loop", lambda *a: runs.append(1) or real[0](*a))
    monkeypatch.setattr(compiled_mod, "_batch_loop", lambda *a: runs.append(2) or real[1](*a))
    _same(sc.run(ctrl, z1, compiled=True), sc.run(ctrl, z1, compiled=False))
    ref = sc.build_reference(z1)
    q0 = ref.evaluate(np.zeros(1))[0][0] + np.array([[0.04], [-0.03]]) * np.ones(6)
    kw = {"T": 0.3, "q0": q0, "batch": 2}
    _same(hoctl.simulate(z1, ctrl, ref, compiled=True, **kw),
          hoctl.simulate(z1, ctrl, ref, compiled=False, **kw))  # fmt: skip
    assert runs == [1, 2]


def test_the_compensation_is_what_makes_the_wrist_follow():
    """xarm7's wrist (b = 2 N·m·s/rad on 1.4e-4 kg·m²) in the nominal mode: compensated, PD
    keeps every joint within 2e-3 rad late and hosmc within 1e-5; blind to the friction, PD's
    joint 7 misses by more than 5e-2, and hosmc's joints by more than 1e-4."""
    xarm = hoctl.load_robot("xarm7")
    sc = Scenario.for_robot(xarm, T=3.0, uncertainty="nominal")
    blind = sc.replace(friction_compensation="off")
    late = np.arange(3001) * 1e-3 >= 2.0
    assert np.abs(sc.run("pd", xarm).e[late]).max() < 2e-3
    assert np.abs(blind.run("pd", xarm).e[late][:, 6]).max() > 5e-2
    assert np.abs(sc.run("hosmc", xarm).e[late]).max() < 1e-5
    assert np.abs(blind.run("hosmc", xarm).e[late]).max() > 1e-4


def test_a_result_rebuilds_its_controller():
    """A plant friction other than the URDF's: the result's parameters carry the friction the
    controller knew, and rebuild the same controller."""
    from hoctl.sim import Friction

    xarm = hoctl.load_robot("xarm7")
    sc = Scenario.for_robot(xarm, T=0.05, friction=Friction(damping={"joint7": 0.5}))
    result = sc.run("hosmc", xarm)
    params = dict(result.meta["params"])
    expected = [10.0, 10.0, 5.0, 5.0, 5.0, 2.0, 0.5]
    assert params["known_friction"]["damping"] == expected
    rebuilt = hoctl.make_controller("hosmc", xarm, **params)
    np.testing.assert_array_equal(rebuilt.knowledge.friction.damping, expected)
    np.testing.assert_array_equal(sc.run(rebuilt, xarm).tau_cmd, result.tau_cmd)
    default = sc.replace(friction="urdf").run("hosmc", xarm)
    assert "known_friction" not in default.meta["params"]  # the URDF's: the default


def test_a_frictionless_plant_is_not_compensated():
    z1 = hoctl.load_robot("z1")
    sc = Scenario.for_robot(z1, uncertainty="exact", friction="none")
    assert sc.controller("hosmc", z1).knowledge.friction is None
    on = Scenario.for_robot(z1)
    np.testing.assert_array_equal(on.controller("pd", z1).knowledge.friction.damping,
                                  z1.model.damping[:6])  # fmt: skip
    assert Scenario.for_robot(z1, friction_compensation="off", uncertainty="exact").controller(
        "pd", z1).knowledge.friction is None  # fmt: skip


def test_the_option_from_the_command_line_and_a_scenario_file(tmp_path):
    from hoctl.cli import main
    from hoctl.scenario import load_scenario

    path = tmp_path / "s.toml"
    path.write_text('[robot]\nname = "z1"\n[friction]\ncompensation = "off"\n')
    assert load_scenario(path).friction_compensation == "off"
    path.write_text('[robot]\nname = "z1"\n[friction]\ncompensation = "auto"\n')
    assert load_scenario(path).friction_compensation == "auto"
    path.write_text('[robot]\nname = "z1"\n')
    assert load_scenario(path).friction_compensation == "auto"
    path.write_text('[robot]\nname = "z1"\n[friction]\ncompensation = "always"\n')
    with pytest.raises(HoctlError, match="compensation"):
        load_scenario(path)
    assert main(["simulate", "--robot", "z1", "--controller", "pd", "--T", "0.05",
                 "--friction-compensation", "off", "--out", str(tmp_path)]) == 0  # fmt: skip
    r = hoctl.sim.SimResult.load(tmp_path / "pd.npz")
    assert r.meta["params"]["known_friction"] == "none"
    assert r.meta["scenario"]["friction_compensation"] == "off"


def test_auto_leaves_the_compensation_out_against_a_constraint(tmp_path):
    """friction_compensation="auto" (the default): on against hoctl's smooth law; off against a
    Coulomb friction that is a constraint (hoctl's stick-slip law, a MuJoCo plant), since there
    the compensation's slope f_c / v_s at rest is a negative damping; a viscous-only friction is
    the same law on every plant and stays compensated; "on"/"off" decide outright."""
    from hoctl.scenario import PlantChoice
    from hoctl.sim import Friction

    z1 = hoctl.load_robot("z1")
    smooth = Scenario.for_robot(z1)
    assert smooth.friction_compensation == "auto" and not smooth.coulomb_constraint(z1)
    assert smooth.compensates_friction(z1) and smooth.known_friction(z1) == "urdf"
    assert "(auto)" in smooth.compensation_line(z1)
    stick = smooth.replace(friction="stick-slip")
    mj = smooth.replace(plant=PlantChoice(kind="mujoco"))
    for sc in (stick, mj):
        assert sc.coulomb_constraint(z1) and not sc.compensates_friction(z1)
        assert sc.known_friction(z1) == "none"
        assert sc.controller("hosmc", z1).knowledge.friction is None
        assert "auto:" in sc.compensation_line(z1) and "is a constraint" in sc.compensation_line(z1)
        forced = sc.replace(friction_compensation="on")
        assert forced.compensates_friction(z1)
        assert forced.controller("hosmc", z1).knowledge.friction is not None
        assert not sc.replace(friction_compensation="off").compensates_friction(z1)
    viscous = mj.replace(friction=Friction(coulomb=0.0))
    assert not viscous.coulomb_constraint(z1) and viscous.compensates_friction(z1)
    assert not smooth.replace(friction="none").coulomb_constraint(z1)
    assert smooth.replace(friction="none").compensation_line(z1).startswith("nothing")


def test_forced_compensation_against_a_constraint_is_named_by_the_design():
    """Forced on against a constraint, the design names, in one warning, each joint whose
    velocity the compensation's negative damping f_c / v_s grows e-fold (m v_s / f_c) within the
    control period; auto gives no such warning and counts the whole Coulomb friction as
    unknown (a larger bound than the smooth plant's, where the compensation cancels it)."""
    z1 = hoctl.load_robot("z1")
    stick = Scenario.for_robot(z1, friction="stick-slip", T=2.0)
    forced = stick.replace(friction_compensation="on").design_controller("hosmc", z1)
    warned = [w for w in forced.warnings if "is a constraint" in w]
    assert len(warned) == 1 and "will likely diverge" in warned[0]
    kn = stick.replace(friction_compensation="on").controller("hosmc", z1).knowledge.friction
    fold = forced.bounds.inertia_min * kn.velocity_scale / kn.coulomb
    named = [n for n, f in zip(z1.joint_names, fold, strict=True) if f < 1e-3]
    assert named and all(f"{n} (" in warned[0] for n in named)
    assert all(f"{n} (" not in warned[0] for n in z1.joint_names if n not in named)
    auto = stick.design_controller("hosmc", z1)
    assert not any("is a constraint" in w for w in auto.warnings)
    smooth = Scenario.for_robot(z1, T=2.0).design_controller("hosmc", z1)
    assert np.all(auto.bounds.unknown >= smooth.bounds.unknown)


def test_the_compensation_is_printed_and_in_the_json(capsys):
    import json

    from hoctl.cli import main

    args = ["simulate", "--robot", "z1", "--controller", "pd", "--T", "0.05"]
    assert main([*args, "--friction-model", "stick-slip", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["friction_compensation"]["setting"] == "auto"
    assert data["friction_compensation"]["on"] is False
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "friction compensation: the plant's friction, smooth law v_s = 0.01 (auto)" in out
