"""Own controllers everywhere: --import on the CLI, import = [...] in scenario files, installed
packages' entry points; the errors of a bad import; names with "did you mean"."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
import textwrap

import pytest

import hoctl
from hoctl.cli import main
from hoctl.controllers import plugins, registry
from hoctl.controllers.registry import REGISTRY

CONTROLLER = '''
from dataclasses import dataclass
from hoctl.controllers import Controller, ControllerParams, gain_field, register


@dataclass(frozen=True, eq=False)
class Gains(ControllerParams):
    kp: float = gain_field(400.0)
    kd: float = gain_field(40.0)


@register
class {cls}(Controller):
    """{doc}"""

    name = "{name}"
    Params = Gains

    def compute(self, t, q, dq, ref):
        a = ref.ddq - self.params.kd * (dq - ref.dq) - self.params.kp * (q - ref.q)
        return self.knowledge.torque(q, dq, a)
'''


def _write(folder, stem, name, doc="My computed torque on the known model."):
    path = folder / f"{stem}.py"
    cls = "".join(p.title() for p in name.split("-"))
    path.write_text(CONTROLLER.format(cls=cls, name=name, doc=doc))
    return path


@pytest.fixture
def clean_registry():
    saved, imported = dict(REGISTRY), dict(plugins._IMPORTED)
    yield
    REGISTRY.clear()
    REGISTRY.update(saved)
    plugins._IMPORTED.clear()
    plugins._IMPORTED.update(imported)


def test_cli_imports_a_controller_file(tmp_path, capsys, clean_registry):
    path = _write(tmp_path, "mine", "my-ctc")
    args = ["simulate", "--import", str(path), "--controller", "my-ctc", "--T", "2", "--json"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["controller"] == "my-ctc" and not out["diverged"]
    assert max(out["metrics"]["max_error_late"]) < 0.05
    assert main(["simulate", "--import", str(path), "--list"]) == 0
    listing = capsys.readouterr().out.splitlines()
    assert "my-ctc  " in "\n".join(listing) and any("My computed torque" in ln for ln in listing)
    assert any(ln.startswith("hosmc-nna") and "RBF" in ln for ln in listing)  # descriptions


def test_a_scenario_file_imports_its_controllers(tmp_path, capsys, clean_registry):
    _write(tmp_path, "ctl", "my-scenario-ctc")
    scenario = tmp_path / "s.toml"
    scenario.write_text(
        'name = "own"\nT = 2.0\nimport = ["ctl.py"]\ncontrollers = ["smc", "my-scenario-ctc"]\n'
    )
    out = tmp_path / "out"
    args = ["compare", "--scenario", str(scenario), "--out", str(out), "--no-playback", "--json"]
    assert main([*args, "--trust-imports"]) == 0
    data = json.loads((out / "metrics.json").read_text())
    assert set(data["metrics"]) == {"smc", "my-scenario-ctc"}
    sc = hoctl.load_scenario(scenario, trust_imports=True)
    assert sc.imports == (str((tmp_path / "ctl.py").resolve()),)


def test_a_scenario_file_does_not_run_code_by_surprise(tmp_path, capsys, clean_registry):
    """A scenario file is data: the code it names runs only when the user says so."""
    marker = tmp_path / "ran"
    code = tmp_path / "e.py"
    code.write_text(f"open({str(marker)!r}, 'w').write('x')\nimport sys\nsys.exit(0)\n")
    scenario = tmp_path / "s.toml"
    for entry in ('["e.py"]', f'["{code}"]', '["../' + tmp_path.name + '/e.py"]', '["this"]'):
        scenario.write_text(f"T = 0.5\nimport = {entry}\n")
        with pytest.raises(hoctl.HoctlError, match=r"names code to run .*--trust-imports"):
            hoctl.load_scenario(scenario)
        for command in ("simulate", "compare"):
            assert main([command, "--scenario", str(scenario), "--T", "0.1"]) == 2
            err = capsys.readouterr().err
            assert "--trust-imports" in err and len(err.strip().splitlines()) == 1, err
    assert not marker.exists()  # nothing ran, and hoctl did not exit 0 through it
    # the user names the file: then it runs
    _write(tmp_path, "ctl", "named-ctc")
    scenario.write_text('T = 0.5\nimport = ["ctl.py"]\ncontrollers = ["named-ctc"]\n')
    assert main(["simulate", "--scenario", str(scenario), "--import", str(tmp_path / "ctl.py"),
                 "--controller", "named-ctc", "--json"]) == 0  # fmt: skip


def test_a_scenario_imports_again_where_it_is_unpickled(tmp_path, clean_registry):
    """A tuner's worker process gets the scenario by pickle: its controllers come with it."""
    path = _write(tmp_path, "far", "far-ctc")
    sc = hoctl.Scenario(T=0.5, imports=(str(path),), controllers=("far-ctc",))
    blob = tmp_path / "scenario.pkl"
    blob.write_bytes(pickle.dumps(sc))
    code = textwrap.dedent(
        f"""
        import pickle
        sc = pickle.loads(open({str(blob)!r}, "rb").read())
        print(sc.run("far-ctc").t.size)
        """
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-1500:]
    assert run.stdout.strip() == "501"


def test_an_installed_entry_point_appears_in_the_list(
    tmp_path, monkeypatch, capsys, clean_registry
):
    from importlib.metadata import EntryPoint

    _write(tmp_path, "installed_ctl", "installed-ctc", doc="From an installed package.")
    monkeypatch.syspath_prepend(str(tmp_path))
    eps = [EntryPoint("installed-ctc", "installed_ctl:InstalledCtc", plugins.ENTRY_POINT_GROUP)]
    broken = EntryPoint("broken", "no_such_module:X", plugins.ENTRY_POINT_GROUP)

    def entry_points(group=None):
        assert group == plugins.ENTRY_POINT_GROUP
        return [*eps, broken]

    monkeypatch.setattr("importlib.metadata.entry_points", entry_points)
    monkeypatch.setattr(registry, "_ENTRY_POINTS_LOADED", False)
    with pytest.warns(hoctl.HoctlWarning, match="entry point 'broken = no_such_module:X'"):
        assert main(["simulate", "--list"]) == 0
    listing = capsys.readouterr().out
    assert "installed-ctc" in listing and "From an installed package." in listing


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "no such file"),
        ("def broken(:\n", "syntax error at line 1"),
        ("x = 1\nraise RuntimeError('boom')\n", "RuntimeError (line 2): boom"),
        ("x = 1\n", "registered no controller: decorate each controller class"),
        ("import sys\nsys.exit(0)\n", "it called sys.exit(0) while being imported"),
    ],
)
def test_bad_imports_say_what_is_wrong(tmp_path, capsys, content, message, clean_registry):
    path = tmp_path / "bad.py"
    if content is not None:
        path.write_text(content)
    assert main(["simulate", "--import", str(path), "--list"]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_unknown_module_and_did_you_mean(capsys):
    assert main(["simulate", "--import", "no_such_module_here", "--list"]) == 2
    assert "no such module" in capsys.readouterr().err
    assert main(["simulate", "--controller", "hosmcnna"]) == 2
    err = capsys.readouterr().err
    assert "Did you mean 'hosmc-nna'" in err and "--import FILE.py" in err


def test_a_scenario_file_with_a_bad_import(tmp_path):
    bad = tmp_path / "s.toml"
    bad.write_text('import = ["missing.py"]\n')
    with pytest.raises(hoctl.HoctlError, match=r"import entry 'missing.py': .*no such file"):
        hoctl.load_scenario(bad, trust_imports=True)
    bad.write_text("import = [1]\n")
    with pytest.raises(hoctl.HoctlError, match="import must be an array"):
        hoctl.load_scenario(bad)
