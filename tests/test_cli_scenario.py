"""References, robots and rotor inertias from the command line (simulate, compare, info)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hoctl
from hoctl.cli import main


def _json(capsys):
    return json.loads(capsys.readouterr().out)


def test_quintic_reference_from_flags(capsys, tmp_path):
    args = ["simulate", "--reference", "quintic", "--goal", "0.2,0.1,-0.1", "--duration", "1.5",
            "--T", "3", "--controller", "hosmc", "--json", "--out", str(tmp_path)]  # fmt: skip
    assert main(args) == 0
    out = _json(capsys)
    assert not out["diverged"]
    r = hoctl.SimResult.load(tmp_path / "hosmc.npz")
    home = r.q_ref[0]
    np.testing.assert_allclose(r.q_ref[-1] - home, [0.2, 0.1, -0.1], atol=1e-12)
    k = np.searchsorted(r.t, 1.5)
    np.testing.assert_allclose(r.q_ref[k:] - home, [[0.2, 0.1, -0.1]] * (r.t.size - k), atol=1e-12)
    assert "quintic" in r.meta["scenario"]["reference"]


def test_sinusoid_and_via_points_from_flags(capsys, tmp_path):
    args = ["simulate", "--reference", "sinusoid", "--amplitude", "0.05", "--omega", "2",
            "--offset", "zero", "--T", "1", "--controller", "pd", "--out", str(tmp_path), "--json"]  # fmt: skip
    assert main(args) == 0
    r = hoctl.SimResult.load(tmp_path / "pd.npz")
    np.testing.assert_allclose(r.q_ref[:, 0], 0.05 * np.sin(2 * r.t), atol=1e-12)
    capsys.readouterr()
    args = ["simulate", "--reference", "via-points", "--reference-param", "times=[0, 1]",
            "--reference-param", "points=[[0, 0, 0], [0.1, 0.1, 0.1]]", "--T", "1.5",
            "--controller", "pd", "--json"]  # fmt: skip
    assert main(args) == 0


def test_reference_flags_need_a_reference(capsys):
    assert main(["simulate", "--goal", "0.3"]) == 2
    assert "--goal needs --reference TYPE" in capsys.readouterr().err
    assert main(["simulate", "--reference", "quintic", "--goal", "a,b"]) == 2
    assert "--goal needs a number or comma-separated numbers" in capsys.readouterr().err


@pytest.mark.slow
def test_compare_on_another_robot(tmp_path, capsys):
    args = ["compare", "--robot", "ur5", "--T", "1", "--controllers", "pd", "computed-torque",
            "--out", str(tmp_path), "--no-playback", "--json"]  # fmt: skip
    assert main(args) == 0
    out = _json(capsys)
    assert out["scenario"]["robot"] == "ur5" and set(out["metrics"]) == {"pd", "computed-torque"}
    assert len(out["metrics"]["pd"]["rmse"]) == 6
    joints = ["panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4"]
    args = ["compare", "--robot", "panda", "--joints", *joints, "--T", "0.5", "--controllers",
            "pd", "--out", str(tmp_path / "p"), "--no-playback", "--json"]  # fmt: skip
    assert main(args) == 0
    assert len(_json(capsys)["metrics"]["pd"]["rmse"]) == 4


def test_armature_is_applied(capsys):
    assert main(["info", "ur5", "--armature", "shoulder_pan_joint=0.5", "--json"]) == 0
    joints = {j["name"]: j for j in _json(capsys)["joints"]}
    assert joints["shoulder_pan_joint"]["armature"] == 0.5
    assert joints["elbow_joint"]["armature"] == 0.0
    assert main(["info", "ur5", "--armature", "0.25", "--json"]) == 0
    assert all(j["armature"] == 0.25 for j in _json(capsys)["joints"])
    # and on the plant of a simulation: more rotor inertia, another torque for the same motion
    taus = []
    for extra in ([], ["--armature", "1.0"]):
        assert main(["simulate", "--T", "0.5", "--controller", "computed-torque", "--json",
                     "--uncertainty", "exact", *extra]) == 0  # fmt: skip
        taus.append(_json(capsys)["metrics"]["effort"])
    assert not np.allclose(taus[0], taus[1])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--armature", "x"], "--armature needs JOINT=VALUE or VALUE"),
        (["--armature", "-1"], "a rotor inertia is a number >= 0"),
        (["--armature", "1", "--armature", "shoulder_pan_joint=2"], "either one VALUE or"),
    ],
)
def test_bad_armature(capsys, args, message):
    assert main(["info", "ur5", *args]) == 2
    assert message in capsys.readouterr().err


def test_messages_speak_of_flags(capsys):
    assert main(["info", "so100"]) == 2
    err = capsys.readouterr().err
    assert "--fixed-base" in err and "--joints" in err
    assert err.index("--fixed-base") < err.index("fixed_base=True")
