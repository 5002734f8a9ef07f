"""Every example runs (in a fast mode)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted(p.name for p in (ROOT / "examples").glob("*.py"))
FAST = {
    "cartesian_circle.py": ["--T", "2", "--out", "figures"],
    "custom_controller.py": ["--T", "3"],
    "mujoco_own_loop.py": ["--T", "2"],
    "own_optimizer.py": [],
    "own_plant.py": ["--T", "2"],
    "paper_reproduction.py": ["--quick"],
    "robustness_study.py": ["--samples", "4", "--T", "1", "--out", "study"],
    "ur5_panda_tracking.py": ["--T", "3"],
    "tuning_on_ray.py": ["--particles", "4", "--iters", "2", "--horizon", "1.5"],
}


def test_every_example_has_a_fast_mode():
    assert set(EXAMPLES) == set(FAST)


@pytest.mark.slow  # end-to-end runs of whole scripts (one repeats the quick reproduction)
@pytest.mark.parametrize("name", EXAMPLES)
def test_example_runs(name, tmp_path):
    if name == "tuning_on_ray.py":
        pytest.importorskip("ray")
    args = list(FAST[name])
    if name == "paper_reproduction.py":
        args += ["--out", str(tmp_path / "paper")]
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / name), *args],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip()
    if name == "ur5_panda_tracking.py":
        errors = [float(line.split(":")[1].split()[0]) for line in out.stdout.strip().splitlines()]
        assert len(errors) == 4 and max(errors) <= 1e-2
    if name == "paper_reproduction.py":
        assert (tmp_path / "paper" / "report.html").is_file()
    if name == "mujoco_own_loop.py":  # the own loop is hoctl.simulate on the MuJoCo plant
        line = next(x for x in out.stdout.splitlines() if "own loop vs hoctl.simulate" in x)
        assert float(line.split("=")[1].split()[0]) <= 1e-12, line
    if name == "own_optimizer.py":
        assert out.stdout.startswith("local-random: f = ")
    if name == "robustness_study.py":
        assert "| pd | " in out.stdout and (tmp_path / "study" / "study.png").is_file()
