"""Loading robots: names, paths, joint selection, armature, meshes, packaging."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import hoctl

PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))

REPO = Path(__file__).resolve().parents[1]
BUNDLED = REPO / "urdf" / "three_joint_arm.urdf"


def test_bundled_by_name_and_by_path_agree(arm):
    by_path = hoctl.load_robot(BUNDLED, gravity=9.8)
    q = np.array([0.1, 0.2, 0.3])
    assert_allclose(by_path.mass_matrix(q), arm.mass_matrix(q))
    assert_allclose(by_path.gravity(q), arm.gravity(q))


def test_default_gravity_is_981_for_other_urdf_paths():
    assert_allclose(hoctl.load_robot(BUNDLED).gravity_vector, [0, 0, -9.81])


def test_armature_override_forms(arm):
    assert_allclose(hoctl.load_robot("three_joint_arm", armature=0.0).armature, 0.0)
    assert_allclose(hoctl.load_robot("three_joint_arm", armature=[1, 2, 3]).armature, [1, 2, 3])
    partial = hoctl.load_robot("three_joint_arm", armature={"joint2": 0.5})
    assert_allclose(partial.armature, [5.04, 0.5, 10.54])
    q = np.zeros(3)
    assert_allclose(
        arm.mass_matrix(q) - hoctl.load_robot("three_joint_arm", armature=0.0).mass_matrix(q),
        np.diag([5.04, 10.99, 10.54]),
        atol=1e-12,
    )


def test_ur5_and_panda_load_by_name(ur5, panda7):
    assert ur5.nv == 6 and ur5.joint_names[0] == "shoulder_pan_joint"
    assert_allclose(ur5.effort_limits, [150, 150, 150, 28, 28, 28])
    assert panda7.nv == 7 and panda7.joint_names == PANDA_ARM
    # the fingers are locked and their mass is carried by the last body
    assert set(panda7.description.locked_joints) == {"panda_finger_joint1", "panda_finger_joint2"}


def test_panda_default_locks_mimic_finger():
    full = hoctl.load_robot("panda", lock_grippers=False)
    assert "panda_finger_joint2" not in full.joint_names  # mimic joint locked
    assert "panda_finger_joint1" in full.joint_names
    with pytest.raises(hoctl.InvalidParameterError, match="mimic"):
        hoctl.load_robot("panda", joints=[*PANDA_ARM, "panda_finger_joint2"])


@pytest.mark.parametrize(
    ("name", "gripper"),
    [("panda", "panda_finger_joint1"), ("talos_arm", "gripper_left_joint"), ("z1", "jointGripper")],
)
def test_grippers_are_locked_by_default(name, gripper):
    robot = hoctl.load_robot(name)
    assert gripper not in robot.joint_names and robot.description.gripper_locked == (gripper,)
    assert gripper in hoctl.load_robot(name, lock_grippers=False).joint_names
    assert gripper in hoctl.load_robot(name, joints=[*robot.joint_names, gripper]).joint_names


@pytest.mark.parametrize("name", ["so100", "so101"])
def test_fixed_base_welds_a_floating_base(name):
    with pytest.raises(hoctl.InvalidParameterError, match="fixed_base=True"):
        hoctl.load_robot(name)
    robot = hoctl.load_robot(name, fixed_base=True)
    assert robot.joint_names == (
        "shoulder_pan",
        "shoulder_lift",
        "elbow_flex",
        "wrist_flex",
        "wrist_roll",
    )
    assert robot.description.gripper_locked == ("gripper",)  # a joint named like its link
    assert np.all(np.isfinite(robot.gravity(np.zeros(5))))


def test_fixed_base_on_a_fixed_base_robot_is_refused():
    with pytest.raises(hoctl.InvalidParameterError, match="has a fixed base already"):
        hoctl.load_robot("ur5", fixed_base=True)


def test_joint_subset_of_ur5_equals_locked_full_model(ur5):
    sub = hoctl.load_robot(
        "ur5", joints=["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"]
    )
    assert sub.nv == 3
    rng = np.random.default_rng(0)
    q3, dq3 = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    q6 = np.r_[q3, 0.0, 0.0, 0.0]
    dq6 = np.r_[dq3, 0.0, 0.0, 0.0]
    # the sub-model's dynamics are the full model's restricted to the first 3 joints
    assert_allclose(sub.mass_matrix(q3), ur5.mass_matrix(q6)[:3, :3], atol=1e-10)
    assert_allclose(sub.nonlinear_effects(q3, dq3), ur5.nonlinear_effects(q6, dq6)[:3], atol=1e-10)


def test_q_locked_sets_the_locked_posture(ur5):
    names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"]
    wrist = {"wrist_1_joint": 0.5, "wrist_2_joint": -0.4, "wrist_3_joint": 0.3}
    by_map = hoctl.load_robot("ur5", joints=names, q_locked=wrist)
    by_seq = hoctl.load_robot("ur5", joints=names, q_locked=[0.5, -0.4, 0.3])
    q3 = np.array([0.1, -0.7, 0.9])
    q6 = np.r_[q3, 0.5, -0.4, 0.3]
    assert_allclose(by_map.gravity(q3), ur5.gravity(q6)[:3], atol=1e-10)
    assert_allclose(by_seq.gravity(q3), by_map.gravity(q3), atol=1e-12)
    with pytest.raises(hoctl.InvalidParameterError, match="locked joints are"):
        hoctl.load_robot("ur5", joints=names, q_locked={"elbow_joint": 0.1})
    with pytest.raises(hoctl.InvalidParameterError, match="3 joints are locked"):
        hoctl.load_robot("ur5", joints=names, q_locked=[0.1])


def test_list_robots_contains_bundled_and_erd():
    robots = {r.name: r for r in hoctl.list_robots()}
    assert robots["three_joint_arm"].origin == "bundled"
    assert robots["ur5"].origin == "example-robot-data" and not robots["ur5"].floating_base
    assert robots["talos"].floating_base
    fixed = {r.name for r in hoctl.list_robots(include_floating=False)}
    assert "panda" in fixed and "talos" not in fixed


@pytest.mark.parametrize(
    "name", [r.name for r in hoctl.list_robots(include_floating=False) if r.origin != "bundled"]
)
def test_every_fixed_base_example_robot_loads(name):
    """Real published URDFs load (with warnings for their sloppy inertias, never a crash)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", hoctl.HoctlWarning)
        try:
            robot = hoctl.load_robot(name)
        except hoctl.InvalidParameterError as exc:  # massless gripper joints: refused, named
            assert "move no mass" in str(exc) and "joints=" in str(exc)
            return
    q = np.zeros(robot.nv)
    assert np.isfinite(robot.gravity(q)).all()
    assert np.linalg.eigvalsh(robot.mass_matrix(q)).min() > 0


def test_massless_joint_is_refused_with_its_name():
    with pytest.raises(hoctl.InvalidParameterError, match=r"move no mass") as info:
        # arm locked pointing straight up: every point mass sits on the joint-1 axis
        hoctl.load_robot(
            "three_joint_arm", armature=0.0, joints=["joint1"], q_locked={"joint2": np.pi / 2}
        )
    assert "joint1" in str(info.value)
    ok = hoctl.load_robot("three_joint_arm", joints=["joint1"], q_locked={"joint2": np.pi / 2})
    assert ok.mass_matrix(np.zeros(1))[0, 0] > 5.0


def test_floating_base_robot_needs_joints():
    with pytest.raises(hoctl.InvalidParameterError, match="floating-base"):
        hoctl.load_robot("solo12")
    leg = hoctl.load_robot("solo12", joints=["FL_HAA", "FL_HFE", "FL_KFE"])
    assert leg.nv == 3


def test_visual_model_builds_for_mesh_and_primitive_arms(arm, ur5, panda7):
    for robot, expect_mesh in ((arm, False), (ur5, True), (panda7, True)):
        model, geom = robot.visual_model()
        assert geom.ngeoms > 0
        has_mesh = any(os.path.isabs(o.meshPath) for o in geom.geometryObjects)
        assert has_mesh == expect_mesh
        for o in geom.geometryObjects:
            if os.path.isabs(o.meshPath):
                assert os.path.isfile(o.meshPath)
        assert max(o.parentJoint for o in geom.geometryObjects) <= model.njoints - 1


def _copy_arm_with_mesh(tmp_path: Path, filename: str) -> Path:
    text = BUNDLED.read_text().replace(
        '<geometry><box size="0.121 0.04 0.04"/></geometry>',
        f'<geometry><mesh filename="{filename}"/></geometry>',
    )
    out = tmp_path / "urdf" / "arm.urdf"
    out.parent.mkdir(parents=True)
    out.write_text(text)
    return out


def _make_stl(path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\n"
        "endloop\nendfacet\nendsolid t\n"
    )


def test_relative_and_package_meshes_resolve(tmp_path):
    # relative to the URDF's folder
    urdf = _copy_arm_with_mesh(tmp_path / "rel", "meshes/link3.stl")
    _make_stl(urdf.parent / "meshes" / "link3.stl")
    robot = hoctl.load_robot(urdf)
    _, geom = robot.visual_model()
    assert any(o.meshPath.endswith("link3.stl") for o in geom.geometryObjects)
    # package:// with an explicit package dir
    pkg_root = tmp_path / "ws"
    _make_stl(pkg_root / "my_arm" / "meshes" / "link3.stl")
    urdf2 = _copy_arm_with_mesh(tmp_path / "pkg", "package://my_arm/meshes/link3.stl")
    robot2 = hoctl.load_robot(urdf2, package_dirs=[pkg_root])
    assert any(m.endswith("link3.stl") for m in robot2.description.xml.split('"'))


def test_missing_mesh_lists_paths_searched(tmp_path):
    urdf = _copy_arm_with_mesh(tmp_path, "package://nowhere/meshes/missing.stl")
    with pytest.raises(hoctl.URDFError, match=r"not found \(searched ") as info:
        hoctl.load_robot(urdf, package_dirs=[tmp_path / "pkgs"], check_meshes=True)
    assert str(tmp_path / "pkgs" / "nowhere" / "meshes" / "missing.stl") in str(info.value)
    # dynamics-only loading without the mesh, silently, on request
    robot = hoctl.load_robot(urdf, check_meshes=False)
    assert robot.nv == 3


def test_missing_meshes_never_block_the_dynamics(tmp_path, capfd):
    """By default a mesh that cannot be found is left out with one warning per load (not per
    element) naming the files and the folders searched, and nothing from urdfdom's C++ parser
    reaches the terminal; the robot's dynamics are the mesh-free ones."""
    text = BUNDLED.read_text()
    for k, box in enumerate(("0.121 0.04 0.04", "0.04 0.04 0.2", "0.05 0.05 0.05")):
        text = text.replace(f'<geometry><box size="{box}"/></geometry>',
                            f'<geometry><mesh filename="package://gone/m{k}.STL"/></geometry>')  # fmt: skip
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(text)
    capfd.readouterr()
    with pytest.warns(hoctl.HoctlWarning) as record:
        robot = hoctl.load_robot(urdf)
    ours = [str(w.message) for w in record if "mesh file(s) not found" in str(w.message)]
    assert len(ours) == 1, ours
    assert "package://gone/m" in ours[0] and "--package-dir" in ours[0]
    assert "Error" not in capfd.readouterr().err  # urdfdom's lines for dropped elements
    plain = hoctl.load_robot("three_joint_arm")
    q = np.array([0.3, -0.2, 0.5])
    np.testing.assert_allclose(robot.mass_matrix(q), plain.mass_matrix(q), rtol=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # "none": no mesh read, no warning
        assert hoctl.load_robot(urdf, check_meshes="none").nv == 3
    with pytest.raises(hoctl.InvalidParameterError, match="check_meshes must be"):
        hoctl.load_robot(urdf, check_meshes="maybe")


def _mesh_urdf(urdf: Path, filename: str) -> Path:
    """The bundled arm at ``urdf`` with one link drawn by the mesh ``filename``."""
    urdf.parent.mkdir(parents=True, exist_ok=True)
    urdf.write_text(BUNDLED.read_text().replace(
        '<geometry><box size="0.121 0.04 0.04"/></geometry>',
        f'<geometry><mesh filename="{filename}"/></geometry>',
    ))  # fmt: skip
    return urdf


def _found(robot) -> list[str]:
    _, geom = robot.visual_model()
    return [o.meshPath for o in geom.geometryObjects if o.meshPath.lower().endswith(".stl")]


@pytest.mark.parametrize(
    ("layout", "filename", "mesh"),
    [
        # the URDF inside its own package, meshes with an upper-case extension on disk
        ("my_arm/urdf/arm.urdf", "package://my_arm/meshes/link3.stl", "my_arm/meshes/link3.STL"),
        # a sibling package of a workspace
        ("ws/arm_description/urdf/arm.urdf", "package://arm_meshes/link3.stl",
         "ws/arm_meshes/link3.stl"),
        # a CAD export whose folder was renamed: meshes/ beside the URDF's folder
        ("arm-main/urdf/arm.urdf", "package://arm_exported/meshes/link3.STL",
         "arm-main/meshes/link3.STL"),
        # someone's absolute path, the meshes copied beside the URDF
        ("copy/arm.urdf", "file:///home/someone/ws/arm/meshes/link3.stl", "copy/meshes/link3.stl"),
    ],
)  # fmt: skip
def test_meshes_resolve_as_users_trees_hold_them(tmp_path, layout, filename, mesh):
    urdf = _mesh_urdf(tmp_path / layout, filename)
    _make_stl(tmp_path / mesh)
    with warnings.catch_warnings():
        warnings.simplefilter("error", hoctl.HoctlWarning)
        robot = hoctl.load_robot(urdf)
    assert [Path(p).resolve() for p in _found(robot)] == [(tmp_path / mesh).resolve()]


def test_package_path_from_the_environment_and_confinement(tmp_path, monkeypatch):
    urdf = _mesh_urdf(tmp_path / "u" / "arm.urdf", "package://far_pkg/m/link3.stl")
    _make_stl(tmp_path / "elsewhere" / "far_pkg" / "m" / "link3.stl")
    monkeypatch.setenv("HOCTL_PACKAGE_PATH", str(tmp_path / "elsewhere"))
    assert len(_found(hoctl.load_robot(urdf))) == 1
    # a package named '..' is no folder above the URDF: nothing outside is read
    _make_stl(tmp_path / "secret.stl")
    urdf2 = _mesh_urdf(tmp_path / "v" / "w" / "arm.urdf", "package://../secret.stl")
    with pytest.warns(hoctl.HoctlWarning, match="not found"):
        assert _found(hoctl.load_robot(urdf2)) == []


@pytest.mark.slow
def test_plain_non_editable_install_ships_the_urdf(tmp_path):
    """`pip install .` (not editable) must carry urdf/three_joint_arm.urdf inside the package."""
    if shutil.which("git") is None:
        pytest.skip("git is needed to copy the tree")
    src = tmp_path / "src"
    shutil.copytree(
        REPO,
        src,
        ignore=shutil.ignore_patterns(
            ".git", "*.egg-info", "build", "__pycache__", ".venv", "venv"
        ),
    )
    target = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(src),
        ],
        check=True,
        capture_output=True,
    )
    assert (target / "hoctl" / "urdf" / "three_joint_arm.urdf").is_file()
    shutil.rmtree(src)  # nothing may point back into the source tree
    code = textwrap.dedent(
        """
        import hoctl, numpy as np
        r = hoctl.load_robot("three_joint_arm")
        assert "site" in hoctl.__file__, hoctl.__file__
        print(r.nv, float(r.mass_matrix(np.zeros(3))[0, 0]))
        """
    )
    env = {**os.environ, "PYTHONPATH": str(target)}
    out = subprocess.run(
        [sys.executable, "-c", code],
        env=env,
        cwd=tmp_path,
        check=True,
        capture_output=True,
        text=True,
    )
    nv, m11 = out.stdout.split()
    assert int(nv) == 3
    assert float(m11) == pytest.approx(5.04 + 1.0997 + 0.0380 + 2 * 0.18222, abs=1e-3)


def test_every_command_takes_package_dirs_and_no_meshes(tmp_path, capsys):
    """A URDF as published, its meshes elsewhere: ``hoctl simulate`` (a command that does not
    draw) runs with one warning line; ``--package-dir`` finds them; ``--no-meshes`` reads none."""
    from hoctl.cli import main

    urdf = _mesh_urdf(tmp_path / "download" / "arm.urdf", "package://arm_pkg/meshes/link3.stl")
    _make_stl(tmp_path / "pkgs" / "arm_pkg" / "meshes" / "link3.stl")
    run = ["simulate", "--robot", str(urdf), "--T", "0.2", "--controller", "pd", "--json"]

    def mesh_warnings(args):
        with warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            assert main(args) == 0
        capsys.readouterr()
        return [str(w.message) for w in record if "mesh file(s) not found" in str(w.message)]

    assert len(mesh_warnings(run)) == 1  # one line (the CLI prints hoctl's warnings so)
    assert mesh_warnings([*run, "--package-dir", str(tmp_path / "pkgs")]) == []
    assert mesh_warnings([*run, "--no-meshes"]) == []
    assert mesh_warnings(["info", str(urdf), "--no-meshes"]) == []
    assert "HOCTL_NO_MESHES" not in os.environ  # the command's options do not outlive it
    assert main([*run, "--package-dir", str(tmp_path / "nope")]) == 2
    assert "--package-dir" in capsys.readouterr().err


def test_a_link_whose_mesh_is_missing_is_drawn_as_its_inertia_box(tmp_path):
    """UR5's URDF without its meshes: every link with a visual gets a box of its mass with its
    principal moments of inertia (checked: the box's inertia equals the link's), at its centre of
    mass; collision meshes are left out; the dynamics are UR5's."""
    import example_robot_data as erd
    import pinocchio as pin

    src = Path(erd.getModelPath("/ur_description/urdf/ur5_robot.urdf")) / "ur_description" / "urdf"
    urdf = tmp_path / "ur5_robot.urdf"
    urdf.write_text((src / "ur5_robot.urdf").read_text())
    with pytest.warns(hoctl.HoctlWarning, match="boxes of their inertia"):
        robot = hoctl.load_robot(urdf)
    model, geom = robot.visual_model()
    boxes = [o for o in geom.geometryObjects if isinstance(o.geometry, pin.hppfcl.Box)]
    assert len(boxes) >= 6
    for o in boxes:
        inertia = model.inertias[o.parentJoint]
        if inertia.mass < 1e-6 or o.parentJoint == 0:
            continue
        a, b, c = 2 * np.asarray(o.geometry.halfSide)
        box_moments = inertia.mass / 12 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
        principal = np.linalg.eigvalsh(inertia.inertia)
        # the link's own inertia (a joint may carry several links: compare only single ones)
        if np.allclose(np.sort(box_moments), principal, rtol=1e-4):
            break
    else:
        pytest.fail("no stand-in box has its link's inertia")
    ref = hoctl.load_robot("ur5")
    q = np.linspace(-1, 1, 6)
    np.testing.assert_allclose(robot.mass_matrix(q), ref.mass_matrix(q), rtol=1e-10)


_BARE = """<?xml version="1.0"?>
<robot{name}>
  <link name="base"/><link name="l1"/><link name="l2"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
</robot>
"""


def test_a_urdf_without_inertials_says_so_and_armature_applies_before_the_check(tmp_path, capsys):
    from hoctl.cli import main

    urdf = tmp_path / "bare.urdf"
    urdf.write_text(_BARE.format(name=' name="bare"'))
    with pytest.raises(
        hoctl.URDFError, match=r"no moving link has mass or inertia \(no <inertial>"
    ):
        hoctl.load_robot(urdf)
    assert main(["info", str(urdf)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--armature VALUE" in err and "--joints" not in err
    # the fix the message names works, on the command line too (applied before the check)
    assert hoctl.load_robot(urdf, armature=0.01).mass_matrix(np.zeros(2))[0, 0] >= 0.01
    assert main(["info", str(urdf), "--armature", "0.01"]) == 0
    run = ["simulate", "--robot", str(urdf), "--armature", "0.01", "--T", "0.3",
           "--controller", "pd", "--json"]  # fmt: skip
    assert main(run) == 0


def test_a_robot_without_a_name_is_named_after_its_file(tmp_path):
    urdf = tmp_path / "my_arm.urdf"
    urdf.write_text(_BARE.format(name=""))
    with pytest.warns(hoctl.HoctlWarning, match=r"<robot> has no name; it is called 'my_arm'"):
        robot = hoctl.load_robot(urdf, armature=0.02)
    assert robot.name == "my_arm" and robot.nv == 2
