"""A cache of the structural reading of URDFs already validated, so a later load of the same file
skips yourdfpy (whose import, with the trimesh it pulls in, is most of a short command's start).

An entry holds what :func:`hoctl.robot.urdf.read_urdf` takes from yourdfpy once the file has
passed every check — the robot's name, the links' masses and inertials, the joints — and the
warnings that reading gave (replayed on every hit). It is keyed by a SHA-256 over the file's
bytes, where it was read from, the ``strict_inertia`` flag, hoctl's and yourdfpy's versions and
the source of the modules that validate, so any change to one of them reads the file afresh.
Only files that passed are cached: a bad file is read, and refused, every time. Entries live in
``$XDG_CACHE_HOME/hoctl/urdf`` (by default ``~/.cache/hoctl/urdf``; at most :data:`MAX_ENTRIES`,
the oldest removed first), are written atomically, and an unreadable entry is ignored.
``HOCTL_URDF_CACHE=0`` turns the cache off.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from functools import cache
from pathlib import Path
from typing import Any

__all__ = ["MAX_ENTRIES", "Reading", "cache_enabled", "entry_path", "load", "store"]

#: The format of an entry (a change here invalidates every entry).
_SCHEMA = 1
#: Entries kept; storing beyond it removes the least recently written ones.
MAX_ENTRIES = 256

#: One reading: ``(name, masses, joints, inertials, warnings)`` — the robot's name, each link's
#: mass [kg], the joints as :class:`~hoctl.robot.urdf.JointSpec` field tuples, each link's
#: ``(mass, origin 4×4, inertia 3×3)`` as nested lists, the warnings' messages.
Reading = tuple[str, dict[str, float], list[list[Any]], dict[str, list[Any]], list[str]]


def cache_enabled() -> bool:
    """False when ``HOCTL_URDF_CACHE`` is ``0``/``false``/``no``/``off``."""
    flag = os.environ.get("HOCTL_URDF_CACHE", "1").strip().lower()
    return flag not in ("0", "false", "no", "off")


@cache
def _code_digest() -> str:
    """The versions and validating source the entries depend on."""
    import importlib.util
    from importlib import metadata

    from hoctl import __version__

    digest = hashlib.sha256(f"{_SCHEMA} {__version__}".encode())
    # yourdfpy's installed version, by its module file (path, size, mtime): what a reinstall
    # changes, read in microseconds (importlib.metadata scans every distribution: ~0.1 s)
    spec = importlib.util.find_spec("yourdfpy")
    origin = getattr(spec, "origin", None)
    if origin:
        st = os.stat(origin)
        digest.update(f"{origin} {st.st_size} {st.st_mtime_ns}".encode())
    else:  # pragma: no cover - a dependency
        try:
            digest.update(metadata.version("yourdfpy").encode())
        except metadata.PackageNotFoundError:
            pass
    here = Path(__file__).resolve().parent
    for module in ("urdf.py", "urdf_checks.py", "_checks.py", "urdf_cache.py"):
        try:
            digest.update((here / module).read_bytes())
        except OSError:  # pragma: no cover - a broken install: never trust an entry
            digest.update(os.urandom(16))
    return digest.hexdigest()


def entry_path(data: bytes, where: str, strict: bool) -> Path:
    """Where the entry of this reading lives."""
    digest = hashlib.sha256(_code_digest().encode())
    digest.update(f"\0{where}\0{bool(strict)}\0".encode())
    digest.update(data)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "hoctl" / "urdf" / f"{digest.hexdigest()}.json"


def load(data: bytes, where: str, strict: bool) -> Reading | None:
    """The cached reading of this file, or ``None`` (no entry, an unreadable one, or the cache
    off)."""
    if not cache_enabled():
        return None
    try:
        entry = json.loads(entry_path(data, where, strict).read_text(encoding="utf-8"))
        reading = (entry["name"], entry["masses"], entry["joints"], entry["inertials"],
                   entry["warnings"])  # fmt: skip
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not ((reading[0] is None or isinstance(reading[0], str)) and isinstance(reading[1], dict)
            and isinstance(reading[2], list) and isinstance(reading[3], dict)
            and isinstance(reading[4], list)):  # fmt: skip
        return None
    return reading


def store(data: bytes, where: str, strict: bool, reading: Reading) -> None:
    """Keep the reading of a file that passed (silently nothing when the cache folder cannot be
    written)."""
    if not cache_enabled():
        return
    name, masses, joints, inertials, messages = reading
    text = json.dumps(
        {"name": name, "masses": masses, "joints": joints, "inertials": inertials,
         "warnings": messages},
        allow_nan=True,
    )  # fmt: skip
    path = entry_path(data, where, strict)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".json")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        _prune(path.parent)
    except OSError:  # a read-only home: no cache, nothing else changes
        pass


def _prune(folder: Path) -> None:
    """Keep the :data:`MAX_ENTRIES` most recently written entries."""
    entries = [e for e in os.scandir(folder) if e.name.endswith(".json") and e.is_file()]
    if len(entries) <= MAX_ENTRIES:
        return
    entries.sort(key=lambda e: e.stat().st_mtime_ns)
    for entry in entries[: len(entries) - MAX_ENTRIES]:
        Path(entry.path).unlink(missing_ok=True)
