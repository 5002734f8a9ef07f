"""Numba, configured for hoctl's compiled kernels (imported only where a kernel is needed, so
``import hoctl`` stays fast).

Kernels are compiled on first use and cached on disk (``cache=True``): beside the package when it
is writable, else under the user's cache folder (``$XDG_CACHE_HOME/hoctl/numba``, by default
``~/.cache/hoctl/numba``), so a read-only install caches too. The first compilation is announced
once on stderr. ``HOCTL_COMPILED=0`` turns the compiled paths off everywhere (the NumPy reference
paths run instead).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["announce_compilation", "cache_folder", "compiled_enabled", "njit"]

_PACKAGE = Path(__file__).resolve().parent


def cache_folder() -> Path:
    """Where hoctl keeps its own cache (the compile marker; numba's cache when the package
    folder is read-only)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "hoctl"


def compiled_enabled() -> bool:
    """False when ``HOCTL_COMPILED`` is ``0``/``false``/``no``/``off``, or Numba is missing."""
    flag = os.environ.get("HOCTL_COMPILED", "1").strip().lower()
    if flag in ("0", "false", "no", "off"):
        return False
    try:
        import importlib.util

        return importlib.util.find_spec("numba") is not None
    except (ImportError, ValueError):  # pragma: no cover
        return False


if "NUMBA_CACHE_DIR" not in os.environ and not os.access(_PACKAGE, os.W_OK):
    os.environ["NUMBA_CACHE_DIR"] = str(cache_folder() / "numba")

import numba  # noqa: E402 - after the cache folder is chosen

#: ``@njit`` with hoctl's settings: compiled to machine code, cached on disk, no fast-math (the
#: kernels must give the NumPy reference paths' results to the last bit).
njit = numba.njit(cache=True, fastmath=False, nogil=True)


def announce_compilation(what: str) -> None:
    """Say once per installed version, on stderr, that the kernels are being compiled."""
    from hoctl import __version__

    marker = cache_folder() / f"compiled-{__version__}-numba-{numba.__version__}-{what}"
    if marker.exists():
        return
    print(
        f"hoctl: compiling the {what} kernels (once; cached for later runs)...",
        file=sys.stderr,
        flush=True,
    )
    try:
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.touch()
    except OSError:  # a read-only home: the message may repeat, nothing else changes
        pass
