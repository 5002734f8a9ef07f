"""Second hardening pass (issue 26): one test per defect of the review, each of which failed on
the code before its fix."""

from __future__ import annotations

import os
import socket

import pytest

import hoctl
from hoctl.cli import main


# ---------------------------------------------------------------- D1: writes onto special files
@pytest.fixture
def specials(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    sock_path = tmp_path / "sock"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    sock.bind(str(sock_path))
    yield {"fifo": fifo, "socket": sock_path}
    sock.close()


@pytest.mark.parametrize("kind", ["fifo", "socket"])
def test_a_special_file_is_never_replaced(specials, kind):
    from hoctl._io import write_bytes, write_text

    path = specials[kind]
    for write in (write_text, write_bytes):
        with pytest.raises(hoctl.HoctlError, match="which hoctl does not replace"):
            write(path, "x" if write is write_text else b"x")
        assert not path.is_file() and path.exists()  # still the FIFO or socket
    assert not [p for p in path.parent.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.parametrize("kind", ["fifo", "socket"])
def test_cli_outputs_onto_special_files_are_one_line(specials, kind, tmp_path, capsys):
    path = specials[kind]
    assert main(["simulate", "--T", "0.1", "--out", str(tmp_path / "r")]) == 0
    result = tmp_path / "r" / "hosmc-nna.npz"
    capsys.readouterr()
    assert main(["play", str(result), "--html", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "does not replace" in err, err
    assert path.exists() and not path.is_file()


def test_a_character_device_is_refused(tmp_path, monkeypatch):
    """As /dev/full is (the review turned it into a regular file, run as root); faked here so a
    regression cannot break a device of the machine running the tests."""
    import stat

    from hoctl import _io

    target = tmp_path / "device"
    real_stat = os.stat

    class Device:
        st_mode = stat.S_IFCHR | 0o666

    monkeypatch.setattr(_io.os, "stat", lambda p, *a, **k: Device() if str(p) == str(target)
                        else real_stat(p, *a, **k))  # fmt: skip
    with pytest.raises(hoctl.HoctlError, match="it is a character device"):
        _io.write_text(target, "x")
    assert not os.path.lexists(target)  # nothing written (lstat: not the faked stat)


# ---------------------------------------------------------------- D2: one writer per output folder
def test_two_commands_cannot_write_one_output_folder(tmp_path, capsys):
    import subprocess
    import sys
    import time

    from hoctl._io import LOCK_NAME, output_lock

    out = tmp_path / "o"
    out.mkdir()
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time; from hoctl._io import output_lock\n"
         f"with output_lock({str(out)!r}, 'test'):\n    print('held', flush=True)\n"
         "    time.sleep(30)\n"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "held"
        for argv in (
            ["tune", "--particles", "2", "--iters", "1", "--horizon", "0.5", "--out", str(out),
             "--backend", "serial", "--no-progress"],
            ["compare", "--T", "0.1", "--controllers", "pd", "--out", str(out), "--no-playback"],
            ["robustness", "--samples", "2", "--T", "0.1", "--controllers", "pd", "--out", str(out)],
            ["simulate", "--T", "0.1", "--out", str(out)],
        ):  # fmt: skip
            t0 = time.perf_counter()
            assert main(argv) == 2, argv
            err = capsys.readouterr().err.strip()
            assert f"pid {holder.pid}" in err and "another output folder" in err, err
            assert time.perf_counter() - t0 < 20  # refused at once, not after the run
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]  # nothing of theirs written
    finally:
        holder.kill()
        holder.wait()
    with output_lock(out, "test"):  # free again once the holder is gone
        pass
    assert not list(out.iterdir())  # and the lock file does not stay


# ---------------------------------------------------------------- S3, D3, W1, H1: checkpoints
TUNE = ["tune", "--particles", "3", "--iters", "3", "--horizon", "0.5", "--backend", "serial",
        "--no-progress"]  # fmt: skip


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """A real checkpoint of the run TUNE describes (its fingerprint is that run's)."""
    import numpy as np

    from hoctl.cli import main as cli
    from hoctl.tuning.tune import load_checkpoint

    out = tmp_path_factory.mktemp("ckpt") / "cli"
    assert cli([*TUNE, "--out", str(out)]) == 0
    state, meta = load_checkpoint(out / "checkpoint.npz")
    assert np.isfinite(state.gbest_f[0]) and state.started
    return out / "checkpoint.npz", state, meta


def _forge(path, state, meta, **changes):
    """The checkpoint with some of its swarm's fields changed (written as the tuner writes)."""
    import dataclasses

    from hoctl.tuning.tune import _save_checkpoint

    forged = dataclasses.replace(state, **changes)
    _save_checkpoint(path, forged, meta)


def _forged_cases(state):
    import numpy as np

    R, n, d = state.x.shape
    lo = state.bounds[:, 0]
    return {
        "short history (S3)": {"hist_best": state.hist_best[:, :2]},
        "velocities of another dimension (S3)": {"v": np.zeros((R, n, d + 1))},
        "more planned iterations (S3)": {
            "max_iter": state.max_iter + 5,
            **{k: np.pad(getattr(state, k), ((0, 0), (0, 5)), constant_values=np.nan)
               for k in ("hist_best", "hist_mean", "hist_diversity", "hist_delta2")},
            "hist_escaped": np.pad(state.hist_escaped, ((0, 0), (0, 5))),
        },
        "gbest_x of the wrong shape (D3)": {"gbest_x": state.gbest_x[:, :-1]},
        "empty nfev (D3)": {"nfev": np.zeros(0)},
        "a forged best fitness (W1)": {"gbest_f": np.full(R, -1e9)},
        "positions outside the box (W1)": {"x": np.full_like(state.x, lo - 10.0)},
        "inverted bounds (W1)": {"bounds": state.bounds[:, ::-1].copy()},
        "velocities of 1e300 (W1)": {"v": np.full_like(state.v, 1e300)},
    }  # fmt: skip


def test_forged_checkpoints_are_refused_untouched(checkpoint, tmp_path, capsys):
    _, state, meta = checkpoint
    for case, changes in _forged_cases(state).items():
        out = tmp_path / case.split(" (")[0].replace(" ", "_")
        out.mkdir()
        _forge(out / "checkpoint.npz", state, meta, **changes)
        before = (out / "checkpoint.npz").read_bytes()
        code = main([*TUNE, "--out", str(out), "--resume"])
        err = capsys.readouterr().err.strip()
        assert code == 2, (case, err)
        assert len(err.splitlines()) == 1 and "left untouched" in err, (case, err)
        assert (out / "checkpoint.npz").read_bytes() == before, case  # not rewritten
        assert sorted(p.name for p in out.iterdir()) == ["checkpoint.npz"], case


def test_the_real_checkpoint_still_resumes(checkpoint, tmp_path, capsys):
    import shutil

    path0, _, _ = checkpoint
    out = tmp_path / "ok"
    out.mkdir()
    shutil.copy(path0, out / "checkpoint.npz")
    assert main([*TUNE, "--out", str(out), "--resume"]) == 0, capsys.readouterr().err


def test_an_inflating_checkpoint_is_refused_unread(tmp_path, capsys):
    import time

    import numpy as np

    out = tmp_path / "bomb"
    out.mkdir()
    with open(out / "checkpoint.npz", "wb") as fh:  # 100 MiB of zeros compress to ~100 kB
        np.savez_compressed(fh, swarm=np.zeros(100 * 2**20, dtype=np.uint8), meta=np.array("{}"))
    assert (out / "checkpoint.npz").stat().st_size < 2**20
    t0 = time.perf_counter()
    assert main([*TUNE, "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "would unpack to" in err and time.perf_counter() - t0 < 10


# ---------------------------------------------------------------- T1: broken pipes
@pytest.mark.parametrize("argv", [["robots"], ["robots", "--json"], ["info", "ur5"]])
def test_a_closed_pipe_ends_quietly(argv):
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "hoctl.cli", *argv], stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )  # fmt: skip
    proc.stdout.close()  # the reader has gone before anything is written (`| head -0`)
    err = proc.stderr.read().decode()
    code = proc.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    assert code in (0, 141), (code, err)


# ---------------------------------------------------------------- W2, T3: numbers
@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--T", "0_5"], ["simulate", "--dt", "0.000_5"], ["simulate", "--T", "３"],
        ["simulate", "--T", "٣"], ["tune", "--particles", "３"], ["simulate", "--damping", "1_0"],
        ["simulate", "--offset", "0_1,0,0"], ["simulate", "--payload-change", "1_0:1"],
        ["simulate", "--controller", "pd", "--param", "kp=" + "9" * 400],
        ["simulate", "--T", "1e400"], ["simulate", "--T", "nan"],
    ],
)  # fmt: skip
def test_numbers_follow_one_grammar(argv, capsys):
    assert main([*argv, "--T", "0.1"] if "--T" not in argv else argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err


def test_a_params_file_with_a_huge_integer_is_one_line(tmp_path, capsys):
    path = tmp_path / "p.json"
    path.write_text('{"kp": ' + "9" * 4000 + "}")
    assert main(["simulate", "--controller", "pd", "--params", str(path), "--T", "0.1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "4000 digits" in err and len(err.splitlines()) == 1


# ---------------------------------------------------------------- W3, T5: scenario-file numbers
@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"late_start": float("inf")}, "late_start must be a finite number"),
        ({"initial": {"error": 1e300}}, r"initial.error must be within ±10"),
        ({"reference": {"type": "circle", "start_angle": float("inf")}},
         "reference.start_angle must be a finite number"),
        ({"T": 10**400}, "T is too large a number"),
        ({"reference": {"type": "quintic", "goal": [0.1, float("nan"), 0.1]}},
         "reference.goal must contain finite numbers only"),
    ],
)  # fmt: skip
def test_scenario_file_numbers_are_finite_and_in_range(data, match):
    from hoctl.scenario import scenario_from_dict

    with pytest.raises(hoctl.InvalidParameterError, match=match):
        scenario_from_dict(data, source="s.toml")


def test_a_sampled_payload_is_bounded():
    from hoctl.robustness import PlantDistribution

    with pytest.raises(hoctl.InvalidParameterError, match="payload must be within"):
        PlantDistribution(payload=(0.0, 1e300))


# ---------------------------------------------------------------- W4, W5, C1: URDF numbers
URDF = """<?xml version="1.0"?>
<robot name="one">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.25 0 0"/><mass value="2.0"/>
    <inertia ixx="0.01" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit lower="{lo}" upper="{hi}" effort="100" velocity="5"/>
    <dynamics damping="{damping}" friction="{friction}"/></joint>
</robot>
"""


@pytest.mark.parametrize(
    ("values", "match"),
    [
        ({"lo": 0.5, "hi": 0.5}, "lower = upper = 0.5 in its <limit>, so it cannot move"),
        ({"damping": "-50"}, "a joint's damping is >= 0"),
        ({"friction": "-1"}, "a joint's friction is >= 0"),
        ({"damping": "nan"}, "contains a non-finite number"),
        ({"damping": "1_0"}, "is not a list of numbers as URDF writes them"),
        ({"friction": "inf"}, "contains a non-finite number"),
    ],
)
def test_urdf_joint_numbers_are_refused_in_one_line(values, match, tmp_path, capsys):
    path = tmp_path / "one.urdf"
    path.write_text(URDF.format(**{"lo": -3, "hi": 3, "damping": 0, "friction": 0, **values}))
    with pytest.raises(hoctl.URDFError, match=match):
        hoctl.load_robot(str(path))
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and match.split(" ")[0] in err, err


# ---------------------------------------------------------------- W6: result arrays
def test_a_result_with_boolean_positions_is_refused(tmp_path):
    import numpy as np

    from hoctl.sim import SimResult

    arm = hoctl.load_robot("three_joint_arm")
    res = hoctl.simulate(arm, hoctl.make_controller("pd", arm),
                         hoctl.trajectories.paper_reference(), T=0.05)  # fmt: skip
    bad = SimResult(**{**res.__dict__, "q": np.ones(res.q.shape, dtype=bool)})
    bad.save(tmp_path / "b.npz")
    with pytest.raises(hoctl.HoctlError, match="hold true/false values, not numbers"):
        SimResult.load(tmp_path / "b.npz")
    SimResult.load(res.save(tmp_path / "ok.npz"))  # its own flags are fine


# ---------------------------------------------------------------- H3, T2: Ray addresses
def test_a_listener_that_is_not_ray_is_refused_within_the_timeout():
    import threading
    import time

    from hoctl.backends import _check_reachable

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(5)
    port = srv.getsockname()[1]
    accepted = []
    threading.Thread(target=lambda: accepted.append(srv.accept()), daemon=True).start()
    try:
        t0 = time.perf_counter()
        with pytest.raises(hoctl.HoctlError, match="not a Ray cluster"):
            _check_reachable(f"127.0.0.1:{port}", 2.0)
        assert time.perf_counter() - t0 < 5.0  # not ray.init's minutes of retries
    finally:
        srv.close()


@pytest.mark.parametrize(
    ("address", "match"),
    [
        ("a..b:6379", "is not host:port"),
        ("x" * 70 + ":6379", "is not host:port"),
        ("127.0.0.1:71926", "the port must be 1–65535"),
        ("127.0.0.1:６３７９", "is not host:port"),
    ],
)
def test_malformed_ray_addresses_are_one_line(address, match, capsys):
    pytest.importorskip("ray")
    argv = ["tune", "--backend", "ray", "--ray-address", address, "--particles", "2",
            "--iters", "1", "--horizon", "0.5", "--no-progress"]  # fmt: skip
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:
        assert main([*argv, "--out", str(Path(folder) / "o")]) in (1, 2)
    err = capsys.readouterr().err.strip()
    assert match in err and "Traceback" not in err, err


# ---------------------------------------------------------------- H2: delays
@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--sensor-delay", "100000000"], "more than the 1,000,000 hoctl simulates"),
        (["--sensor-delay", "100000"], "longer than the run"),
        (["--actuator-delay", "1000000000"], "more than the 1,000,000"),
    ],
)
def test_huge_delays_are_refused_at_once(argv, match, capsys):
    import time

    t0 = time.perf_counter()
    assert main(["simulate", "--T", "0.5", *argv]) == 2
    err = capsys.readouterr().err
    assert match in err and time.perf_counter() - t0 < 10


# ---------------------------------------------------------------- T4: --plant-sample files
@pytest.fixture(scope="module")
def study_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    assert main(["robustness", "--samples", "2", "--T", "0.2", "--controllers", "pd",
                 "--out", str(out)]) == 0  # fmt: skip
    return out / "study.json"


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d.update(samples=5), "its samples are not a list"),
        (lambda d: d["samples"].__setitem__(0, {}), "lacks mass_scale"),
        (lambda d: d["samples"].__setitem__(0, [1, 2]), "is not a table of plant values"),
        (lambda d: d["samples"][0].update(mass_scale=["big", 1, 1]), "mass_scale must be a list"),
        (lambda d: d["samples"][0].update(payload="heavy"), "payload must be a number"),
        (lambda d: d["samples"][0].update(payload=-1.0), "out of range"),
    ],
)
def test_edited_study_samples_are_one_line(study_file, edit, match, tmp_path, capsys):
    import json

    data = json.loads(study_file.read_text())
    edit(data)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["simulate", "--T", "0.2", "--controller", "pd",
                 "--plant-sample", f"{path}:0"]) == 2  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert match in err and len(err.splitlines()) == 1 and "Traceback" not in err, err


# ---------------------------------------------------------------- C2: an import cycle
def test_a_scenario_import_cycle_is_said_once(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    (tmp_path / "e.py").write_text(
        f"import hoctl\nhoctl.load_scenario({str(scenario)!r}, trust_imports=True)\n"
    )
    scenario.write_text('T = 0.5\nimport = ["e.py"]\n')
    assert main(["simulate", "--scenario", str(scenario), "--trust-imports"]) == 2
    err = capsys.readouterr().err.strip()
    assert "imported again while it is being imported" in err
    assert err.count("import entry") <= 1 and len(err.splitlines()) == 1, err


# ---------------------------------------------------------------- C1: one line, nothing before
@pytest.mark.parametrize(
    "argv",
    [
        ["compare", "--controllers", "nope", "--T", "0.1", "--no-playback"],
        ["robustness", "--controllers", "nope", "--samples", "2", "--T", "0.1"],
        ["simulate", "--controller", "hosmc", "--param", "k1=1e308", "--T", "0.1"],
    ],
)
def test_a_refusal_is_the_only_line(argv, tmp_path, capsys):
    import warnings

    out = ["--out", str(tmp_path / "o")] if argv[0] != "simulate" else []
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # no NumPy warning on the way
        assert main([*argv, *out]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"hoctl {argv[0]}: error:"), err


def test_a_dead_ray_address_is_the_only_line(tmp_path, capsys):
    pytest.importorskip("ray")
    argv = ["robustness", "--controllers", "pd", "--samples", "2", "--T", "0.1", "--backend",
            "ray", "--ray-address", "127.0.0.1:1", "--out", str(tmp_path / "o")]  # fmt: skip
    assert main(argv) in (1, 2)
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no Ray cluster answers" in err, err


# ---------------------------------------------------------------- C3, C4: Ctrl-C
def _interrupt_after(argv, seconds, cwd):
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen([sys.executable, "-m", "hoctl.cli", *argv], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    time.sleep(seconds)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, out, err


@pytest.mark.slow
def test_ctrl_c_in_a_live_playback_exits_130(tmp_path):
    pytest.importorskip("meshcat")
    assert main(["simulate", "--T", "0.1", "--out", str(tmp_path / "r")]) == 0
    port = socket.socket()
    port.bind(("127.0.0.1", 0))
    free = port.getsockname()[1]
    port.close()
    code, _, err = _interrupt_after(
        ["play", str(tmp_path / "r" / "hosmc-nna.npz"), "--live", "--port", str(free),
         "--timeout", "60"], 8.0, tmp_path,
    )  # fmt: skip
    assert code == 130, err[-1500:]
    assert "Traceback" not in err


@pytest.mark.slow
def test_ctrl_c_in_bench_pso_leaves_no_empty_folder(tmp_path):
    code, _, err = _interrupt_after(["bench-pso", "--runs", "50", "--out", "b"], 4.0, tmp_path)
    assert code == 130, err[-1500:]
    assert not (tmp_path / "b").exists() and "Traceback" not in err


# ---------------------------------------------------------------- Ray leftovers
@pytest.mark.slow
def test_a_local_ray_instance_leaves_no_session_behind(tmp_path, monkeypatch):
    """Each local run left a /tmp/ray/session_* folder; a long TMPDIR must not break Ray (its
    socket paths are limited to 107 bytes)."""
    pytest.importorskip("ray")
    import operator
    from pathlib import Path

    from hoctl.backends import make_executor
    from hoctl.robustness.backends import _job  # importable by Ray's workers

    monkeypatch.setenv("TMPDIR", str(tmp_path / ("long-" * 12)))
    (tmp_path / ("long-" * 12)).mkdir()
    with make_executor("ray") as ex:
        assert ex.map(_job, [(1,), (2,)], (operator.mul, -1)) == [-1, -2]
        session = getattr(ex, "_session_dir", None)
        if session is None:  # Ray was already running in this process: not ours to make
            pytest.skip("Ray already initialised by an earlier test")
        assert Path(session).is_dir() and Path(session).parent == Path("/tmp")
    assert not Path(session).exists()


def test_an_ebcdic_urdf_is_one_line(tmp_path, capsys):
    text = URDF.format(lo=-3, hi=3, damping=0, friction=0).replace(
        '<?xml version="1.0"?>', '<?xml version="1.0" encoding="cp500"?>'
    )
    path = tmp_path / "e.urdf"
    path.write_bytes(text.encode("cp500"))
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not well-formed XML" in err, err


# ---------------------------------------------------------------- a catalogue of our own
@pytest.fixture
def cat_files(tmp_path):
    (tmp_path / "p1.toml").write_text('T = 0.5\n[plant]\ntype = "mujoco"\nmjcf = "nope.xml"\n')
    (tmp_path / "p2.toml").write_text(
        'T = 0.5\n[plant]\ntype = "mujoco"\njoint_offset = {joint1 = "x"}\n'
    )
    (tmp_path / "c1.toml").write_text('T = 0.5\n[reference]\ntype = "circle"\nradius = 1e300\n')
    (tmp_path / "one.xml").write_text(
        '<mujoco><worldbody><body><joint name="a"/><geom size=".1"/></body></worldbody></mujoco>'
    )
    (tmp_path / "empty").mkdir()
    return tmp_path


CATALOGUE = [
    "simulate --scenario {d}/p1.toml",
    "simulate --scenario {d}/p2.toml",
    "simulate --scenario {d}/c1.toml",
    "simulate --plant mujoco:{d}/one.xml",
    "simulate --plant mujoco --mujoco-timestep 0.0003",
    "simulate --plant mujoco --joint-offset joint1=nan",
    "simulate --plant mujoco --joint-offset joint1=1e400",
    "simulate --plant mujoco --joint-map joint1=a,joint1=b",
    "crosscheck --plant pinocchio --T 0.1",
    "crosscheck --bound -1 --T 0.1",
    "crosscheck --bound nan --T 0.1",
    "crosscheck --controllers nope --T 0.1",
    "simulate --T 0.1 --controller pd --param kp=[1,2]",
    "simulate --T 0.1 --controller pd --param kp=-1",
    "simulate --T 0.1 --initial-error 1e9",
    "simulate --T 0.1 --armature joint1=-1",
    "simulate --T 0.1 --armature joint9=1",
    "simulate --T 0.1 --encoder 0",
    "simulate --T 0.1 --encoder ３",
    "simulate --T 0.1 --sensor-delay -1",
    "simulate --T 0.1 --control-dt 0.0015",
    "simulate --T 0.1 --reference circle --reference-param radius=1e300",
    "simulate --T 0.1 --reference-param x=1",
    "play {d}/nothing.npz --html {d}/o.html",
    "play {d}/one.xml --html {d}/o.html",
    "info {d}/one.xml",
    "tune --resume --out {d}/empty",
    "robustness --samples 0",
    "robustness --payload 2 1 --samples 2 --T 0.1 --out {d}/r",
    "bench-pso --runs 0",
    "design --controller nope",
    "design --robot ur5 --controller hosmc --uncertainty psychic",
]


@pytest.mark.parametrize("line", CATALOGUE)
def test_our_own_catalogue_is_one_line_each(line, cat_files, capsys):
    import shlex

    argv = shlex.split(line.format(d=cat_files))
    assert main(argv) == 2, line
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, (line, err)
    assert not list((cat_files / "empty").iterdir())


# ---------------------------------------------------------------- Numba's cache, shared safely
def test_numba_cache_saves_wait_for_other_processes(tmp_path):
    """Two processes compiling one function at once could leave its cache index pointing at the
    other's machine code (silently wrong numbers later). Saves take an exclusive lock on the
    cache folder, loads a shared one: a save waits while another process holds it."""
    import subprocess
    import sys
    import threading
    import time

    from numba.core import caching

    import hoctl._jit as jit

    assert caching.IndexDataCacheFile._hoctl_locked
    lock = tmp_path / jit.CACHE_LOCK
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import fcntl, os, sys, time\n"
         f"fd = os.open({str(lock)!r}, os.O_RDWR | os.O_CREAT)\n"
         "fcntl.flock(fd, fcntl.LOCK_EX)\nprint('held', flush=True)\ntime.sleep(1.5)\n"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert holder.stdout.readline().strip() == "held"
    cache = caching.IndexDataCacheFile(str(tmp_path), "f-1.py311", ("stamp", 1))
    t0 = time.perf_counter()
    done = []
    worker = threading.Thread(target=lambda: done.append(cache.save(("sig",), b"data")))
    worker.start()
    worker.join(timeout=30)
    waited = time.perf_counter() - t0
    holder.wait()
    assert done and waited > 0.5, waited  # it waited for the other process's lock
    assert cache.load(("sig",)) == b"data"


def test_swarm_from_state_checks_a_hand_built_state_once_at_entry():
    """A state built in Python (not read from a file) meets the same checks before the compiled
    passes index it: a short history would otherwise be written past its end."""
    import dataclasses

    import numpy as np

    from hoctl.errors import ShapeError
    from hoctl.optim import IPSOOptions, Swarm, sphere

    box = np.array([[-1.0, 1.0]] * 3)
    sw = Swarm(box, n_particles=6, max_iter=8, options=IPSOOptions(), rng=0)
    sw.step(sphere)
    sw.step(sphere)
    good = sw.state
    assert Swarm.from_state(good).nit == sw.nit == 1  # the real state continues
    for changes in (
        {"hist_best": good.hist_best[:, :2]},
        {"v": np.zeros((*good.x.shape[:2], 4))},
        {"gbest_x": good.gbest_x[:, :-1]},
        {"max_iter": 50},  # longer than the history
    ):
        with pytest.raises(ShapeError, match="inconsistent swarm state"):
            Swarm.from_state(dataclasses.replace(good, **changes))


def test_a_signal_while_matplotlib_draws_lands_after_the_figure(tmp_path):
    """T6: SIGINT mid-drawing surfaced inside matplotlib's layout as another error
    ("Invalid bounding box"). It is held until the figure is written, then raised as
    Interrupted (exit 130) in ordinary code."""
    import signal
    import time

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.artist import Artist

    from hoctl import _signals

    class Interrupting(Artist):  # drawn from inside matplotlib's own draw loop
        def draw(self, renderer):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the handler runs here, with matplotlib's frames below

    old = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    _signals.install()
    try:
        fig, ax = plt.subplots()
        ax.plot([0, 1], [0, 1])
        ax.add_artist(Interrupting())
        path = tmp_path / "f.png"
        # the held signal lands in ordinary code as soon as matplotlib's frames are gone: on
        # the very next line, or in the wait below (a race the test must not depend on)
        with pytest.raises(_signals.Interrupted) as exc:
            fig.savefig(path)  # completes: the signal is not raised inside it
            deadline = time.monotonic() + 2.0
            while time.monotonic() < deadline:
                time.sleep(0.005)
        plt.close(fig)
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"  # the figure was written whole
        assert exc.value.exit_code == 130
        where = [entry.frame.code.path for entry in exc.traceback]
        assert not any("matplotlib" in str(f) for f in where), where  # raised outside it
    finally:
        signal.signal(signal.SIGINT, old[0])
        signal.signal(signal.SIGTERM, old[1])
