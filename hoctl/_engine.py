"""Which engine runs a loop: hoctl's compiled kernels (Numba) or their NumPy forms.

Both give the same numbers to the last bit (tests/test_compiled.py); they differ in cost. The
compiled kernels are several times faster per step, but the first use of Numba in a process
costs about a second (its import and the initialisation of its CPU target, even with every
kernel cached), and the first use after an install compiles them (10–20 s). So, unless told
otherwise, a loop runs compiled only when the work is enough to repay that, or when Numba is
already loaded in the process (a command that has paid the start-up once); while its kernels
have not been compiled yet (no marker in the kernel cache, :func:`kernels_cached`), only when
the work is enough to repay the compilation. "The work" is the loop's own plus what this process
has already run in the NumPy forms of the same kernels: a command made of many short loops (a
study, a tuning run) pays the NumPy price until it has spent about what compiling costs, then
compiles once — the rule of renting until the rent paid equals the price, which never costs more
than twice the better choice made in hindsight. ``HOCTL_COMPILED`` chooses:

- unset or ``auto``: that rule;
- ``1``/``on``/``true``/``yes``: compiled wherever a kernel applies;
- ``0``/``off``/``false``/``no``: the NumPy forms everywhere.

This module imports nothing heavy: deciding does not load Numba.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = [
    "COMPILED_FROM_STEPS",
    "COMPILED_FROM_STEPS_COLD",
    "compiled_enabled",
    "compiled_mode",
    "kernel_cache_folder",
    "kernels_cached",
    "marker",
    "numba_loaded",
    "reset_spent",
    "worth_compiling",
]

#: Plant steps (times runs) from which a simulation runs compiled in a process that has not
#: loaded Numba yet: about 0.5–1 s of the NumPy loop on a 3–7-joint arm, what Numba's start-up
#: costs (docs/performance.md, "Start-up").
COMPILED_FROM_STEPS = 5000

#: The same before the simulation kernels are compiled: compiling them takes 10–20 s, what
#: about 10⁵ steps of the NumPy loop take (a tuning batch, a robustness study).
COMPILED_FROM_STEPS_COLD = 100_000

#: Work each set of kernels has run in its NumPy forms in this process (:func:`worth_compiling`).
_SPENT: dict[str, float] = {}

_ON = ("1", "on", "true", "yes")
_OFF = ("0", "off", "false", "no")


def compiled_mode() -> str:
    """``"auto"``, ``"on"`` or ``"off"``, from ``HOCTL_COMPILED`` (an unknown value: ``"auto"``)."""
    value = os.environ.get("HOCTL_COMPILED", "auto").strip().lower()
    return "on" if value in _ON else "off" if value in _OFF else "auto"


def compiled_enabled() -> bool:
    """False when ``HOCTL_COMPILED`` turns the compiled paths off."""
    return compiled_mode() != "off"


def worth_compiling(
    work: float, threshold: float, kernels: str | None = None, cold: float = float("inf")
) -> bool:
    """Whether a loop of ``work`` units runs compiled: always with ``HOCTL_COMPILED=1``, never
    with ``0``; otherwise, once the ``kernels`` are compiled (or ``kernels`` is ``None``), when
    Numba is already loaded or the work reaches ``threshold``, and before, when it reaches
    ``cold``. The work counted is ``work`` plus what this process has run of the same kernels
    in their NumPy forms; a loop for which this returns False is counted so."""
    mode = compiled_mode()
    if mode != "auto":
        return mode == "on"
    key = kernels or ""
    total = _SPENT.get(key, 0.0) + float(work)
    if kernels is not None and not kernels_cached(kernels):
        go = total >= cold
    else:
        go = numba_loaded() or total >= threshold
    if not go:
        _SPENT[key] = total
    return go


def reset_spent() -> None:
    """Forget the NumPy work counted by :func:`worth_compiling` (for tests)."""
    _SPENT.clear()


def user_cache_folder() -> Path:
    """hoctl's folder under the user's cache (``$XDG_CACHE_HOME/hoctl``, by default
    ``~/.cache/hoctl``)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "hoctl"


def kernel_cache_folder() -> Path:
    """Where Numba caches hoctl's kernels: ``NUMBA_CACHE_DIR`` when set, else the package's own
    ``__pycache__`` folders when the package is writable, else ``user_cache_folder()/numba``
    (what :mod:`hoctl._jit` configures)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    package = Path(__file__).resolve().parent
    if os.access(package, os.W_OK):
        return package / "__pycache__"
    return user_cache_folder() / "numba"


def marker(kernels: str) -> Path:
    """The file that says the ``kernels`` (``"simulation"``, ``"swarm"``) have been compiled
    into :func:`kernel_cache_folder` by this version of hoctl and Numba."""
    from importlib.metadata import PackageNotFoundError, version

    from hoctl import __version__

    try:
        numba_version = version("numba")
    except PackageNotFoundError:
        numba_version = "none"
    name = f"hoctl-compiled-{__version__}-numba-{numba_version}-{kernels}"
    return kernel_cache_folder() / name


def kernels_cached(kernels: str) -> bool:
    """Whether :func:`marker` of ``kernels`` exists (a stat; Numba is not loaded)."""
    try:
        return marker(kernels).exists()
    except OSError:
        return False


def numba_loaded() -> bool:
    """Whether this process has imported Numba (its start-up is then paid)."""
    return "numba" in sys.modules
