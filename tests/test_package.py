"""Package hygiene: fast import, exported names resolve."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

import hoctl

HEAVY = ("pinocchio", "scipy", "matplotlib", "meshcat", "yourdfpy", "ray", "example_robot_data")


def test_import_hoctl_does_not_import_heavy_dependencies():
    code = f"import sys, hoctl; print(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"import hoctl pulled in: {out.stdout.strip()}"


def test_cli_help_does_not_import_pinocchio():
    code = (
        "import sys, contextlib, io\n"
        "from hoctl.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try: main(['--help'])\n"
        "    except SystemExit: pass\n"
        "print('pinocchio' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize(
    "module", ["hoctl", "hoctl.robot", "hoctl.errors", "hoctl.cli", "hoctl.optim", "hoctl.paper"]
)
def test_all_exports_resolve(module):
    mod = importlib.import_module(module)
    for name in mod.__all__:
        assert getattr(mod, name) is not None, f"{module}.{name}"


def test_every_public_subpackage_is_an_attribute_of_hoctl():
    """``hoctl.<name>`` for every public module of the package (a missing lazy entry raises
    AttributeError, which a check of ``__all__`` alone never meets); only the command line and
    the package data are not attributes."""
    code = (
        "import hoctl, pkgutil, types\n"
        "names = [m.name for m in pkgutil.iter_modules(hoctl.__path__) if m.name[0] != '_']\n"
        "bad = [n for n in names if n not in ('cli', 'data')\n"
        "       and not isinstance(getattr(hoctl, n, None), types.ModuleType)]\n"
        "print(len(names), bad)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    count, bad = out.stdout.split(" ", 1)
    assert int(count) >= 14 and bad.strip() == "[]", out.stdout


def test_version_is_a_string():
    assert isinstance(hoctl.__version__, str) and hoctl.__version__.count(".") == 2
