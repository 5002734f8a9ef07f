"""``hoctl simulate``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hoctl.cli import main
from hoctl.sim import SimResult

KEYS = {"robot", "controller", "T", "dt", "late_start", "metrics"}
METRICS = {"rmse", "iae", "itae", "max_error_late", "settling_time", "tv_rate_late", "effort"}


def test_json_output_has_the_documented_keys(capsys):
    assert main(["simulate", "--controller", "smc", "--T", "3", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert KEYS <= set(data)
    assert set(data["metrics"]) >= METRICS
    assert all(len(v) == 3 for v in data["metrics"].values())
    assert data["robot"] == "three_joint_arm" and data["T"] == 3.0 and data["dt"] == 0.001
    assert data["late_start"] == 1.5  # half of a run shorter than 4 s


def test_default_is_the_paper_scenario(capsys):
    assert main(["simulate", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["controller"] == "hosmc-nna" and data["T"] == 10.0 and data["late_start"] == 2.0
    assert data["uncertainty"] == "paper"
    assert max(data["metrics"]["max_error_late"]) <= 1e-3


def test_table_output_and_out_dir(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--controller", "hosmc", "--T", "2", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "max_error_late" in text and "joint3" in text
    result = SimResult.load(out / "hosmc.npz")
    assert result.meta["controller"] == "hosmc" and result.t[-1] == pytest.approx(2.0)
    metrics = json.loads((out / "hosmc_metrics.json").read_text())
    assert set(metrics["metrics"]) >= METRICS
    assert metrics["files"]["metrics"] == str(out / "hosmc_metrics.json")
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temp files left


def test_params_from_cli_and_file(tmp_path, capsys):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"params": {"c": 5.0}}))
    assert (
        main(
            [
                "simulate",
                "--controller",
                "smc",
                "--T",
                "1",
                "--params",
                str(f),
                "--param",
                "epsilon=6",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    capsys.readouterr()
    meta = SimResult.load(tmp_path / "smc.npz").meta
    assert meta["params"]["c"] == 5.0 and meta["params"]["epsilon"] == 6.0


def test_other_robot(capsys):
    joints = [f"panda_joint{i}" for i in range(1, 8)]
    assert (
        main(
            [
                "simulate",
                "--robot",
                "panda",
                "--joints",
                *joints,
                "--uncertainty",
                "exact",
                "--disturbance",
                "none",
                "--controller",
                "hosmc",
                "--T",
                "3",
                "--json",
            ]
        )
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    assert len(data["metrics"]["rmse"]) == 7 and max(data["metrics"]["max_error_late"]) < 1e-2


def test_divergence_exit_code(capsys):
    assert main(["simulate", "--controller", "smc", "--param", "epsilon=0.05", "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["diverged"] and "diverged" in data["message"]


def test_list_controllers(capsys):
    assert main(["simulate", "--list"]) == 0
    assert "hosmc-nna" in capsys.readouterr().out.split()


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--controller", "nope"], "unknown controller"),
        (["--T", "0"], "argument --T: must be > 0"),
        (["--dt", "-1"], "argument --dt: must be > 0"),
        (["--uncertainty", "psychic"], "unknown uncertainty"),
        (["--disturbance", "storm"], "--disturbance"),
        (["--param", "k1=1.5", "--controller", "hosmc"], "k1 must be in"),
        (["--param", "novalue"], "KEY=VALUE"),
        (["--params", "/no/such.json"], "does not exist"),
        (["--robot", "r2d2"], "unknown robot"),
    ],
)
def test_bad_input_exit_2(capsys, argv, match):
    assert main(["simulate", *argv]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_unwritable_out(capsys):
    # /proc refuses new folders even for root
    assert main(["simulate", "--T", "1", "--out", "/proc/hoctl-out"]) == 2
    assert "cannot create output folder" in capsys.readouterr().err


def test_out_is_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["simulate", "--T", "1", "--out", str(f)]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err


def test_examples_custom_controller_runs():
    root = Path(__file__).resolve().parents[1]
    out = subprocess.run(
        [sys.executable, str(root / "examples" / "custom_controller.py"), "--T", "3"],
        capture_output=True,
        text=True,
        check=True,
        cwd=root,
    )
    lines = out.stdout.strip().splitlines()
    assert [ln.split()[0] for ln in lines] == ["pid-gravity", "smc", "hosmc-nna"]


def test_simulate_scenario_file(tmp_path, capsys):
    root = Path(__file__).resolve().parents[1]
    assert (
        main(
            [
                "simulate",
                "--scenario",
                str(root / "scenarios" / "paper.toml"),
                "--controller",
                "smc",
                "--T",
                "2",
                "--json",
            ]
        )
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    assert data["T"] == 2.0 and not data["diverged"]  # the file's ε = 5 keeps SMC on track
    bad = tmp_path / "bad.toml"
    bad.write_text("T = 1.0\n[reference]\namplitud = 0.1\n")
    assert main(["simulate", "--scenario", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "reference.amplitud" in err and len(err.strip().splitlines()) == 1


def test_a_boolean_is_not_a_gain(capsys):
    from hoctl.cli import main

    assert main(["simulate", "--controller", "hosmc", "--param", "a1=true", "--T", "0.1"]) == 2
    assert "a1 must be a number" in capsys.readouterr().err
