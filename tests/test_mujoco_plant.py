"""The MuJoCo plant (hoctl.sim.mujoco): MuJoCo's model of the robot's URDF, or somebody else's
MJCF of the same arm, stepped under hoctl's controllers.

- Zero-torque free motion, frictionless, no limit reached, 0.5 s at RK4 0.1 ms: MuJoCo and
  Pinocchio agree within 1e-4 rad on the paper arm, UR5, Panda and Kinova Gen3 (the measured
  agreement is ~1e-11 rad); with the URDF's damping alone within 1e-5; with its Coulomb friction
  (MuJoCo's frictionloss constraint against hoctl's smooth law) the difference is measured and
  stays under the bound docs/mujoco.md states.
- Two MJCF models that differ from their URDF (tests/data/mujoco, written by make_models.py): the
  joint mapping, the offsets, the welded fingers and the bypassed position servos are right, and
  hosmc-nna tracks in the nominal mode within 1e-2 rad.
- hosmc-nna designed on the URDF tracks on the MuJoCo plant of the same URDF within the any-arm
  bound (1e-3 rad) on the paper arm, UR5, Panda and two arms of the real-URDF corpus.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hoctl
from hoctl.errors import HoctlError, InvalidParameterError
from hoctl.sim import Friction, PinocchioPlant

mujoco = pytest.importorskip("mujoco")

from hoctl.sim.mujoco import MujocoPlant  # noqa: E402

DATA = Path(__file__).parent / "data"
MJCF = DATA / "mujoco"
CORPUS = DATA / "real_urdfs"
UR5_OFFSETS = {"shoulder_lift_joint": np.pi / 2, "wrist_1_joint": -np.pi / 2, "wrist_2_joint": 0.3}


def free_posture(robot, friction, seed=0, T=0.5):
    """A posture from which the arm falls for T s (Pinocchio, dt 1 ms) without coming within
    0.05 rad of a limit, and moves at least 0.05 rad (searched with a fixed seed)."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.position_limits
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    plant, n = PinocchioPlant(robot, friction=friction), robot.nv
    td = np.zeros((3, n))
    for _ in range(200):
        q0 = lo + (hi - lo) * (0.15 + 0.7 * rng.random(n))
        plant.reset(q0, np.zeros(n))
        for _ in range(round(T / 1e-3)):
            plant.step(1e-3, np.zeros(n), td)
            q = plant.state[0]
            if ((q < lo + 0.05) | (q > hi - 0.05)).any():
                break
        else:
            if np.abs(q - q0).max() > 0.05:
                return q0
    raise AssertionError(f"no free-fall posture of {robot.name} stays inside its limits")


def free_motion(robot, plant_mj, friction, T=0.5, dt=1e-4):
    """Zero torque for T s on both plants from the same posture: (q_mujoco, q_pinocchio, q0)."""
    n = robot.nv
    q0 = free_posture(robot, friction)
    pin_plant = PinocchioPlant(robot, friction=friction)
    for p in (plant_mj, pin_plant):
        p.reset(q0, np.zeros(n))
    td = np.zeros((3, n))
    for _ in range(round(T / dt)):
        plant_mj.step(dt, np.zeros(n), td)
        pin_plant.step(dt, np.zeros(n), td)
    return plant_mj.state[0], pin_plant.state[0], q0


@pytest.fixture(scope="module")
def kinova():
    return hoctl.load_robot(str(CORPUS / "kinova_gen3_7dof.urdf"), check_meshes="none")


@pytest.mark.parametrize("name", ["three_joint_arm", "ur5", "panda", "kinova"])
def test_free_motion_agrees_with_pinocchio(name, kinova):
    robot = kinova if name == "kinova" else hoctl.load_robot(name)
    plant = MujocoPlant(robot, friction="none", integrator="rk4")
    q_mj, q_pin, q0 = free_motion(robot, plant, "none")
    assert np.abs(q_pin - q0).max() > 0.05  # it did fall
    assert np.abs(q_mj - q_pin).max() < 1e-4, np.abs(q_mj - q_pin).max()


def test_a_prismatic_joint_maps_and_falls_as_on_pinocchio():
    """The SCARA-like RRPR arm: MuJoCo's anchor of a slide joint is where its body sits before
    the slide's own travel (Pinocchio's placement includes it); the chains then agree at every
    posture, and the quill falls under gravity on both plants alike (0.1 s, zero torque)."""
    robot = hoctl.load_robot(str(Path(__file__).parent / "data" / "scara" / "scara_rrpr.urdf"))
    plant = MujocoPlant(robot, friction="none", integrator="rk4")
    assert plant.joint_map.how == "name" and not np.any(plant.joint_map.offset)
    n, td = robot.nv, np.zeros((3, robot.nv))
    q0 = np.array([0.3, -0.5, -0.05, 0.2])
    pin_plant = PinocchioPlant(robot, friction="none")
    for p in (plant, pin_plant):
        p.reset(q0, np.zeros(n))
    for _ in range(1000):
        plant.step(1e-4, np.zeros(n), td)
        pin_plant.step(1e-4, np.zeros(n), td)
    q_mj, q_pin = plant.state[0], pin_plant.state[0]
    np.testing.assert_allclose(q_pin[2], -0.05 - 0.5 * 9.81 * 0.1**2, atol=1e-6)  # free fall
    assert np.abs(q_mj - q_pin).max() < 1e-6


def test_urdf_damping_agrees_and_coulomb_friction_differs_by_the_documented_amount():
    z1 = hoctl.load_robot(str(CORPUS / "unitree_z1.urdf"), check_meshes="none")
    damping_only = Friction(coulomb=0.0)
    q_mj, q_pin, _ = free_motion(z1, MujocoPlant(z1, friction=damping_only), damping_only)
    assert np.abs(q_mj - q_pin).max() < 1e-5
    # Coulomb friction: MuJoCo's frictionloss is a soft constraint, hoctl's law f_c tanh(v/v_s)
    q_mj, q_pin, q0 = free_motion(z1, MujocoPlant(z1), "urdf")
    diff = np.abs(q_mj - q_pin).max()
    assert 1e-3 < diff < 0.1, diff  # docs/mujoco.md: 0.056 rad on Z1 over 0.5 s
    assert diff < 0.2 * np.abs(q_pin - q0).max()


def test_plant_hands_mujoco_the_urdf_friction_armature_and_gravity(arm):
    xarm = hoctl.load_robot(str(CORPUS / "xarm7_gripper.urdf"), check_meshes="none")
    plant = MujocoPlant(xarm.with_armature(0.02))
    m = plant.model
    fr = PinocchioPlant(xarm).friction
    np.testing.assert_allclose(m.dof_damping[plant._dof], fr.damping, rtol=0, atol=0)
    np.testing.assert_allclose(m.dof_frictionloss[plant._dof], fr.coulomb, rtol=0, atol=0)
    np.testing.assert_allclose(m.dof_armature[plant._dof], 0.02, rtol=0, atol=0)
    np.testing.assert_allclose(m.opt.gravity, xarm.gravity_vector)
    paper = MujocoPlant(arm)
    np.testing.assert_allclose(paper.model.opt.gravity, [0, 0, -9.8])  # the paper's 9.8 m/s²
    meta = paper.describe()
    assert meta["mujoco_version"] == mujoco.__version__ and len(meta["sha256"]) == 64
    assert meta["source"] == "urdf" and meta["integrator"] == "mujoco-rk4"
    # the mass matrix MuJoCo builds from the URDF is Pinocchio's (armature included)
    q = np.array([0.3, -0.4, 0.5])
    np.testing.assert_allclose(paper.mass_matrix(q), arm.mass_matrix(q), rtol=1e-9, atol=1e-9)


def test_locked_gripper_joints_are_fixed_at_their_locked_position():
    panda = hoctl.load_robot("panda")  # its finger joints locked (one at 0.001 m)
    plant = MujocoPlant(panda)
    assert plant.model.njnt == 7
    assert any("locked joints fixed" in n for n in plant.notes)
    assert plant.joint_map.anchor_error < 1e-12 and plant.joint_map.com_error < 1e-12
    np.testing.assert_allclose(plant.joint_map.mass_ratio, 1.0, rtol=1e-12)


# ---------------------------------------------------------------- MJCF models
@pytest.fixture(scope="module")
def panda_mjcf():
    robot = hoctl.load_robot("panda")
    return robot, MujocoPlant(robot, str(MJCF / "panda_identified.xml"))


def test_mjcf_panda_mapping_welds_fingers_and_bypasses_the_servos(panda_mjcf):
    _robot, plant = panda_mjcf
    assert plant.joint_map.how == "name"
    assert plant.joint_map.welded == ("panda_finger_joint1", "panda_finger_joint2")
    assert plant.model.nu == 7  # the position servos are there ...
    assert plant.actuator_force_at_zero == 0.0  # ... and act with no force at any control
    assert np.allclose(plant.joint_map.offset, 0.0)
    assert any("mesh(es) whose files are absent" in n for n in plant.notes)
    # the inertia difference is stated, with the armature the robot lacks and the fix
    note = next(n for n in plant.notes if "joint inertia differs" in n)
    assert "panda_joint7" in note and "0.1 kg·m²" in note and "--armature" in note
    meta = plant.describe()
    assert meta["friction"]["damping"] == [1.0] * 7 and meta["friction"]["coulomb"] == [0.3] * 7


def _raw_mujoco_fall(path: Path, q0, T=0.2):
    """The MJCF's passive motion by MuJoCo alone: fingers deleted with what refers to them,
    actuators deleted, contacts off, RK4 at 1 ms."""
    spec = mujoco.MjSpec.from_file(str(path))
    for g in list(spec.geoms):
        if g.type == mujoco.mjtGeom.mjGEOM_MESH:
            spec.delete(g)
    for m in list(spec.meshes):
        spec.delete(m)
    for what in (spec.actuators, spec.equalities, spec.tendons, spec.keys):
        for el in list(what):
            spec.delete(el)
    for j in list(spec.joints):
        if "finger" in j.name:
            spec.delete(j)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.timestep = 1e-3
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    m = spec.compile()
    d = mujoco.MjData(m)
    d.qpos[:] = q0
    for _ in range(round(T / 1e-3)):
        mujoco.mj_step(m, d)
    return d.qpos.copy()


def test_zero_torque_gives_the_mjcf_passive_motion_only(panda_mjcf):
    robot, plant = panda_mjcf
    n = robot.nv
    q0 = np.array([0.2, -0.5, 0.1, -2.0, 0.3, 1.5, 0.4])
    plant.reset(q0, np.zeros(n))
    plant._datas[0].ctrl[:] = 2.0  # the servos pulled toward 2 rad: no effect
    for _ in range(200):
        plant.step(1e-3, np.zeros(n), np.zeros((3, n)))
    expected = _raw_mujoco_fall(MJCF / "panda_identified.xml", q0)
    np.testing.assert_allclose(plant.state[0], expected, rtol=0, atol=1e-12)
    assert np.abs(plant.state[0] - q0).max() > 1e-3  # it moved (gravity against the friction)


def test_mjcf_ur5_joints_mapped_by_order_with_their_offsets_detected(ur5):
    plant = MujocoPlant(ur5, str(MJCF / "ur5_offsets.xml"))
    jm = plant.joint_map
    assert jm.how == "order" and jm.pairs[1] == ("shoulder_lift_joint", "j2")
    assert jm.offset_how == "detected"
    want = np.array([UR5_OFFSETS.get(j, 0.0) for j in ur5.joint_names])
    np.testing.assert_allclose(jm.offset, want, rtol=0, atol=1e-5)  # the file's 6 digits
    assert any("wrist_3_joint cannot be detected" in n for n in plant.notes)
    assert any("shoulder_lift_joint = j2" in n for n in plant.notes)
    # the same arm: its free motion is Pinocchio's in the robot's coordinates
    q_mj, q_pin, _ = free_motion(ur5, plant, "none", T=0.3, dt=1e-3)
    assert np.abs(q_mj - q_pin).max() < 1e-4
    lo, _ = plant.position_limits
    np.testing.assert_allclose(lo, ur5.position_limits[0], atol=1e-5)  # ranges mapped back


def test_given_offsets_and_joint_map_are_used(ur5):
    pairs = {j: f"j{i + 1}" for i, j in enumerate(ur5.joint_names)}
    offsets = {j: v for j, v in UR5_OFFSETS.items()}
    plant = MujocoPlant(ur5, str(MJCF / "ur5_offsets.xml"), joint_map=pairs, joint_offset=offsets)
    assert plant.joint_map.how == "given" and plant.joint_map.offset_how == "given"
    assert plant.joint_map.anchor_error < 1e-5


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"joint_map": "shoulder_pan_joint=j2,shoulder_lift_joint=j1,elbow_joint=j3,"
          "wrist_1_joint=j4,wrist_2_joint=j5,wrist_3_joint=j6"}, "the chains differ"),
        ({"joint_map": "shoulder_pan_joint"}, "ROBOT_JOINT=MUJOCO_JOINT"),
        ({"joint_map": "shoulder_pan_joint=j1"}, "leaves out"),
        ({"joint_map": {"shoulder_pan_joint": "nope"}}, "leaves out|does not have"),
        ({"joint_offset": "elbow_joint=abc"}, "must be a number"),
        ({"joint_offset": "none"}, "the chains differ"),
        ({"integrator": "verlet"}, "integrator must be one of"),
        ({"timestep": -1.0}, "timestep must be > 0"),
        ({"friction": "none"}, "has its own joint friction"),
    ],
)  # fmt: skip
def test_bad_mappings_are_refused_clearly(ur5, kwargs, match):
    with pytest.raises(InvalidParameterError, match=match):
        MujocoPlant(ur5, str(MJCF / "ur5_offsets.xml"), **kwargs)


def test_a_chain_of_another_length_is_refused(arm):
    with pytest.raises(InvalidParameterError, match="do not match the robot's: the robot has 3"):
        MujocoPlant(arm, str(MJCF / "ur5_offsets.xml"))


def test_missing_or_broken_mjcf_files_are_refused(ur5, tmp_path):
    with pytest.raises(InvalidParameterError, match="not found"):
        MujocoPlant(ur5, str(tmp_path / "nope.xml"))
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(InvalidParameterError, match="MuJoCo cannot read"):
        MujocoPlant(ur5, str(bad))
    free = tmp_path / "free.xml"
    free.write_text(
        "<mujoco><worldbody><body><freejoint/><geom size='.1'/>"
        + "".join(f"<body><joint name='j{i}'/><geom size='.1'/>" for i in range(6))
        + "</body>" * 6
        + "</body></worldbody></mujoco>"
    )
    with pytest.raises(InvalidParameterError, match="free or ball joints"):
        MujocoPlant(ur5, str(free))


# ---------------------------------------------------------------- limits, contacts, options
def test_mujoco_enforces_the_joint_limits_and_the_run_reports_them():
    from hoctl.controllers import Controller
    from hoctl.trajectories import Constant

    panda = hoctl.load_robot("panda")

    class Zero(Controller):
        name = "test-zero"

        def __init__(self, model):
            super().__init__(model, uncertainty="exact")

        def compute(self, t, q, dq, ref):
            return np.zeros_like(q)

    q0 = np.array([0.0, 1.6, 0.0, -1.0, 0.0, 1.5, 0.0])  # joint 2 falls onto its 1.7628 limit
    ref = Constant(q0)
    args = {"T": 1.0, "dt": 1e-3, "q0": q0, "check_limits": False, "max_error": 10.0}
    res_mj = hoctl.simulate(MujocoPlant(panda), Zero(panda), ref, **args)
    res_pin = hoctl.simulate(panda, Zero(panda), ref, friction="none", **args)
    assert res_mj.limits_violated and res_pin.limits_violated
    hi = panda.position_limits[1, 1]
    assert res_pin.q[:, 1].max() > hi + 0.5  # hoctl's plant has no stops
    assert res_mj.q[:, 1].max() < hi + 0.05  # MuJoCo's does (a soft constraint)
    events = res_mj.meta["limit_violations"]
    assert events[0]["joint"] == "panda_joint2"
    assert res_mj.meta["plant"]["joint_limits"].startswith("enforced by MuJoCo")


def test_contacts_are_off_by_default_and_on_when_asked(ur5):
    off = MujocoPlant(ur5)
    on = MujocoPlant(ur5, contacts=True)
    flag = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    assert off.model.opt.disableflags & flag and not on.model.opt.disableflags & flag
    assert on.model.ngeom > 0  # UR5's collision meshes (example-robot-data ships them)
    assert off.describe()["contacts"] is False and on.describe()["contacts"] is True


def test_timestep_and_integrator_are_taken_and_recorded(ur5):
    from hoctl.scenario import Scenario

    sc = Scenario.for_robot("ur5", T=0.2)
    fine = sc.run("hosmc-nna", MujocoPlant(ur5, integrator="implicitfast", timestep=2.5e-4))
    assert fine.meta["plant"]["timestep"] == 2.5e-4
    assert fine.meta["integrator"] == "mujoco-implicitfast"
    with pytest.raises(InvalidParameterError, match="must divide"):
        sc.run("pd", MujocoPlant(ur5, timestep=3e-4))


# ---------------------------------------------------------------- the loops
def test_compiled_and_numpy_loops_agree_and_a_batch_equals_single_runs(ur5):
    from hoctl.scenario import Scenario

    sc = Scenario.for_robot("ur5", T=0.5)
    plant = MujocoPlant(ur5)
    fast = sc.run("hosmc-nna", plant, compiled=True)
    slow = sc.run("hosmc-nna", plant, compiled=False)
    np.testing.assert_allclose(fast.q, slow.q, rtol=0, atol=1e-12)
    ctrl = sc.controller("pd", ur5)
    ref = sc.build_reference(ur5)
    q0, _ = sc.initial_state(ur5, ref)
    starts = np.stack([q0, q0 + 0.01])
    batch = hoctl.simulate(plant, ctrl, ref, T=0.3, q0=starts, batch=2)
    for b in range(2):
        one = hoctl.simulate(plant, sc.controller("pd", ur5), ref, T=0.3, q0=starts[b])
        np.testing.assert_allclose(batch.q[:, b], one.q, rtol=0, atol=1e-12)


# ---------------------------------------------------------------- tracking
TRACKING = ["three_joint_arm", "ur5", "panda", "kinova_gen3_7dof.urdf", "drake_iiwa14.urdf"]


def _cli(*args, timeout=600):
    out = subprocess.run(
        [sys.executable, "-m", "hoctl.cli", *args], capture_output=True, text=True, timeout=timeout
    )
    return out.returncode, out.stdout, out.stderr


@pytest.mark.slow
@pytest.mark.parametrize("name", TRACKING)
def test_hosmc_nna_designed_on_the_urdf_tracks_on_mujoco(name):
    robot = str(CORPUS / name) if name.endswith(".urdf") else name
    for mode in ("paper", "nominal"):
        code, out, err = _cli(
            "simulate", "--robot", robot, "--plant", "mujoco", "--controller", "hosmc-nna",
            "--uncertainty", mode, "--T", "5", "--json",
        )  # fmt: skip
        assert code == 0, err[-2000:]
        data = json.loads(out)
        assert data["plant"]["type"] == "mujoco" and not data["diverged"]
        assert max(data["metrics"]["max_error_late"]) <= 1e-3, (name, mode, data["metrics"])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["unitree_z1.urdf", "xarm7_gripper.urdf"])
def test_coulomb_compensation_is_left_out_against_frictionloss(name):
    """The Coulomb compensation f_c tanh(v / v_s) cancels hoctl's smooth friction law, slope
    f_c / v_s at rest included; on MuJoCo's frictionloss (a constraint, no such slope) it is a
    negative damping the light wrist cannot take (docs/controllers.md, "Joint friction"). By
    default (auto) the controllers compensate no friction on MuJoCo and hosmc-nna tracks within
    the any-arm bound, as with --friction-compensation off; forced on, the design names the
    joints and the run diverges, as it did when on was the default."""
    robot = str(CORPUS / name)
    base = ("simulate", "--robot", robot, "--plant", "mujoco", "--T", "5", "--json")
    for extra in ((), ("--friction-compensation", "off")):
        code, out, err = _cli(*base, *extra)
        data = json.loads(out)
        assert code == 0 and not data["diverged"], err[-1000:]
        assert max(data["metrics"]["max_error_late"]) <= 1e-3
        assert data["friction_compensation"]["on"] is False
    assert (
        "auto: MuJoCo's frictionloss is a constraint"
        in json.loads(_cli(*base)[1])["friction_compensation"]["what"]
    )
    code, out, _ = _cli(*base, "--friction-compensation", "on")
    data = json.loads(out)
    assert code == 1 and data["diverged"], data["message"]
    assert data["friction_compensation"]["on"] is True
    warned = [w for w in data["design_warnings"] if "is a constraint" in w]
    assert len(warned) == 1 and "will likely diverge" in warned[0]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("robot", "mjcf", "extra"),
    [
        ("panda", "panda_identified.xml", ["--armature", "0.1"]),
        ("ur5", "ur5_offsets.xml", []),
    ],
)
def test_hosmc_nna_tracks_on_other_models_of_the_arm(robot, mjcf, extra):
    code, out, err = _cli(
        "simulate", "--robot", robot, "--plant", f"mujoco:{MJCF / mjcf}", "--controller",
        "hosmc-nna", "--uncertainty", "nominal", "--T", "5", "--json", *extra,
    )  # fmt: skip
    assert code == 0, err[-2000:]
    data = json.loads(out)
    assert data["plant"]["source"] == "mjcf" and not data["diverged"]
    assert max(data["metrics"]["max_error_late"]) <= 1e-2, data["metrics"]


def test_the_panda_mjcf_defeats_a_controller_that_is_not_told_its_armature():
    """Without --armature the wrist's inertia is 16× the model's: the late error is > 1e-2 rad
    (docs/mujoco.md), and the plant said so before the run."""
    from hoctl.scenario import Scenario

    sc = Scenario.for_robot("panda", T=3.0, uncertainty="nominal")
    robot = sc.load_robot()
    plant = MujocoPlant(robot, str(MJCF / "panda_identified.xml"))
    res = sc.run("hosmc-nna", plant)
    late = res.t >= sc.late_window()
    assert np.abs(res.q - res.q_ref)[late].max() > 1e-2
    assert plant.inertia_ratio[-1] > 10


# ---------------------------------------------------------------- without mujoco
def test_without_mujoco_the_plant_is_one_line_naming_the_extra():
    code = (
        "import sys; sys.modules['mujoco'] = None\n"
        "from hoctl.cli import main\n"
        "sys.exit(main(['simulate', '--plant', 'mujoco', '--T', '0.1']))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 2, out.stderr
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert lines[-1].endswith("pip install 'hoctl[mujoco]'"), out.stderr
    assert "Traceback" not in out.stderr


def test_hoctl_error_without_mujoco_in_python(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(HoctlError, match=r"pip install 'hoctl\[mujoco\]'"):
        MujocoPlant(hoctl.load_robot("three_joint_arm"))


# ---------------------------------------------------------------- studies and playback
def test_perturbed_mujoco_plant_matches_hoctls_perturbed_robot(ur5):
    plant = MujocoPlant(ur5, friction="none")
    kw = {"mass_scale": [1.1, 0.9, 1.2, 0.8, 1.05, 0.95], "payload": 1.0}
    q = np.array([0.3, -0.5, 0.7, 0.1, 0.2, -0.3])
    varied = plant.perturbed(**kw)
    np.testing.assert_allclose(
        varied.mass_matrix(q), ur5.perturbed(**kw).mass_matrix(q), rtol=0, atol=1e-9
    )  # the payload's 1e-10 kg·m² inertia aside
    np.testing.assert_allclose(plant.mass_matrix(q), ur5.mass_matrix(q), atol=1e-12)  # unchanged
    xarm = hoctl.load_robot(str(CORPUS / "xarm7_gripper.urdf"), check_meshes="none")
    scaled = MujocoPlant(xarm.with_armature(0.01)).perturbed(friction_scale=2.0, armature_scale=3.0)
    fr = PinocchioPlant(xarm).friction
    np.testing.assert_allclose(scaled.model.dof_frictionloss, 2 * fr.coulomb)
    np.testing.assert_allclose(scaled.model.dof_damping, 2 * fr.damping)
    np.testing.assert_allclose(scaled.model.dof_armature, 0.03)
    with pytest.raises(InvalidParameterError, match="mass_scale must be > 0"):
        plant.perturbed(mass_scale=0.0)


def test_robustness_study_on_mujoco_reruns_its_worst_sample(tmp_path, capsys):
    from hoctl.cli import main

    out = tmp_path / "study"
    code = main([
        "robustness", "--robot", "ur5", "--plant", "mujoco", "--samples", "3", "--T", "1",
        "--controllers", "pd", "--out", str(out),
    ])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    report = (out / "report.md").read_text()
    assert "Simulated on: MuJoCo's model of the robot's URDF" in report
    study = json.loads((out / "study.json").read_text())
    worst = int(np.argmax([o["max_error_late"] for o in study["outcomes"]["pd"]]))
    command = next(x for x in report.split("`") if x.startswith("hoctl simulate"))
    assert "--plant mujoco" in command and f"study.json:{worst}" in command
    capsys.readouterr()
    assert main([*command.split()[1:], "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["plant"]["type"] == "mujoco"
    late = max(again["metrics"]["max_error_late"])
    assert late == pytest.approx(study["outcomes"]["pd"][worst]["max_error_late"], rel=1e-12)


def test_tuning_on_the_mujoco_plant(tmp_path, capsys):
    from hoctl.cli import main

    code = main([
        "tune", "--robot", "ur5", "--plant", "mujoco", "--particles", "3", "--iters", "1",
        "--horizon", "0.5", "--backend", "serial", "--no-progress", "--out", str(tmp_path / "t"),
    ])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    assert (tmp_path / "t" / "hosmc-nn-ipso.json").is_file()


def test_a_mujoco_run_plays_back_on_the_urdf(tmp_path, capsys):
    pytest.importorskip("meshcat")
    from hoctl.cli import main

    assert main(["simulate", "--robot", "ur5", "--plant", "mujoco", "--T", "0.5",
                 "--out", str(tmp_path)]) in (0, 1)  # fmt: skip
    result = hoctl.SimResult.load(tmp_path / "hosmc-nna.npz")
    assert result.meta["plant"]["type"] == "mujoco"
    assert result.meta["robot"] == "ur5" and result.meta["robot_source"]["name"] == "ur5"
    capsys.readouterr()
    assert main(["play", str(tmp_path / "hosmc-nna.npz"), "--html", str(tmp_path / "p.html")]) == 0
    err = capsys.readouterr().err
    assert "was simulated on" not in err  # the arm is the URDF's: no mismatch warning
    page = (tmp_path / "p.html").read_text()
    assert "MuJoCo" in page  # the page names the plant


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--plant", "bullet"], "--plant takes pinocchio, mujoco or mujoco:FILE.xml"),
        (["--plant", "mujoco:"], "--plant takes pinocchio, mujoco or mujoco:FILE.xml"),
        (["--joint-map", "a=b"], "are options of the MuJoCo plant"),
        (["--plant", "mujoco", "--joint-offset", "joint9=1"], "does not have"),
        (["--plant", "mujoco:/no/such.xml"], "not found"),
        (["--plant", "mujoco", "--payload-change", "0.1:1"], "payload change is made by hoctl"),
    ],
)
def test_cli_plant_flags_refuse_clearly(args, match, capsys):
    from hoctl.cli import main

    assert main(["simulate", "--T", "0.1", *args]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err, err


@pytest.mark.parametrize("backend", ["process", pytest.param("ray", marks=pytest.mark.slow)])
def test_studies_on_mujoco_run_the_same_on_every_backend(backend):
    if backend == "ray":
        pytest.importorskip("ray")
    from hoctl.robustness import study

    sc = hoctl.Scenario.for_robot("ur5", T=0.5, plant=hoctl.scenario.PlantChoice(kind="mujoco"))
    serial = study(sc, controllers=["pd"], n=3, seed=1)
    other = study(sc, controllers=["pd"], n=3, seed=1, backend=backend, workers=2)
    late = [o["max_error_late"] for o in serial.outcomes["pd"]]
    assert late == [o["max_error_late"] for o in other.outcomes["pd"]]
    assert serial.scenario["plant"]["type"] == "mujoco"


def test_a_light_wrist_with_heavy_friction_on_mujoco(tmp_path, capsys):
    """The SCARA-like arm with a light wrist held by friction (b = 0.05, f_c = 0.3 N·m on
    2e-4 kg·m²), on MuJoCo: by default the controllers leave the compensation out and hosmc-nna
    tracks (late error below 1e-3 on every joint); forced on, the design foretells the divergence
    on the wrist before the run, and the run diverges there."""
    from hoctl.cli import main

    text = (Path(__file__).parent / "data" / "scara" / "scara_rrpr.urdf").read_text()
    wrist = '<limit lower="-3.0" upper="3.0" effort="10" velocity="8"/>'
    assert wrist in text
    text = text.replace(wrist, wrist + '<dynamics damping="0.05" friction="0.3"/>')
    urdf = tmp_path / "scara_friction.urdf"
    urdf.write_text(text.replace('izz="0.0001"', 'izz="0.0002"'))
    base = ["simulate", "--robot", str(urdf), "--plant", "mujoco", "--T", "1.5", "--json"]
    assert main(base) == 0
    data = json.loads(capsys.readouterr().out)
    assert not data["diverged"] and max(data["metrics"]["max_error_late"]) < 1e-3
    assert data["friction_compensation"]["on"] is False
    assert main([*base, "--friction-compensation", "on"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["diverged"] and "on joint wrist" in data["message"]
    warned = [w for w in data["design_warnings"] if "is a constraint" in w]
    assert len(warned) == 1 and "joints wrist (" in warned[0]
