"""Numba, configured for hoctl's compiled kernels (imported only where a kernel is needed, so
``import hoctl`` stays fast).

Kernels are compiled on first use and cached on disk (``cache=True``): beside the package when it
is writable, else under the user's cache folder (``$XDG_CACHE_HOME/hoctl/numba``, by default
``~/.cache/hoctl/numba``), so a read-only install caches too. The first compilation is announced
once on stderr. Whether a loop runs compiled at all is :mod:`hoctl._engine`'s rule
(``HOCTL_COMPILED``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from hoctl._engine import compiled_enabled, marker
from hoctl._engine import user_cache_folder as cache_folder

__all__ = [
    "announce_compilation",
    "cache_folder",
    "clip",
    "compiled_enabled",
    "njit",
    "numpy_sum",
]

_PACKAGE = Path(__file__).resolve().parent


if "NUMBA_CACHE_DIR" not in os.environ and not os.access(_PACKAGE, os.W_OK):
    os.environ["NUMBA_CACHE_DIR"] = str(cache_folder() / "numba")

import numba  # noqa: E402 - after the cache folder is chosen
import numpy as np  # noqa: E402

#: The lock file, in each cache folder, that makes Numba's cache safe for several processes.
CACHE_LOCK = ".hoctl-numba.lock"


def _lock_numba_cache() -> None:
    """Serialise Numba's cache index and data across processes.

    Numba saves a compiled version by reading its function's index, choosing a data file for
    the new signature, writing the index, then the data file. Two processes compiling the same
    function at once (the process pool's workers on a fresh install) can choose the same data
    file, and the index of one is left pointing at the other's machine code: later runs load the
    wrong code for a signature and compute silently wrong numbers (numba#4807). Each save is
    made under an exclusive lock on the folder's :data:`CACHE_LOCK`, each load under a shared
    one.
    """
    try:
        import fcntl

        from numba.core import caching
    except ImportError:  # no flock (Windows), or a Numba without this class: as Numba does
        return
    cls = getattr(caching, "IndexDataCacheFile", None)
    if cls is None or getattr(cls, "_hoctl_locked", False):
        return

    def locked(method, mode):
        def wrapper(self, *args, **kwargs):
            try:
                fd = os.open(os.path.join(self._cache_path, CACHE_LOCK), os.O_RDWR | os.O_CREAT,
                             0o666)  # fmt: skip
            except (OSError, AttributeError):
                return method(self, *args, **kwargs)
            try:
                fcntl.flock(fd, mode)
                return method(self, *args, **kwargs)
            finally:
                os.close(fd)  # releases the lock

        wrapper.__wrapped__ = method
        return wrapper

    cls.save = locked(cls.save, fcntl.LOCK_EX)
    cls.load = locked(cls.load, fcntl.LOCK_SH)
    cls._hoctl_locked = True


_lock_numba_cache()

#: ``@njit`` with hoctl's settings: compiled to machine code, cached on disk, no fast-math (the
#: kernels must give the NumPy reference paths' results to the last bit).
njit = numba.njit(cache=True, fastmath=False, nogil=True)


def bound(kernel, *args):
    """``kernel``'s machine code for the types of ``args``, called without Numba's dispatch.

    A Numba function finds, at every call, the compiled version for its arguments' types; the
    version returned here skips that search (0.15–0.2 µs less per call, 30–50 %, what a loop
    of a few microseconds per step notices). It checks nothing: call it only with arguments of
    exactly the types of ``args`` (the same arrays, or arrays of the same dtype, dimensions and
    layout; Python ints, floats and bools where ``args`` has them). Compiles (or loads from
    the cache) without running the kernel.
    """
    return kernel.compile(tuple(kernel.typeof_pyval(a) for a in args))


def announce_compilation(what: str) -> None:
    """Say once per installed version and kernel cache, on stderr, that the ``what`` kernels
    are being compiled, and leave the marker :func:`hoctl._engine.kernels_cached` reads."""
    path = marker(what)
    if path.exists():
        return
    print(
        f"hoctl: compiling the {what} kernels (once; cached for later runs)...",
        file=sys.stderr,
        flush=True,
    )
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch()
    except OSError:  # a read-only cache: the message may repeat, nothing else changes
        pass


@njit
def clip(x, lo, hi):
    """``numpy.clip(x, lo, hi)`` (``minimum(maximum(x, lo), hi)``) of one value: NaN stays NaN."""
    if x < lo:
        x = lo
    if x > hi:
        x = hi
    return x


@njit
def _block_sum(a, lo, n):
    """NumPy's pairwise sum of a block of at most 128 terms."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - (n % 8):
        j = lo + i
        r0 += a[j]
        r1 += a[j + 1]
        r2 += a[j + 2]
        r3 += a[j + 3]
        r4 += a[j + 4]
        r5 += a[j + 5]
        r6 += a[j + 6]
        r7 += a[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit
def numpy_sum(a, lo, n):
    """``a[lo:lo + n].sum()`` in NumPy's order — its pairwise summation: sequential below 8
    terms, eight accumulators up to 128, the two halves (split at a multiple of 8) above — so a
    kernel's sum is NumPy's sum. Without recursion (Numba's disk cache does not keep recursive
    functions): the halves are visited in order with an explicit stack."""
    if n <= 128:
        return _block_sum(a, lo, n)
    starts = np.empty(64, dtype=np.int64)
    lengths = np.empty(64, dtype=np.int64)
    left = np.empty(64)
    done = np.zeros(64, dtype=np.int64)  # 1: the left half's sum is in ``left``
    top = 0
    starts[0], lengths[0], done[0] = lo, n, 0
    while True:
        length = lengths[top]
        if length > 128:  # split: visit the left half first
            half = length // 2
            half -= half % 8
            top += 1
            starts[top], lengths[top], done[top] = starts[top - 1], half, 0
            continue
        value = _block_sum(a, starts[top], length)
        while True:  # hand the value to the parent: its left half, or its whole sum
            top -= 1
            if top < 0:
                return value
            if done[top] == 0:
                left[top] = value
                done[top] = 1
                half = lengths[top] // 2
                half -= half % 8
                top += 1
                starts[top] = starts[top - 1] + half
                lengths[top] = lengths[top - 1] - half
                done[top] = 0
                break
            value = left[top] + value
