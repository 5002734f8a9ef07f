"""Fuzzing the three file formats hoctl reads from strangers: URDFs, scenario TOML files and
``.npz`` results. Whatever the mutation, the reader either returns something consistent with the
file or raises :class:`hoctl.HoctlError` — never another exception. Each test is bounded to a
few seconds (a fixed number of examples, derandomised so the suite is reproducible)."""

from __future__ import annotations

import io
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hoctl
from hoctl.sim import SimResult

FUZZ = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# ---------------------------------------------------------------- URDF
N_LINKS = 3
MASSES = ["1.5", "0.75", "0.25"]
INERTIAS = [("0.02", "0.03", "0.04"), ("0.01", "0.01", "0.015"), ("0.002", "0.003", "0.004")]


def base_urdf() -> str:
    """A 3-joint revolute chain whose every link is one body (no fixed joints to merge)."""
    links = ['<link name="base"/>']
    joints = []
    for i in range(N_LINKS):
        ixx, iyy, izz = INERTIAS[i]
        links.append(
            f'<link name="link{i}"><inertial><origin xyz="0 0 0.1"/>'
            f'<mass value="{MASSES[i]}"/>'
            f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="0" ixz="0" iyz="0"/>'
            "</inertial></link>"
        )
        parent = "base" if i == 0 else f"link{i - 1}"
        joints.append(
            f'<joint name="joint{i}" type="revolute"><parent link="{parent}"/>'
            f'<child link="link{i}"/><origin xyz="0 0 0.2"/><axis xyz="0 {i % 2} {1 - i % 2}"/>'
            '<limit lower="-3" upper="3" effort="50" velocity="3"/></joint>'
        )
    return '<robot name="fuzz">' + "".join(links + joints) + "</robot>"


NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(min_value=-1e3, max_value=1e3).map(lambda x: f"{x:.6g}"),
    st.text(alphabet="0123456789 .eE+-_٢２\t\n,", max_size=12),
    st.sampled_from(["1e308", "1e-320", "-0", "0x10", "1,5", " 2 ", "inf", "NaN", ""]),
)
NAME_TEXT = st.text(max_size=10).map(
    lambda s: s.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;")
)
TARGETS = [f'value="{m}"' for m in MASSES] + [f'ixx="{a}"' for a, _, _ in INERTIAS]
TARGETS += ['xyz="0 0 0.1"', 'lower="-3"', 'effort="50"', 'xyz="0 1 0"']


@st.composite
def mutated_urdf(draw) -> bytes:
    text = base_urdf()
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["number", "name", "structure", "duplicate"]))
        if kind == "number":
            target = draw(st.sampled_from(TARGETS))
            attr = target.split("=")[0]
            text = text.replace(target, f'{attr}="{draw(NUMBER_TEXT)}"', 1)
        elif kind == "name":
            old = draw(st.sampled_from(["joint0", "joint1", "link0", "link2", "base"]))
            text = text.replace(f'"{old}"', f'"{draw(NAME_TEXT)}"', 1)
        elif kind == "structure":
            tag = draw(st.sampled_from(["<inertial>", "<mass ", "<origin ", "<limit ", "<axis "]))
            i = text.find(tag)
            j = text.find(">", i)
            if i >= 0 and draw(st.booleans()):
                text = text[:i] + text[j + 1 :]  # drop the element's opening tag
            elif i >= 0:
                text = text[:i] + "<extra/>" + text[i:]
        else:
            i = text.find("<joint ")
            j = text.find("</joint>", i) + len("</joint>")
            text = text[:j] + text[i:j] + text[j:]  # the same joint twice
    encoding = draw(st.sampled_from(["utf-8", "utf-16", "utf-32", "latin-1", "utf-8-sig"]))
    declared = draw(st.sampled_from([encoding, "utf-8", None]))
    head = f'<?xml version="1.0" encoding="{declared}"?>\n' if declared else ""
    try:
        return (head + text).encode(encoding)
    except UnicodeEncodeError:
        return (head + text).encode("utf-8")


def _file_masses(urdf) -> dict[str, tuple[float, np.ndarray]]:
    """Mass [kg] and rotational inertia [kg·m²] of every link, as hoctl validated them."""
    out = {}
    for link in urdf.robot.links:
        if link.inertial is not None:
            out[link.name] = (float(link.inertial.mass), np.asarray(link.inertial.inertia))
    return out


@FUZZ
@given(data=mutated_urdf())
def test_urdf_mutations_load_faithfully_or_raise_hoctl_error(data):
    from hoctl.robot.urdf import _yourdfpy_model, read_urdf

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.urdf"
        path.write_bytes(data)
        try:
            robot = hoctl.load_robot(str(path))
        except hoctl.HoctlError:
            return
        doc = read_urdf(path)
    model = robot.model
    expected = _file_masses(_yourdfpy_model(doc.xml.encode(), "fuzz"))
    # every body Pinocchio simulates carries exactly the mass and inertia the file states
    for j in range(1, model.njoints):
        link = next(f.name for f in model.frames if f.parentJoint == j and f.name in expected)
        mass, inertia = expected[link]
        assert model.inertias[j].mass == pytest.approx(mass, rel=1e-12, abs=0.0)
        np.testing.assert_allclose(model.inertias[j].inertia, inertia, rtol=1e-9, atol=1e-15)
    assert robot.nv == len(robot.joint_names) >= 1


# ---------------------------------------------------------------- scenario TOML
PAPER = (Path(__file__).resolve().parents[1] / "scenarios" / "paper.toml").read_text()
TOML_VALUES = st.one_of(
    st.integers(-(2**70), 2**70).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(
        lambda x: (
            "nan"
            if x != x
            else ("inf" if x == float("inf") else ("-inf" if x == float("-inf") else repr(x)))
        )
    ),
    st.sampled_from(
        [
            '"home"',
            '"zero"',
            '"paper"',
            "true",
            "[]",
            "[1, 2]",
            '[0.1, "a"]',
            "[[0.0, 0.1], [1.0]]",
            "{ a = 1 }",
            "1e-300",
            '"via_points"',
            '""',
        ]
    ),
    st.text(max_size=8).map(lambda s: '"' + s.replace("\\", "").replace('"', "") + '"'),
)


@st.composite
def mutated_toml(draw) -> str:
    lines = [ln for ln in PAPER.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(["value", "drop", "key", "nest"]))
        if kind == "value" and "=" in lines[i]:
            key = lines[i].split("=", 1)[0]
            lines[i] = f"{key}= {draw(TOML_VALUES)}"
        elif kind == "drop":
            del lines[i]
        elif kind == "key":
            lines.insert(
                i, f"{draw(st.sampled_from(['colour', 'T', 'dt', 'type']))} = {draw(TOML_VALUES)}"
            )
        else:
            lines.insert(i, "x = " + "[" * draw(st.integers(1, 40)) + "]" * 40)
    return "\n".join(lines) + "\n"


@FUZZ
@given(text=mutated_toml())
def test_scenario_mutations_load_or_raise_hoctl_error(text):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.toml"
        path.write_text(text, encoding="utf-8")
        try:
            scenario = hoctl.load_scenario(path)
        except hoctl.HoctlError:
            return
    assert isinstance(scenario, hoctl.Scenario)
    assert scenario.T > 0 and scenario.dt > 0


# ---------------------------------------------------------------- .npz results
@pytest.fixture(scope="module")
def result_bytes(tmp_path_factory) -> bytes:
    arm = hoctl.load_robot("three_joint_arm")
    res = hoctl.paper_scenario(T=0.05).run("pd", arm)
    path = res.save(tmp_path_factory.mktemp("npz") / "r.npz")
    return path.read_bytes()


@st.composite
def damage(draw, size: int):
    kind = draw(st.sampled_from(["flip", "truncate", "splice", "member"]))
    if kind == "flip":
        return kind, draw(st.lists(st.integers(0, size - 1), min_size=1, max_size=8))
    if kind == "truncate":
        return kind, draw(st.integers(0, size - 1))
    if kind == "splice":
        return kind, (draw(st.integers(0, size - 1)), draw(st.binary(min_size=1, max_size=64)))
    member = draw(st.sampled_from(["t", "q", "header", "diverged", "signal:s", "tau"]))
    value = draw(st.sampled_from(["text", "empty", "scalar", "3d", "complex", "object-json"]))
    return kind, (member, value)


def _apply(blob: bytes, kind: str, arg) -> bytes:
    if kind == "flip":
        out = bytearray(blob)
        for i in arg:
            out[i] ^= 0xFF
        return bytes(out)
    if kind == "truncate":
        return blob[:arg]
    if kind == "splice":
        i, extra = arg
        return blob[:i] + extra + blob[i:]
    member, value = arg
    with np.load(io.BytesIO(blob)) as data:
        arrays = {k: np.array(data[k]) for k in data.files}
    arrays[member] = {
        "text": np.array(["a", "b"]),
        "empty": np.zeros(0),
        "scalar": np.array(3.0),
        "3d": np.zeros((2, 2, 2)),
        "complex": np.zeros(3, dtype=complex),
        "object-json": np.array('{"format": "hoctl.SimResult/1", "meta": [1]}'),
    }[value]
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


@FUZZ
@given(data=st.data())
def test_result_damage_loads_or_raises_hoctl_error(result_bytes, data):
    kind, arg = data.draw(damage(len(result_bytes)))
    blob = _apply(result_bytes, kind, arg)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "r.npz"
        path.write_bytes(blob)
        try:
            res = SimResult.load(path)
        except hoctl.HoctlError as exc:
            assert "allow_pickle" not in str(exc)
            return
    assert res.t.ndim == 1 and res.q.shape[0] == res.t.size
    assert np.asarray(res.q).dtype.kind == "f"


# ---------------------------------------------------------------- checkpoints
@pytest.fixture(scope="module")
def checkpoint_parts(tmp_path_factory):
    """A real tuning checkpoint's swarm state and metadata."""
    from hoctl.tuning import TuningProblem, tune
    from hoctl.tuning.tune import load_checkpoint

    path = tmp_path_factory.mktemp("fuzz-ckpt") / "checkpoint.npz"
    problem = TuningProblem(scenario=hoctl.paper_scenario(T=0.5), late_start=0.25)
    tune(problem, n_particles=3, max_iter=2, seed=0, checkpoint=path)
    return load_checkpoint(path)


ARRAY_NAMES = ("bounds", "x", "v", "f", "pbest_x", "pbest_f", "gbest_x", "gbest_f", "nfev",
               "n_nonfinite", "n_escapes", "hist_best", "hist_escaped")  # fmt: skip
ODD_VALUES = st.sampled_from([0.0, -1e9, 1e300, -1e300, np.inf, -np.inf, np.nan, 5.0, -5.0])


@FUZZ
@given(data=st.data())
def test_checkpoint_mutations_load_consistently_or_raise_hoctl_error(checkpoint_parts, data):
    """An array of the swarm reshaped or given odd values: the checkpoint loads into a state
    every check accepts, or is refused with a HoctlError (never another exception, never the
    compiled swarm code on arrays that do not fit)."""
    import dataclasses

    from hoctl.optim import Swarm
    from hoctl.optim.state import check_state
    from hoctl.tuning.tune import _save_checkpoint, load_checkpoint

    state, meta = checkpoint_parts
    name = data.draw(st.sampled_from(ARRAY_NAMES))
    arr = np.array(getattr(state, name), dtype=float)
    how = data.draw(st.sampled_from(["value", "shape", "empty"]))
    if how == "value" and arr.size:
        flat = arr.reshape(-1).copy()
        flat[data.draw(st.integers(0, flat.size - 1))] = data.draw(ODD_VALUES)
        arr = flat.reshape(arr.shape)
    elif how == "shape":
        arr = np.zeros(tuple(data.draw(st.lists(st.integers(0, 4), min_size=1, max_size=3))))
    else:
        arr = np.zeros(0)
    forged = dataclasses.replace(state, **{name: arr})
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "checkpoint.npz"
        _save_checkpoint(path, forged, meta)
        try:
            loaded, _ = load_checkpoint(path)
        except hoctl.HoctlError:
            return
        check_state(loaded)  # what loads is consistent ...
        Swarm.from_state(loaded)  # ... and can be resumed


# ---------------------------------------------------------------- command-line numbers
NUMBERISH = st.one_of(
    st.text(alphabet="0123456789.eE+-_ ٣３ⅷ\u00a0infa", max_size=10),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**30), 10**30).map(str),
)


@FUZZ
@given(text=NUMBERISH)
def test_cli_numbers_are_ascii_finite_or_refused(text):
    import argparse
    import math
    import re

    from hoctl.cli._common import count, finite

    ascii_number = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", re.ASCII)
    try:
        value = finite()(text)
    except argparse.ArgumentTypeError:
        pass
    else:
        assert ascii_number.fullmatch(text.strip()) and math.isfinite(value), text
    try:
        whole = count(minimum=-(10**30))(text)
    except argparse.ArgumentTypeError:
        pass
    else:
        assert re.fullmatch(r"[+-]?\d{1,18}", text.strip(), re.ASCII) and whole == int(text)
