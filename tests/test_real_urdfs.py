"""The URDFs people actually have: the corpus of tests/data/real_urdfs/ (31 arms and a gripper
from 17 public sources, as published, without their meshes; SOURCES.md names each file's
source, commit and licence).

- every file opens with ``hoctl info`` (exit 0) wherever its moving links have inertials, else
  says so in one line (exit 2);
- grippers are found as they are built, and the tool frame is never a finger;
- with the defaults a user gets, {pd, smc, hosmc, hosmc-nna} × {paper, nominal}, T = 5 s: at
  least 95 % of the runs within the bounds of tests/test_any_arm.py (no divergence, no limit
  violation, saturated on at most 1 % of the steps after 0.5 s, late error ≤ 1e-3 rad for the
  HOSMC family and ≤ 1e-2 for the others); smc in the paper mode may instead be warned about
  before the run (a design warning names the joint that misses, and the run does not diverge);
  every other exception is listed in EXCEPTIONS with its measured physical reason, which the
  test checks, and named in docs/robots.md.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import hoctl

CORPUS = Path(__file__).parent / "data" / "real_urdfs"
MANIFEST = json.loads((CORPUS / "manifest.json").read_text())
FILES = sorted(p.name for p in CORPUS.glob("*.urdf"))
#: Files whose moving links have no inertials: one line saying so, exit 2.
NO_INERTIA = {
    "abb_irb2400.urdf": "no moving link has mass or inertia",
    "mycobot_280_m5.urdf": "no moving link has mass or inertia",
    "mypalletizer_260_m5.urdf": "no moving link has mass or inertia",
    "robotiq_2f_85.urdf": "no moving link has mass or inertia",
    "kinova_gen3_lite.urdf": "joints ['J5']",
}
ARMS = [f for f in FILES if f not in NO_INERTIA]
CONTROLLERS = ("pd", "smc", "hosmc", "hosmc-nna")
MODES = ("paper", "nominal")
#: (file stem, controller, mode) -> (what fails, why: docs/robots.md names each).
EXCEPTIONS = {
    ("bcn3d_moveo", "smc", "paper"): (
        "divergence",
        "every joint's effort limit is 5 N·m; with gravity unknown the switching term Σ|M| ε "
        "needs 8 N·m more than Joint_2's 2.5 N·m of gravity: saturated, SMC loses its surface",
    ),
    ("bcn3d_moveo", "smc", "nominal"): (
        "saturation",
        "the 25 % model error still needs a switching term of 4.6 N·m on Joint_2 over its 2.5 "
        "N·m of gravity, against the 5 N·m limit: saturated on 8 % of the steps",
    ),
    ("interbotix_px100", "smc", "paper"): (
        "divergence",
        "the shoulder's 2 N·m effort limit cannot hold the switching term the unknown gravity "
        "of the light links needs: saturated, SMC loses its surface",
    ),
    ("so100", "pd", "paper"): (
        "error",
        "gravity unknown in the paper mode on wrist_flex, whose free inertia (3.1e-4 kg·m²) the "
        "1 ms period caps at Kp = 12.5 N·m/rad: its 0.13 N·m need 1.0e-2 rad of error",
    ),
    ("so101_new_calib", "pd", "paper"): (
        "error",
        "as so100: wrist_flex's 2.0e-4 kg·m² caps Kp at 8.1 N·m/rad, its 0.12 N·m of gravity "
        "need 1.4e-2 rad",
    ),
}


def _quiet_main(args):
    from hoctl.cli import main

    out, err = io.StringIO(), io.StringIO()
    with (
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
        warnings.catch_warnings(),
    ):
        warnings.simplefilter("ignore")
        code = main(args)
    return code, out.getvalue(), err.getvalue()


def test_the_corpus_is_described():
    """Every file has its source, commit and licence; at least 25 arms from 5 sources."""
    assert sorted(e["file"] for e in MANIFEST) == FILES
    sources = {e["source"] for e in MANIFEST}
    assert len(sources) >= 5
    assert len([e for e in MANIFEST if e["file"] != "robotiq_2f_85.urdf"]) >= 25
    text = (CORPUS / "SOURCES.md").read_text()
    licences = (CORPUS / "LICENSES.md").read_text()
    for e in MANIFEST:
        assert re.fullmatch(r"[0-9a-f]{40}", e["commit"]), e
        assert e["licence"] and e["path"], e
        assert f"`{e['file']}`" in text and e["commit"] in text, e["file"]
        assert e["source"] in licences, e["source"]
    assert not list(CORPUS.rglob("*.stl")) + list(CORPUS.rglob("*.dae"))  # no meshes


@pytest.mark.parametrize("name", FILES)
def test_info_opens_every_file_as_published(name, tmp_path, monkeypatch):
    """``hoctl info FILE`` from a folder of one's own, meshes absent: the robot, or one line
    saying why not (exit 2), never a traceback."""
    monkeypatch.chdir(tmp_path)
    code, out, err = _quiet_main(["info", str(CORPUS / name)])
    assert "Traceback" not in out + err
    if name in NO_INERTIA:
        assert code == 2
        errors = [line for line in err.splitlines() if "error:" in line]
        assert len(errors) == 1 and NO_INERTIA[name] in errors[0], err
        assert "--armature" in errors[0]  # and what to do
    else:
        assert code == 0, err
        assert "nq = nv" in out


def test_grippers_are_found_as_they_are_built():
    def load(name):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return hoctl.load_robot(CORPUS / name)

    xarm = load("xarm7_gripper.urdf")  # the xArm gripper: drive_joint drives 5 mimic joints
    assert xarm.nv == 7 and "drive_joint" in xarm.description.gripper_locked
    assert xarm.tool_frame == "link_tcp"
    xarm6 = load("bullet_xarm6_gripper.urdf")
    assert xarm6.nv == 6 and xarm6.tool_frame not in xarm6.description.gripper_links
    koch = load("koch_low_cost_arm.urdf")  # a single jaw: 'Revolute 7' moves the moving part
    assert koch.nv == 4 and koch.description.gripper_locked == ("Revolute 7",)
    assert koch.tool_frame == "gripper-static-motor_v2_1"
    jaco = load("drake_jaco_j2s7s300.urdf")  # three fingers
    assert jaco.nv == 7 and jaco.tool_frame == "j2s7s300_end_effector"
    assert len(jaco.description.gripper_locked) == 3
    for name in ("erd_ur5.urdf", "kuka_kr16_2.urdf", "motoman_sia10d.urdf"):  # no gripper
        assert load(name).description.gripper_locked == ()


def test_a_negative_limit_reads_as_no_limit():
    """AR4's xacro writes effort="-1" (ROS's "none") on every joint."""
    with pytest.warns(hoctl.errors.HoctlWarning, match="negative velocity or effort limit"):
        ar4 = hoctl.load_robot(CORPUS / "annin_ar4_mk3_gripper.urdf", check_meshes="none")
    assert np.all(np.isinf(ar4.effort_limits)) and ar4.nv == 6


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from hoctl.sim import SimResult

    folder = tmp_path_factory.mktemp("corpus")
    out = {}
    for name in ARMS:
        stem = name[:-5]
        for mode in MODES:
            for ctrl in CONTROLLERS:
                where = folder / stem / mode
                code, text, _ = _quiet_main(
                    ["simulate", "--robot", str(CORPUS / name), "--controller", ctrl,
                     "--uncertainty", mode, "--T", "5", "--json", "--out", str(where)]
                )  # fmt: skip
                data = json.loads(text)
                data["code"] = code
                path = where / f"{ctrl}.npz"
                if path.is_file():
                    r = SimResult.load(path)
                    late = r.t >= 0.5
                    data["saturation"] = float(
                        np.mean(np.any(r.tau[late] != r.tau_cmd[late], axis=-1))
                    )
                    data["joints"] = list(r.meta["joint_names"])
                out[(stem, ctrl, mode)] = data
    return out


def _failures(data, ctrl) -> set[str]:
    bad = set()
    if data["diverged"]:
        bad.add("divergence")
    if data["limits_violated"]:
        bad.add("limits")
    if data.get("saturation", 1.0) > 0.01:
        bad.add("saturation")
    late = data["metrics"]["max_error_late"] if data.get("metrics") else [np.inf]
    if not max(late) <= (1e-3 if ctrl.startswith("hosmc") else 1e-2):
        bad.add("error")
    return bad


def _warned_about(data) -> bool:
    """A design warning names the joint that misses most (or saturates)."""
    late = np.asarray(data["metrics"]["max_error_late"])
    joint = data["joints"][int(np.argmax(late))]
    warned = " ".join(data["design_warnings"])
    return f"joint {joint}:" in warned or re.search(rf"joints [^:]*\b{re.escape(joint)}\b", warned)


@pytest.mark.slow
def test_every_controller_with_the_defaults_on_the_corpus(runs):
    within, warned, excepted, problems = 0, [], [], []
    for (stem, ctrl, mode), data in sorted(runs.items()):
        bad = _failures(data, ctrl)
        expected = EXCEPTIONS.get((stem, ctrl, mode))
        if expected is not None:
            reason, why = expected
            assert reason in bad, f"{stem} {ctrl}/{mode} now passes; drop the exception ({why})"
            excepted.append((stem, ctrl, mode))
            continue
        if not bad:
            within += 1
        elif ctrl == "smc" and mode == "paper" and "divergence" not in bad:
            assert _warned_about(data), (stem, bad, data["design_warnings"])
            warned.append(stem)
        else:
            late = max(data["metrics"]["max_error_late"])
            problems.append(f"{stem} {ctrl}/{mode}: {sorted(bad)} (late {late:.2g})")
    assert not problems, "; ".join(problems)
    total = len(runs)
    assert within + len(warned) >= 0.95 * total, (within, len(warned), total)
    assert len(excepted) <= 0.05 * total


def test_every_exception_is_named_in_the_docs():
    doc = (Path(__file__).parents[1] / "docs" / "robots.md").read_text()
    for stem, ctrl, mode in EXCEPTIONS:
        assert re.search(rf"{stem}\b.*{ctrl}.*{mode}", doc), (stem, ctrl, mode)
