"""The playback's colours: :mod:`hoctl.viz.colors` (shared with the plots), under its former
name."""

from hoctl.viz.colors import (
    BACKGROUND,
    CONTROLLER_COLORS,
    GHOST_COLOR,
    GHOST_OPACITY,
    NAMED_COLORS,
    OWN_COLORS,
    PALETTE,
    assign_colors,
    css_color,
    hex_color,
    parse_color,
)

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
]
