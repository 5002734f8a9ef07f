"""``hoctl robots`` and ``hoctl info``."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from hoctl.cli import main


def test_robots_lists_bundled_and_erd(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    assert "three_joint_arm" in out and "ur5" in out and "panda" in out
    assert main(["robots", "--fixed-base", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    names = {r["name"] for r in data["robots"]}
    assert {"three_joint_arm", "ur5", "panda"} <= names
    assert not any(r["floating_base"] for r in data["robots"])


def test_info_three_joint_arm(capsys):
    assert main(["info", "three_joint_arm"]) == 0
    out = capsys.readouterr().out
    for text in ("joint1", "joint2", "joint3", "nq = nv  3", "9.8", "5.04", "10.99", "10.54"):
        assert text in out


def test_info_json_with_joint_selection(capsys):
    joints = [f"panda_joint{i}" for i in range(1, 8)]
    assert main(["info", "panda", "--joints", *joints, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["nq"] == data["nv"] == 7
    assert [j["name"] for j in data["joints"]] == joints
    assert set(data["locked_joints"]) == {"panda_finger_joint1", "panda_finger_joint2"}
    assert all(j["effort_limit"] > 0 for j in data["joints"])


def test_info_continuous_joints_report_unbounded(capsys):
    assert main(["info", "double_pendulum_continuous", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert all(
        j["continuous"] and j["lower"] == "-inf" and j["upper"] == "inf" for j in data["joints"]
    )


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["info", "no_such_robot"], "unknown robot"),
        (["info", "/no/such/file.urdf"], "does not exist"),
        (["info", "three_joint_arm", "--joints", "elbow"], "unknown joint"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert match in err and err.startswith("hoctl info: error:")
    assert "Traceback" not in err


def test_every_subcommand_help_has_an_example(capsys):
    from hoctl.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert sub.choices
    for name in sub.choices:
        assert main([name, "--help"]) == 0
        assert "example:" in capsys.readouterr().out, name


def test_console_script_runs():
    out = subprocess.run(
        [sys.executable, "-m", "hoctl.cli", "info", "three_joint_arm"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "joint3" in out.stdout


def test_info_takes_the_robot_as_every_command_does(capsys):
    from hoctl.cli import main

    assert main(["info", "--robot", "ur5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["nv"] == 6
    assert main(["info"]) == 2
    assert "name the robot" in capsys.readouterr().err
    assert main(["info", "ur5", "--robot", "panda"]) == 2
    assert "two robots given" in capsys.readouterr().err
