"""Meshes: read only from the URDF's folder and its packages' folders (or an allowed folder), and
a mesh that cannot be read is left out of the view with a warning, never a traceback."""

from __future__ import annotations

import struct
import warnings
from pathlib import Path

import numpy as np
import pytest

import hoctl
from hoctl.cli import main
from hoctl.robot.meshes import mesh_problem
from hoctl.robot.urdf import read_urdf

URDF = """<?xml version="1.0"?>
<robot name="meshy">
  <link name="base"/>
  <link name="arm">
    <inertial><mass value="1.0"/><origin xyz="0 0 0.1"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="{mesh}"/></geometry></visual>
  </link>
  <link name="tip">
    <inertial><mass value="0.5"/><origin xyz="0 0 0.05"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><box size="0.05 0.05 0.1"/></geometry></visual>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="arm"/><child link="tip"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
</robot>
"""


def binary_stl(triangles: int = 2) -> bytes:
    body = b"".join(
        struct.pack("<12fH", *np.arange(12, dtype=float) * 0.01, 0) for _ in range(triangles)
    )
    return b"\0" * 80 + struct.pack("<I", triangles) + body


def write_arm(folder: Path, mesh_ref: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "arm.urdf"
    path.write_text(URDF.format(mesh=mesh_ref))
    return path


# ---------------------------------------------------------------- confinement
def test_a_mesh_beside_the_urdf_is_read(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "arm.stl").write_bytes(binary_stl())
    urdf = write_arm(tmp_path, "meshes/arm.stl")
    assert hoctl.load_robot(str(urdf)).nv == 2
    assert read_urdf(urdf).meshes == (str((tmp_path / "meshes" / "arm.stl").resolve()),)


@pytest.mark.parametrize("how", ["absolute", "file", "dotdot", "symlink"])
def test_a_mesh_outside_the_urdf_folder_is_refused(tmp_path, how):
    private = tmp_path / "private"
    private.mkdir()
    (private / "secret.stl").write_bytes(binary_stl())
    arm_dir = tmp_path / "robot"
    arm_dir.mkdir()
    ref = {
        "absolute": str(private / "secret.stl"),
        "file": f"file://{private / 'secret.stl'}",
        "dotdot": "../private/secret.stl",
        "symlink": "link.stl",
    }[how]
    if how == "symlink":
        (arm_dir / "link.stl").symlink_to(private / "secret.stl")
    urdf = write_arm(arm_dir, ref)
    with pytest.raises(hoctl.URDFError, match=r"outside the folders meshes are read from") as e:
        hoctl.load_robot(str(urdf))
    assert str((private / "secret.stl").resolve()) in str(e.value)
    assert "--allow-mesh-dir" in str(e.value)
    assert hoctl.load_robot(str(urdf), allow_mesh_dirs=[private]).nv == 2  # explicitly allowed
    doc = read_urdf(urdf, allow_mesh_dirs=[private])
    assert doc.meshes == (str((private / "secret.stl").resolve()),)


def test_package_uri_cannot_climb_out_of_its_package(tmp_path):
    pkgs = tmp_path / "pkgs"
    (pkgs / "arm_pkg" / "meshes").mkdir(parents=True)
    (pkgs / "arm_pkg" / "meshes" / "arm.stl").write_bytes(binary_stl())
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "file.stl").write_bytes(binary_stl())
    ok = write_arm(tmp_path / "a", "package://arm_pkg/meshes/arm.stl")
    assert read_urdf(ok, package_dirs=[pkgs]).meshes
    bad = write_arm(tmp_path / "b", "package://arm_pkg/../../elsewhere/file.stl")
    with pytest.raises(hoctl.URDFError, match="outside the folders"):
        hoctl.load_robot(str(bad), package_dirs=[pkgs])


def test_cli_allow_mesh_dir(tmp_path, capsys):
    private = tmp_path / "private"
    private.mkdir()
    (private / "secret.stl").write_bytes(binary_stl())
    urdf = write_arm(tmp_path / "robot", str(private / "secret.stl"))
    assert main(["info", str(urdf)]) == 2
    err = capsys.readouterr().err
    assert "outside the folders" in err and len(err.strip().splitlines()) == 1
    assert main(["info", str(urdf), "--allow-mesh-dir", str(private)]) == 0
    assert main(["info", str(urdf)]) == 2  # the permission does not outlive the call


def test_example_robot_data_arms_still_load():
    for name in ("ur5", "panda"):
        _, geom = hoctl.load_robot(name).visual_model()
        assert sum(bool(g.meshPath) for g in geom.geometryObjects) >= 5


# ---------------------------------------------------------------- unreadable meshes
@pytest.mark.parametrize(
    ("name", "data", "reason"),
    [
        ("empty.stl", b"", "is empty"),
        ("garbage.stl", b"\x13\x37" * 500, "not a valid STL"),
        ("short.stl", binary_stl(20)[:-7], "not a valid STL"),
        ("ascii.stl", b"solid x\n facet normal 0 0 1\n", "truncated or malformed ASCII"),
        ("bad.dae", b"<COLLADA><library_geometries>", "not well-formed"),
        ("html.dae", b"<html></html>", "not Collada"),
        ("dtd.dae", b'<!DOCTYPE x [<!ENTITY a "b">]><COLLADA/>', "DTD or entities"),
        ("bin.obj", b"\xff\xfe\x00" * 10, "not a text OBJ"),
        ("none.obj", b"# nothing\n", "without vertices or faces"),
    ],
)
def test_mesh_problem_names_the_defect(tmp_path, name, data, reason):
    path = tmp_path / name
    path.write_bytes(data)
    assert reason in (mesh_problem(path) or "")


def test_good_meshes_pass(tmp_path):
    (tmp_path / "a.stl").write_bytes(binary_stl(3))
    (tmp_path / "b.stl").write_bytes(b"solid s\nfacet normal 0 0 1\nendfacet\nendsolid s\n")
    (tmp_path / "c.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "d.dae").write_text(
        '<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema"/>'
    )
    assert [mesh_problem(tmp_path / n) for n in ("a.stl", "b.stl", "c.obj", "d.dae")] == [None] * 4


@pytest.mark.parametrize("mesh", ["garbage.stl", "bad.dae"])
def test_play_html_leaves_an_unreadable_mesh_out_with_a_warning(tmp_path, capsys, mesh):
    data = {"garbage.stl": b"\x13\x37" * 500, "bad.dae": b"<COLLADA><oops"}[mesh]
    (tmp_path / mesh).write_bytes(data)
    urdf = write_arm(tmp_path, mesh)
    robot = hoctl.load_robot(str(urdf))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _, geom = robot.visual_model()
    assert any("left out of the view" in str(w.message) for w in caught)
    assert len(geom.geometryObjects) == 1  # the tip's box is still there
    out = tmp_path / "o"
    assert (
        main(
            [
                "simulate",
                "--robot",
                str(urdf),
                "--controller",
                "pd",
                "--T",
                "0.2",
                "--uncertainty",
                "exact",
                "--disturbance",
                "none",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    (result,) = out.glob("*.npz")
    page = tmp_path / "p.html"
    capsys.readouterr()
    assert main(["play", str(result), "--html", str(page)]) == 0
    assert page.stat().st_size > 1000 and "Traceback" not in capsys.readouterr().err
