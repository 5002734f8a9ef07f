"""Colours of the playback: the arm palette, the ghost and background colours, colour parsing.

Plain data and :func:`parse_color` only (no matplotlib, no meshcat), so that other views of the
results can share the palette.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from types import MappingProxyType
from typing import Any

import numpy as np

from hoctl.errors import InvalidParameterError

__all__ = [
    "BACKGROUND",
    "GHOST_COLOR",
    "GHOST_OPACITY",
    "NAMED_COLORS",
    "OWN_COLORS",
    "PALETTE",
    "css_color",
    "hex_color",
    "parse_color",
]

#: Arm colours of several results, in order (Okabe–Ito, distinguishable with colour blindness).
PALETTE: tuple[str, ...] = (
    "#e69f00",  # orange
    "#0072b2",  # blue
    "#009e73",  # bluish green
    "#d55e00",  # vermillion
    "#cc79a7",  # reddish purple
    "#56b4e9",  # sky blue
    "#f0e442",  # yellow
    "#000000",  # black
)
#: Colour and opacity of the reference ghost arm.
GHOST_COLOR = "#7f8c9a"
GHOST_OPACITY = 0.35
#: Background gradient (top, bottom), RGB in [0, 1].
BACKGROUND = ((0.93, 0.94, 0.96), (0.66, 0.70, 0.76))

#: Colour names :func:`parse_color` accepts (the palette's colours and a few plain ones).
NAMED_COLORS: MappingProxyType[str, str] = MappingProxyType(
    {
        "orange": "#e69f00",
        "blue": "#0072b2",
        "green": "#009e73",
        "red": "#d55e00",
        "purple": "#cc79a7",
        "cyan": "#56b4e9",
        "yellow": "#f0e442",
        "black": "#000000",
        "white": "#ffffff",
        "grey": "#808080",
        "gray": "#808080",
    }
)
#: Colour specs meaning "the robot's own (URDF) colours".
OWN_COLORS = ("own", "urdf", "robot")


def _rgb(v: int) -> tuple[float, float, float]:
    return ((v >> 16) / 255.0, ((v >> 8) & 255) / 255.0, (v & 255) / 255.0)


def parse_color(spec: Any) -> tuple[float, float, float] | None:
    """An RGB colour in [0, 1] from ``"#rrggbb"``, ``"rrggbb"``, a name, an int ``0xRRGGBB`` or an
    ``(r, g, b)`` triple in [0, 1]; ``None`` for ``"own"`` (the robot's URDF colours).

    Args:
        spec: The colour: a string (hex or one of :data:`NAMED_COLORS` or :data:`OWN_COLORS`,
            case-insensitive), an integer in ``[0, 0xFFFFFF]``, or a sequence of shape ``(3,)``
            or ``(4,)`` (alpha ignored) of values in [0, 1].

    Returns:
        ``(r, g, b)``, each in [0, 1], or ``None`` for the robot's own colours.

    Raises:
        InvalidParameterError: Not a colour.
    """
    if isinstance(spec, str):
        s = spec.strip().lower()
        if s in OWN_COLORS:
            return None
        s = NAMED_COLORS.get(s, s)
        m = re.fullmatch(r"#?([0-9a-f]{6})", s)
        if not m:
            raise InvalidParameterError(
                f"colour {spec!r} is not '#rrggbb', a name ({', '.join(sorted(NAMED_COLORS))}) "
                "or 'own'."
            )
        return _rgb(int(m.group(1), 16))
    if isinstance(spec, (int, np.integer)) and not isinstance(spec, bool) and 0 <= spec <= 0xFFFFFF:
        return _rgb(int(spec))
    try:
        rgb = np.asarray(spec, dtype=float)
    except (TypeError, ValueError):
        rgb = np.zeros(0)
    if rgb.shape in ((3,), (4,)) and np.all(np.isfinite(rgb)) and np.all((rgb >= 0) & (rgb <= 1)):
        return (float(rgb[0]), float(rgb[1]), float(rgb[2]))
    raise InvalidParameterError(f"colour {spec!r} is not '#rrggbb', a name, 0xRRGGBB or (r, g, b).")


def hex_color(rgb: Sequence[float]) -> int:
    """The integer ``0xRRGGBB`` of an RGB(A) colour.

    Args:
        rgb: ``(r, g, b)`` or ``(r, g, b, a)`` in [0, 1] (clipped; alpha ignored).

    Returns:
        The colour as three.js takes it, in ``[0, 0xFFFFFF]``.
    """
    r, g, b = (min(255, max(0, round(float(c) * 255))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def css_color(rgb: Sequence[float]) -> str:
    """The CSS ``"#rrggbb"`` of an RGB(A) colour in [0, 1] (as :func:`hex_color`)."""
    return f"#{hex_color(rgb):06x}"
