"""Exceptions raised by hoctl.

Every error hoctl raises on purpose derives from :class:`HoctlError`, and its message says what is
wrong and what to do about it. The subclasses also derive from the matching builtin exception
(``ValueError``, ``FileNotFoundError``, ...) so generic handlers keep working.
"""

from __future__ import annotations

__all__ = [
    "BackendError",
    "HoctlError",
    "HoctlWarning",
    "InvalidParameterError",
    "RobotNotFoundError",
    "ShapeError",
    "URDFError",
    "UnknownModelError",
    "listed",
]


class HoctlError(Exception):
    """Base class of every error raised by hoctl."""


class BackendError(HoctlError, RuntimeError):
    """The machinery failed, not the input: a worker pool that broke (a worker killed, out of
    memory), a Ray cluster lost during the work. The command line exits 1 for it (2 is for bad
    input)."""


class HoctlWarning(UserWarning):
    """Something suspicious that hoctl accepted (e.g. a slightly non-physical inertia in a URDF)."""


class URDFError(HoctlError, ValueError):
    """A URDF file is missing, malformed, unsafe or describes a non-physical robot."""


class RobotNotFoundError(HoctlError, KeyError):
    """A robot name is neither bundled with hoctl nor known to example-robot-data."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class ShapeError(HoctlError, ValueError):
    """An array argument has the wrong shape or contains non-finite values."""


class InvalidParameterError(HoctlError, ValueError):
    """A parameter (gain, option, joint name, ...) is outside its valid range."""


class UnknownModelError(HoctlError, AttributeError):
    """A controller asked its :class:`~hoctl.Knowledge` for a part of the model its uncertainty
    mode does not know (gravity in the paper's mode, which knows M(q) only)."""


def listed(names, limit: int = 8) -> str:
    """``names`` for a message, at most ``limit`` of them (``['a', 'b', ... 1 998 more]``), so a
    message stays one short line whatever the input holds."""
    names = [str(n)[:60] for n in names]
    if len(names) <= limit:
        return repr(names)
    shown = ", ".join(repr(n) for n in names[:limit])
    return f"[{shown}, ... {len(names) - limit:,} more]"
