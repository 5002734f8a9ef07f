"""Controllers from outside hoctl: a user's module or ``.py`` file (``--import``, a scenario
file's ``import = [...]``) and installed packages (the ``hoctl.controllers`` entry point group).
An imported module may register optimisers instead, or as well (:func:`hoctl.optim.register_method`:
``hoctl tune --import FILE --optimizer NAME``).

A module registers its controllers when it is imported (``@hoctl.controllers.register`` on each
class). An entry point names a module (imported) or a controller class (registered)::

    [project.entry-points."hoctl.controllers"]
    my-ctc = "my_package.controllers:MyComputedTorque"
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from pathlib import Path

from hoctl.controllers.registry import ENTRY_POINT_GROUP, load_entry_points
from hoctl.errors import HoctlError

__all__ = [
    "ENTRY_POINT_GROUP",
    "ImportCycleError",
    "import_controllers",
    "imported",
    "load_entry_points",
]

_IMPORTED: dict[str, list[str]] = {}
_IN_PROGRESS: set[str] = set()


class ImportCycleError(HoctlError):
    """A module imported again while its own import runs (reported once, not at every level)."""


def _is_path(spec: str) -> bool:
    return spec.endswith(".py") or "/" in spec or "\\" in spec


def _key(spec: str, base: str | Path | None) -> str:
    """The key an import is remembered by: the resolved file, or the module name."""
    spec = spec.strip()
    if _is_path(spec):
        path = Path(spec).expanduser()
        if not path.is_absolute() and base is not None:
            path = Path(base) / path
        return str(path.resolve())
    return spec


def imported(spec: str, *, base: str | Path | None = None) -> bool:
    """Whether ``spec`` (as :func:`import_controllers` takes it) was imported already in this
    process (by the user's ``--import``, or an earlier trusted scenario)."""
    return isinstance(spec, str) and bool(spec.strip()) and _key(spec, base) in _IMPORTED


def import_controllers(spec: str, *, base: str | Path | None = None) -> list[str]:
    """Import a module of controllers: a ``.py`` file (relative to ``base``, default the
    working directory) or a module name on ``sys.path``. Importing the same file twice does it
    once.

    Returns:
        The controller names the import registered (those it registered the first time), then
        the optimiser names it registered.

    Raises:
        HoctlError: The file or module is missing, fails to import (the error and its line are
            named), or registers neither a controller nor an optimiser.
    """
    from hoctl.controllers.registry import REGISTRY

    if not isinstance(spec, str) or not spec.strip():
        raise HoctlError(f"--import needs a .py file or a module name, got {spec!r}.")
    spec = spec.strip()
    if _is_path(spec):
        path = Path(spec).expanduser()
        if not path.is_absolute() and base is not None:
            path = Path(base) / path
        path = path.resolve()
        key = str(path)
        if key in _IMPORTED:
            return _IMPORTED[key]
        if not path.is_file():
            raise HoctlError(f"cannot import controllers from '{path}': no such file.")
    else:
        key = spec
        if key in _IMPORTED:
            return _IMPORTED[key]
    if key in _IN_PROGRESS:
        raise ImportCycleError(
            f"'{spec}' is imported again while it is being imported (it loads a scenario that "
            "imports it); a module of controllers should not load scenarios at import time."
        )
    _IN_PROGRESS.add(key)
    try:
        return _import(spec, key, path if _is_path(spec) else None, REGISTRY)
    finally:
        _IN_PROGRESS.discard(key)


def _import(spec: str, key: str, path, REGISTRY) -> list[str]:
    from hoctl.optim.methods import METHODS

    before = dict(REGISTRY)
    methods_before = dict(METHODS)
    try:
        if _is_path(spec):
            digest = hashlib.sha256(key.encode()).hexdigest()[:10]
            name = f"hoctl_user_{path.stem.replace('-', '_')}_{digest}"
            module_spec = importlib.util.spec_from_file_location(name, path)
            module = importlib.util.module_from_spec(module_spec)
            sys.modules[name] = module
            module_spec.loader.exec_module(module)
        else:
            importlib.import_module(spec)
    except ModuleNotFoundError as exc:
        if not _is_path(spec) and exc.name == spec.split(".")[0]:
            raise HoctlError(
                f"cannot import controllers from module '{spec}': no such module (give a .py "
                "file, or a module on PYTHONPATH)."
            ) from None
        raise HoctlError(f"cannot import controllers from '{spec}': {exc}.") from None
    except SyntaxError as exc:
        raise HoctlError(
            f"cannot import controllers from '{spec}': syntax error at line {exc.lineno}: "
            f"{exc.msg}."
        ) from None
    except HoctlError:
        raise
    except SystemExit as exc:  # a module that exits would end hoctl silently, with its code
        raise HoctlError(
            f"cannot import controllers from '{spec}': it called sys.exit({exc.code!r}) while "
            "being imported (a module of controllers defines them; it does not exit)."
        ) from None
    except Exception as exc:  # the user's module failed: say where, not a traceback
        tb = exc.__traceback__
        line = None
        while tb is not None:
            if Path(tb.tb_frame.f_code.co_filename).resolve() == Path(key).resolve():
                line = tb.tb_lineno
            tb = tb.tb_next
        where = f" (line {line})" if line else ""
        raise HoctlError(
            f"cannot import controllers from '{spec}': {type(exc).__name__}{where}: {exc}"
        ) from None
    added = sorted(n for n in REGISTRY if before.get(n) is not REGISTRY[n])
    added += sorted(n for n in METHODS if methods_before.get(n) is not METHODS[n])
    if not added:
        raise HoctlError(
            f"'{spec}' registered no controller: decorate each controller class with "
            "@hoctl.controllers.register (docs/controllers.md, 'Writing your own'), or "
            "register an optimiser with hoctl.optim.register_method (docs/optim.md)."
        )
    _IMPORTED[key] = added
    return added
