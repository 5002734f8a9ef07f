"""Colours of every view of the results — plots and playback alike: the palette, one fixed
colour per built-in controller (:func:`assign_colors`), the ghost and background colours of the
playback, colour parsing.

Plain data and functions only (no matplotlib, no meshcat).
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
    "CONTROLLER_COLORS",
    "GHOST_COLOR",
    "GHOST_OPACITY",
    "NAMED_COLORS",
    "OWN_COLORS",
    "PALETTE",
    "assign_colors",
    "css_color",
    "hex_color",
    "parse_color",
    "shaded",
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
#: The colour of each built-in controller, the same in every plot and playback whatever the
#: order or the set of results (palette colours; SMC and the paper's three network variants are
#: the paper's four, kept far apart).
CONTROLLER_COLORS: MappingProxyType[str, str] = MappingProxyType(
    {
        "smc": "#d55e00",  # vermillion
        "hosmc": "#e69f00",  # orange
        "hosmc-nna": "#cc79a7",  # reddish purple
        "hosmc-nn-pso": "#009e73",  # bluish green
        "hosmc-nn-ipso": "#0072b2",  # blue
        "computed-torque": "#56b4e9",  # sky blue
        "pd": "#000000",  # black
    }
)
#: Colours for results that are not built-in controllers, after the palette's free ones.
_EXTRA = ("#882255", "#44aa99", "#999933", "#332288", "#aa4499", "#117733", "#888888")


def assign_colors(labels: Sequence[str]) -> list[str]:
    """One ``"#rrggbb"`` colour per label: a built-in controller's own colour
    (:data:`CONTROLLER_COLORS`; a label such as ``"smc [2]"`` or ``"smc (tuned)"`` counts as
    ``smc`` when no other label does); the others the palette's colours no label took, in
    order, then a few more (then repeating)."""
    keys = [str(x).split(" ")[0].strip().lower() for x in labels]
    colors: list[str | None] = []
    taken = set()
    for label, key in zip(labels, keys, strict=True):
        own = CONTROLLER_COLORS.get(str(label).lower())
        if own is None and keys.count(key) == 1:
            own = CONTROLLER_COLORS.get(key)
        if own is not None and own in taken:
            own = None
        colors.append(own)
        if own is not None:
            taken.add(own)
    free = [c for c in (*PALETTE, *_EXTRA) if c not in taken and c != "#f0e442"]
    out, k = [], 0
    for c in colors:
        if c is None:
            c = free[k % len(free)]
            k += 1
        out.append(c)
    return out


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


def shaded(rgb: tuple[float, float, float] | None) -> tuple[float, float, float] | None:
    """``rgb`` as a 3-D arm's tint: a colour too dark to show shading (black, PD's in the plots:
    every channel below 0.25) is lifted to a dark grey of the same hue, so that the lit links of
    the arm stay visible against the background; other colours unchanged."""
    if rgb is None or max(rgb) >= 0.25:
        return rgb
    return tuple(0.3 + 0.7 * c for c in rgb)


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
