"""Interrupts that work at every moment: SIGINT and SIGTERM raise :class:`Interrupted`.

The command line installs :func:`install` before anything heavy is imported. Python's own SIGINT
handler raises ``KeyboardInterrupt`` at the next bytecode, wherever that is: inside a module being
imported, where a library catching ``BaseException`` swallows it (trimesh's optional-import
guards) or a native extension's initialisation aborts the process on it (nanobind), or inside
Numba's compilation, whose LLVM callbacks lose it, or inside matplotlib's drawing, which turned it
into another error. The handler here raises only outside those: a signal that arrives there is
recorded and sent again a few milliseconds later, until it lands in ordinary code. SIGTERM, which
would otherwise kill the process without cleanup (temporary files, the tuner's checkpoint), takes
the same path.
SIGXFSZ is ignored so a file-size limit makes a write fail with an ``OSError`` (reported as an
error) instead of killing the process.
"""

from __future__ import annotations

import os
import signal
import threading

__all__ = ["Interrupted", "install", "raise_pending"]

_pending: int | None = None
_raised = False


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived.

    Attributes:
        signum: The signal's number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)

    @property
    def exit_code(self) -> int:
        """The shell's convention: 128 + the signal number (130 for SIGINT, 143 for SIGTERM)."""
        return 128 + self.signum


#: Seconds after which a signal that arrived during an import is delivered again.
_RETRY_S = 0.02
_IMPORT_FILES = ("<frozen importlib._bootstrap>", "<frozen importlib._bootstrap_external>")


#: Packages whose Python code must not be interrupted by an exception: Numba compiling a kernel
#: (its LLVM callbacks run through ctypes, where an exception is printed and lost), and
#: matplotlib drawing a figure (an interrupt mid-layout surfaced as its "Invalid bounding box";
#: a figure takes well under a second, so the signal lands just after it).
_CRITICAL = (f"{os.sep}numba{os.sep}", f"{os.sep}llvmlite{os.sep}", f"{os.sep}matplotlib{os.sep}")


def _importing(frame) -> bool:
    """Whether the interrupted code is an import or a kernel's compilation."""
    while frame is not None:
        name = frame.f_code.co_filename
        if name in _IMPORT_FILES or any(part in name for part in _CRITICAL):
            return True
        frame = frame.f_back
    return False


def _again(signum: int) -> None:
    if not _raised:
        os.kill(os.getpid(), signum)


def _handler(signum, frame) -> None:
    global _pending, _raised
    _pending = signum
    if _raised:  # the run is already stopping (cleanup, the final message): let it finish
        return
    if _importing(frame):  # not now: see the module's docstring
        timer = threading.Timer(_RETRY_S, _again, (signum,))
        timer.daemon = True
        timer.start()
        return
    _raised = True
    raise Interrupted(signum)


def install() -> None:
    """Route SIGINT and SIGTERM to :class:`Interrupted`; ignore SIGXFSZ (main thread only)."""
    global _pending, _raised
    _pending, _raised = None, False
    signal.signal(signal.SIGINT, _handler)
    signal.signal(signal.SIGTERM, _handler)
    if hasattr(signal, "SIGXFSZ"):
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)


def raise_pending() -> None:
    """Raise :class:`Interrupted` again if a signal arrived and was swallowed on the way."""
    global _raised
    if _pending is not None and not _raised:
        _raised = True
        raise Interrupted(_pending)
