"""The bad-input catalogue: every malformed file, option or value a user (or an attacker) can hand
to a hoctl command. Each case must end with exit code 2, exactly one line on stderr that names the
problem, no traceback, and nothing left behind — no output file, no empty folder, no temporary
file, and the input files untouched."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from hoctl.cli import main

CHAIN_LINK = (
    '<link name="l{i}"><inertial><mass value="{mass}"/><origin xyz="0 0 0.05"/>'
    '<inertia ixx="{inertia}" iyy="{inertia}" izz="{inertia}" ixy="0" ixz="0" iyz="0"/>'
    "</inertial>{extra}</link>"
)
CHAIN_JOINT = (
    '<joint name="j{i}" type="revolute"><parent link="l{p}"/><child link="l{i}"/>'
    '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>{mimic}'
    '<limit lower="-3" upper="3" effort="50" velocity="3"/></joint>'
)


def chain_urdf(n=2, *, mass="1.0", inertia="0.01", extra="", tail="", mimic="") -> str:
    links = ['<link name="l0"/>'] + [
        CHAIN_LINK.format(i=i, mass=mass, inertia=inertia, extra=extra if i == 1 else "")
        for i in range(1, n + 1)
    ]
    joints = [
        CHAIN_JOINT.format(i=i, p=i - 1, mimic=mimic if i == n else "") for i in range(1, n + 1)
    ]
    return (
        '<?xml version="1.0"?>\n<robot name="bot" xmlns:drake="http://drake.mit.edu">'
        + "".join(links + joints)
        + tail
        + "</robot>"
    )


ROTOR = (
    '<transmission name="t1"><joint name="j1"/><actuator name="a1">'
    '<drake:rotor_inertia value="{v}"/></actuator></transmission>'
)

URDFS = {
    "mass-blank": chain_urdf(mass=" 2 "),
    "mass-underscore": chain_urdf(mass="1_000"),
    "mass-fullwidth": chain_urdf(mass="２"),
    "mass-1e308": chain_urdf(mass="1e308"),
    "inertia-1e200": chain_urdf(inertia="1e200"),
    "inertia-1e300": chain_urdf(inertia="1e300"),
    "rotor-1e200": chain_urdf(tail=ROTOR.format(v="1e200")),
    "chain-1000": chain_urdf(1000),
    "mimic-self": chain_urdf(3, mimic='<mimic joint="j3"/>'),
    "origin-1e308": chain_urdf().replace('<origin xyz="0 0 0.1"/>', '<origin xyz="0 0 1e308"/>', 1),
    "nested-10000": chain_urdf(extra="<a>" * 10_000 + "</a>" * 10_000),
    "mesh-outside": chain_urdf(
        extra='<visual><geometry><mesh filename="/etc/hostname"/></geometry></visual>'
    ),
}

TOMLS = {
    "nested": "x = " + "[" * 5000 + "]" * 5000 + "\n",
    "dotted": "a" + ".a" * 3000 + " = 1\n",
    "mixed": '[reference]\noffset = [0.1, "a", 0.2]\n',
    "via-2-columns": '[reference]\ntype = "via_points"\ntimes = [0.0, 1.0, 2.0]\n'
    "points = [[0.0, 0.1], [0.1, 0.2], [0.0, 0.0]]\n",
    "dt-tiny": "dt = 1e-300\nT = 1.0\n",
    "unknown-key": 'T = 1.0\ncolour = "red"\n',
    "binary": "\x00\x01\x02binary",
}


def _npz(path: Path, **arrays) -> Path:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path.write_bytes(buf.getvalue())
    return path


@pytest.fixture(scope="module")
def assets(tmp_path_factory):
    """Every bad input of the catalogue, written once (a read-only-in-spirit folder)."""
    root = tmp_path_factory.mktemp("assets")
    for name, text in URDFS.items():
        (root / f"{name}.urdf").write_text(text, encoding="utf-8")
    body = chain_urdf().split("\n", 1)[1]
    utf16 = '<?xml version="1.0" encoding="UTF-16"?>\n<!DOCTYPE r [<!ENTITY e "j1">]>' + body
    (root / "utf16-entity.urdf").write_bytes(
        utf16.replace('name="j1"', 'name="&e;"').encode("utf-16")
    )
    (root / "big.urdf").write_bytes(b"<robot>" + b" " * (9 * 2**20) + b"</robot>")
    for name, text in TOMLS.items():
        (root / f"{name}.toml").write_text(text, encoding="utf-8")

    # a good result and checkpoint to damage
    sim = root / "sim"
    assert main(["simulate", "--controller", "pd", "--T", "0.2", "--out", str(sim)]) == 0
    good = (sim / "pd.npz").read_bytes()
    (root / "empty.npz").write_bytes(b"")
    (root / "truncated.npz").write_bytes(good[: len(good) // 2])
    flipped = bytearray(good)
    flipped[len(flipped) // 3] ^= 0xFF
    (root / "bitflip.npz").write_bytes(bytes(flipped))
    np.save(root / "plain.npy", np.zeros(3))
    (root / "plain.npy").rename(root / "plain.npz")
    with np.load(io.BytesIO(good)) as data:
        members = {k: np.array(data[k]) for k in data.files}
    _npz(root / "header-list.npz", **{**members, "header": np.array(json.dumps([1, 2]))})
    _npz(root / "strings.npz", **{**members, "q": np.full(members["q"].shape, "abc")})
    with zipfile.ZipFile(root / "bomb.npz", "w", zipfile.ZIP_DEFLATED) as z:
        with z.open("q.npy", "w", force_zip64=True) as fh:
            chunk = b"\0" * 2**20
            for _ in range(1100):  # 1.1 GiB of zeros, a few MB on disk
                fh.write(chunk)
    (root / "binary.json").write_bytes(bytes(range(256)) * 4)
    (root / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    (root / "unknown-keys.json").write_text(json.dumps({f"k{i}": i for i in range(200_000)}))
    (root / "ragged.json").write_text(json.dumps({"W0": [[1, 2], [3]]}))
    (root / "params-dir").mkdir()

    ckpt = root / "tune"
    args = ["tune", "--particles", "4", "--iters", "1", "--horizon", "0.2", "--no-progress"]
    assert main([*args, "--out", str(ckpt)]) == 0
    blob = (ckpt / "checkpoint.npz").read_bytes()
    for name, meta_change in {
        "no-counters": lambda m: {k: v for k, v in m.items() if k not in ("evaluations", "nit")},
        "bad-rng": None,
    }.items():
        folder = root / f"ckpt-{name}"
        folder.mkdir()
        with np.load(io.BytesIO(blob)) as data:
            meta, swarm = json.loads(str(data["meta"])), np.array(data["swarm"])
        if meta_change is not None:
            meta = meta_change(meta)
        else:  # the generator state inside the swarm blob: replace it with nonsense
            with np.load(io.BytesIO(swarm.tobytes())) as inner:
                parts = {k: np.array(inner[k]) for k in inner.files}
            inner_meta = json.loads(str(parts["meta"]))
            inner_meta["rng_states"] = [{"bit_generator": "PCG64", "state": "garbage"}]
            parts["meta"] = np.array(json.dumps(inner_meta))
            buf = io.BytesIO()
            np.savez(buf, **parts)
            swarm = np.frombuffer(buf.getvalue(), dtype=np.uint8)
        _npz(folder / "checkpoint.npz", swarm=swarm, meta=np.array(json.dumps(meta)))
    for name, data in {"empty": b"", "garbage": b"PK\x03\x04garbage" * 10}.items():
        (root / f"ckpt-{name}").mkdir()
        (root / f"ckpt-{name}" / "checkpoint.npz").write_bytes(data)

    ur5 = root / "ur5"
    assert (
        main(["simulate", "--robot", "ur5", "--controller", "pd", "--T", "0.1", "--out", str(ur5)])
        == 0
    )
    (root / "a-file").write_text("x")
    (root / "sim-blocked" / "pd_metrics.json").mkdir(parents=True)  # the second output is stuck
    _npz(root / "diverged-text.npz", **{**members, "diverged": np.array("yes")})
    with np.load(io.BytesIO(blob)) as data:
        meta, swarm = json.loads(str(data["meta"])), np.array(data["swarm"])
    with np.load(io.BytesIO(swarm.tobytes())) as inner:
        parts = {k: np.array(inner[k]) for k in inner.files}
    parts["x"] = np.full(parts["x"].shape, np.nan)
    buf = io.BytesIO()
    np.savez(buf, **parts)
    (root / "ckpt-nan").mkdir()
    _npz(
        root / "ckpt-nan" / "checkpoint.npz",
        swarm=np.frombuffer(buf.getvalue(), dtype=np.uint8),
        meta=np.array(json.dumps(meta)),
    )
    return root


def _snapshot(folder: Path) -> dict:
    # files by content time; folders by name only (a file written and removed again touches one)
    return {
        str(p.relative_to(folder)): None if p.is_dir() else p.stat().st_mtime_ns
        for p in folder.rglob("*")
    }


TUNE = ["tune", "--particles", "4", "--iters", "1", "--horizon", "0.2", "--no-progress"]
SIM = ["simulate", "--T", "0.2"]

#: (case, argv with {A} the assets folder, text the error line must contain)
CASES = [
    # URDFs read as Pinocchio reads them, with caps
    ("urdf mass ' 2 '", ["info", "{A}/mass-blank.urdf"], "Pinocchio would not read it"),
    ("urdf mass 1_000", ["info", "{A}/mass-underscore.urdf"], "Pinocchio would not read it"),
    ("urdf mass full-width", ["info", "{A}/mass-fullwidth.urdf"], "Pinocchio would not read it"),
    ("urdf mass 1e308", ["info", "{A}/mass-1e308.urdf"], "masses must be between 0 and"),
    ("urdf inertia 1e200", ["info", "{A}/inertia-1e200.urdf"], "kg·m² per entry"),
    ("urdf inertia 1e300", [*SIM, "--robot", "{A}/inertia-1e300.urdf"], "kg·m² per entry"),
    ("urdf rotor 1e200", ["design", "--robot", "{A}/rotor-1e200.urdf"], "reflected rotor"),
    ("urdf 1000 links", ["info", "{A}/chain-1000.urdf"], "at most 256 joints"),
    ("urdf mimic itself", ["info", "{A}/mimic-self.urdf"], "mimic themselves"),
    ("urdf origin 1e308", ["info", "{A}/origin-1e308.urdf"], "offsets up to"),
    ("urdf nested 10000", ["info", "{A}/nested-10000.urdf"], "not well-formed XML"),
    ("urdf utf-16 entity", ["info", "{A}/utf16-entity.urdf"], "DOCTYPE/ENTITY"),
    ("urdf over 8 MiB", ["info", "{A}/big.urdf"], "more than the 8 MiB"),
    ("urdf mesh outside", ["info", "{A}/mesh-outside.urdf"], "outside the folders"),
    ("urdf missing", ["info", "{A}/nope.urdf"], "does not exist"),
    (
        "allow-mesh-dir not a folder",
        ["info", "ur5", "--allow-mesh-dir", "{A}/a-file"],
        "is not a folder",
    ),
    # horizons, steps, counts
    ("simulate T 1e7", ["simulate", "--T", "1e7"], "plant steps"),
    ("simulate dt 1e-300", ["simulate", "--dt", "1e-300"], "plant steps"),
    ("simulate T 0", ["simulate", "--T", "0"], "argument --T: must be > 0"),
    ("simulate T nan", ["simulate", "--T", "nan"], "must be a finite number"),
    ("simulate late-start nan", [*SIM, "--late-start", "nan"], "must be a finite number"),
    ("tune horizon 0", [*TUNE, "--horizon", "0"], "argument --horizon: must be > 0"),
    ("tune seed -1", [*TUNE, "--seed", "-1"], "argument --seed: must be >= 0"),
    ("tune particles 1e8", [*TUNE, "--particles", "100000000"], "argument --particles"),
    ("tune particles 2.5", [*TUNE, "--particles", "2.5"], "expected a whole number"),
    ("tune workers 0", [*TUNE, "--backend", "process", "--workers", "0"], "argument --workers"),
    ("tune workers -2", [*TUNE, "--backend", "process", "--workers", "-2"], "argument --workers"),
    ("tune extras twice", [*TUNE, "--extras", "a1,a1"], "more than once"),
    (
        "tune extras on smc",
        [*TUNE, "--controller", "smc", "--what", "gains", "--extras", "width"],
        "belong to the RBF network",
    ),
    (
        "tune ray dead address",
        [*TUNE, "--backend", "ray", "--ray-address", "127.0.0.1:1"],
        "no Ray cluster answers",
    ),
    ("bench-pso dim 1e8", ["bench-pso", "--dim", "100000000", "--no-plot"], "argument --dim"),
    (
        "bench-pso pop × dim",
        ["bench-pso", "--dim", "10000", "--pop", "10000", "--no-plot"],
        "coordinates per swarm",
    ),
    (
        "bench-pso functions twice",
        ["bench-pso", "--functions", "f1", "f1", "--no-plot"],
        "more than once",
    ),
    (
        "compare controllers twice",
        ["compare", "--controllers", "pd", "pd", "--out", "o"],
        "more than once",
    ),
    # controller parameters
    (
        "param bool",
        [*SIM, "--controller", "hosmc", "--param", "a1=true"],
        "array of numbers, got True",
    ),
    (
        "param alpha_bounds text",
        [*SIM, "--param", 'alpha_bounds=["a","b"]'],
        "alpha_bounds must be",
    ),
    ("param W0 text", [*SIM, "--param", 'W0=[["a","b"]]'], "W0 must be"),
    ("param W0 ragged", [*SIM, "--param", "W0=[[1,2],[3]]"], "rectangular array"),
    ("param centers ragged", [*SIM, "--param", "centers=[[1,2],[3]]"], "rectangular array"),
    (
        "param params_file=5",
        [*SIM, "--controller", "hosmc-nn-ipso", "--param", "params_file=5"],
        "params_file must be the path",
    ),
    ("params binary", [*SIM, "--params", "{A}/binary.json"], "is not UTF-8 text"),
    ("params 100000 deep", [*SIM, "--params", "{A}/deep.json"], "nests JSON too deeply"),
    ("params folder", [*SIM, "--params", "{A}/params-dir"], "is a folder"),
    (
        "params 200000 unknown keys",
        [*SIM, "--params", "{A}/unknown-keys.json"],
        "more] for controller",
    ),
    ("params ragged W0", [*SIM, "--params", "{A}/ragged.json"], "rectangular array"),
    # results
    ("result empty", ["play", "{A}/empty.npz", "--html", "p.html"], "not a readable hoctl"),
    ("result truncated", ["play", "{A}/truncated.npz", "--html", "p.html"], "not a readable hoctl"),
    ("result bit-flipped", ["play", "{A}/bitflip.npz", "--html", "p.html"], "not a readable hoctl"),
    ("result plain npy", ["play", "{A}/plain.npz", "--html", "p.html"], "not a readable hoctl"),
    (
        "result header list",
        ["play", "{A}/header-list.npz", "--html", "p.html"],
        "not a hoctl result header",
    ),
    (
        "result text arrays",
        ["play", "{A}/strings.npz", "--html", "p.html"],
        "do not hold real numbers",
    ),
    ("result zip bomb", ["play", "{A}/bomb.npz", "--html", "p.html"], "would unpack to"),
    ("result folder", ["play", "{A}/params-dir", "--html", "p.html"], "is a folder"),
    (
        "result on other joints",
        ["play", "{A}/ur5/pd.npz", "--robot", "panda", "--html", "p.html"],
        "joint positions but robot",
    ),
    (
        "result diverged as text",
        ["play", "{A}/diverged-text.npz", "--html", "p.html"],
        "do not hold real numbers",
    ),
    (
        "result more colours",
        ["play", "{A}/sim/pd.npz", "--html", "p.html", "--colors", "red", "blue"],
        "2 colours for 1 result",
    ),
    # scenario files
    ("toml nested 5000", ["simulate", "--scenario", "{A}/nested.toml"], "nested 5000 levels"),
    ("toml dotted 3000", ["simulate", "--scenario", "{A}/dotted.toml"], "levels deep"),
    (
        "toml mixed array",
        ["simulate", "--scenario", "{A}/mixed.toml"],
        "reference.offset must contain numbers only",
    ),
    (
        "toml via 2 columns",
        ["simulate", "--scenario", "{A}/via-2-columns.toml"],
        "reference.points must be",
    ),
    ("toml dt 1e-300", ["simulate", "--scenario", "{A}/dt-tiny.toml"], "plant steps"),
    ("toml unknown key", ["simulate", "--scenario", "{A}/unknown-key.toml"], "colour"),
    ("toml binary", ["simulate", "--scenario", "{A}/binary.toml"], "invalid TOML"),
    # checkpoints
    ("checkpoint empty", [*TUNE, "--resume", "--out", "{A}/ckpt-empty"], "corrupted"),
    ("checkpoint garbage", [*TUNE, "--resume", "--out", "{A}/ckpt-garbage"], "corrupted"),
    (
        "checkpoint no counters",
        [*TUNE, "--resume", "--out", "{A}/ckpt-no-counters"],
        "counter 'evaluations'",
    ),
    ("checkpoint bad rng", [*TUNE, "--resume", "--out", "{A}/ckpt-bad-rng"], "corrupted"),
    ("checkpoint NaN positions", [*TUNE, "--resume", "--out", "{A}/ckpt-nan"], "non-finite"),
    ("resume without checkpoint", [*TUNE, "--resume", "--out", "fresh"], "no tuning checkpoint"),
    # outputs
    ("out is a file", [*SIM, "--controller", "pd", "--out", "{A}/a-file"], "not a folder"),
    ("html is a folder", ["play", "{A}/sim/pd.npz", "--html", "{A}/params-dir"], "is a folder"),
    (
        "out second file blocked",
        [*SIM, "--controller", "pd", "--out", "{A}/sim-blocked"],
        "it is a folder",
    ),  # refused before the run: the result is not written either
    ("out name too long", [*SIM, "--controller", "pd", "--out", "x" * 300], "too long"),
]


@pytest.mark.parametrize(("argv", "match"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_one_clear_line(assets, tmp_path, monkeypatch, capsys, argv, match):
    before = _snapshot(assets)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    argv = [a.replace("{A}", str(assets)) for a in argv]
    code = main(argv)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, err
    assert "Traceback" not in err
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"hoctl {argv[0]}: error: "), lines[0]
    assert match in lines[0], lines[0]
    assert len(lines[0]) < 1000  # no echo of the whole input
    assert "allow_pickle" not in lines[0]  # no NumPy advice to load untrusted data
    assert list(work.iterdir()) == []  # no output, no empty folder, no temporary file
    assert _snapshot(assets) == before  # the inputs untouched (a checkpoint is never changed)


def test_catalogue_covers_every_kind():
    kinds = {c[0].split()[0] for c in CASES}
    assert {
        "urdf",
        "simulate",
        "tune",
        "param",
        "params",
        "result",
        "toml",
        "checkpoint",
        "out",
    } <= kinds
    assert len(CASES) >= 60
