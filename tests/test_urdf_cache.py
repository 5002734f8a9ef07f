"""The cache of validated URDF readings: a second load of a file that passed skips yourdfpy and
gives the same document and the same warnings; bad files, edited files, a disabled or unwritable
cache and corrupt entries all read the file afresh."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hoctl
from hoctl.robot import read_urdf, urdf_cache
from hoctl.robot import urdf as urdf_mod

BUNDLED = Path(__file__).resolve().parents[1] / "urdf" / "three_joint_arm.urdf"
ARM_XML = BUNDLED.read_text()
TRIANGLE = ARM_XML.replace(
    '<mass value="10.764"/>\n      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
    '<mass value="10.764"/>\n      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.5"/>',
)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("XDG_CACHE_HOME", str(folder))
    monkeypatch.delenv("HOCTL_URDF_CACHE", raising=False)
    return folder / "hoctl" / "urdf"


def _no_yourdfpy(monkeypatch):
    def refuse(data, where):
        raise AssertionError("yourdfpy was called")

    monkeypatch.setattr(urdf_mod, "_yourdfpy_model", refuse)


def _same(a, b):
    assert a.name == b.name and a.joints == b.joints and a.link_masses == b.link_masses
    assert a.xml == b.xml and a.armature == b.armature
    assert a.link_inertials.keys() == b.link_inertials.keys()
    for key, (m, o, i) in a.link_inertials.items():
        m2, o2, i2 = b.link_inertials[key]
        assert m == m2
        np.testing.assert_array_equal(o, o2)
        np.testing.assert_array_equal(i, i2)


def test_a_second_read_comes_from_the_cache_and_equals_the_first(cache, monkeypatch, tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(ARM_XML)
    first = read_urdf(path)
    assert len(list(cache.glob("*.json"))) == 1
    _no_yourdfpy(monkeypatch)
    second = read_urdf(path)
    _same(first, second)
    robot = hoctl.load_robot(path)  # the whole load, from the cached reading
    assert robot.nv == 3


def test_panda_from_example_robot_data_reads_the_same_from_the_cache(cache, monkeypatch):
    first = hoctl.load_robot("panda")
    _no_yourdfpy(monkeypatch)
    second = hoctl.load_robot("panda")
    assert first.joint_names == second.joint_names
    q = np.linspace(-0.5, 0.5, first.nv)
    np.testing.assert_array_equal(first.mass_matrix(q), second.mass_matrix(q))
    np.testing.assert_array_equal(first.effort_limits, second.effort_limits)


def test_the_warnings_of_a_file_are_given_again_on_every_read(cache, monkeypatch, tmp_path):
    path = tmp_path / "triangle.urdf"
    path.write_text(TRIANGLE)
    with pytest.warns(hoctl.HoctlWarning, match="triangle inequality") as fresh:
        read_urdf(path)
    assert fresh[0].filename == __file__  # pointing at the caller
    _no_yourdfpy(monkeypatch)
    with pytest.warns(hoctl.HoctlWarning, match="triangle inequality") as caught:
        read_urdf(path)
    assert caught[0].filename == __file__  # pointing at the caller
    with pytest.raises(hoctl.URDFError, match="triangle inequality"):
        monkeypatch.undo()
        read_urdf(path, strict_inertia=True)  # another flag: read afresh, and refused


def test_a_refused_file_is_never_cached(cache, tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text(ARM_XML.replace('<mass value="10.764"/>', '<mass value="-1"/>', 1))
    for _ in range(2):
        with pytest.raises(hoctl.URDFError, match="mass"):
            read_urdf(path)
    assert not list(cache.glob("*.json")) if cache.exists() else True


def test_an_edited_file_is_read_afresh(cache, monkeypatch, tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(ARM_XML)
    read_urdf(path)
    path.write_text(TRIANGLE)  # same path, other bytes
    calls = []
    reader = urdf_mod._yourdfpy_model
    monkeypatch.setattr(urdf_mod, "_yourdfpy_model", lambda d, w: calls.append(w) or reader(d, w))
    with pytest.warns(hoctl.HoctlWarning, match="triangle"):
        read_urdf(path)
    assert len(calls) == 1 and len(list(cache.glob("*.json"))) == 2


def test_the_cache_can_be_turned_off(cache, monkeypatch, tmp_path):
    monkeypatch.setenv("HOCTL_URDF_CACHE", "0")
    path = tmp_path / "arm.urdf"
    path.write_text(ARM_XML)
    read_urdf(path)
    assert not cache.exists()


def test_a_corrupt_entry_is_ignored_and_rewritten(cache, tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(ARM_XML)
    first = read_urdf(path)
    (entry,) = cache.glob("*.json")
    for junk in ("{not json", json.dumps({"name": 3}), json.dumps([1, 2])):
        entry.write_text(junk)
        _same(first, read_urdf(path))
        json.loads(entry.read_text())["joints"]  # rewritten whole


def test_an_unwritable_cache_folder_changes_nothing(monkeypatch, tmp_path):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")  # the cache's parent is a file: no folder can be made there
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))
    path = tmp_path / "arm.urdf"
    path.write_text(ARM_XML)
    for _ in range(2):
        assert read_urdf(path).name == "three_joint_arm"


def test_the_cache_keeps_a_bounded_number_of_entries(cache, monkeypatch, tmp_path):
    monkeypatch.setattr(urdf_cache, "MAX_ENTRIES", 3)
    for k in range(5):
        path = tmp_path / f"arm{k}.urdf"
        path.write_text(ARM_XML)
        read_urdf(path)
    assert len(list(cache.glob("*.json"))) == 3


def test_a_later_process_does_not_import_yourdfpy(tmp_path):
    """What the cache is for: a command's start without yourdfpy and trimesh."""
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")}
    code = ("import sys, hoctl; hoctl.load_robot('three_joint_arm'); "
            "print('yourdfpy' in sys.modules, 'trimesh' in sys.modules)")  # fmt: skip
    runs = [
        subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       check=True).stdout.split()
        for _ in range(2)
    ]  # fmt: skip
    assert runs == [["True", "True"], ["False", "False"]]
