"""Helpers shared by the subcommands: example-bearing help, tables, JSON output."""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Sequence
from typing import Any

__all__ = [
    "OnePassParser",
    "add_command",
    "count",
    "finite",
    "format_table",
    "metric_rows",
    "print_json",
]


class OnePassParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line: ``hoctl CMD: error: ... (see --help)``."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


#: The numbers the command line takes: ASCII digits, an optional sign, point and exponent (what
#: the URDF reader takes too; no ``_`` separators, no full-width or other scripts' digits).
NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", re.ASCII)
WHOLE = re.compile(r"[+-]?\d{1,18}", re.ASCII)


def parse_number(text: str) -> float:
    """A finite number in the command line's grammar (:data:`NUMBER`); ``ValueError`` else."""
    text = str(text).strip()
    if not NUMBER.fullmatch(text):
        raise ValueError(f"not a number: {text!r}")
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"not finite: {text!r}")
    return value


def count(minimum: int = 1, maximum: int | None = None):
    """An argparse ``type``: an integer in ``[minimum, maximum]`` (``True``/``1.5`` refused)."""

    def parse(text: str) -> int:
        if not WHOLE.fullmatch(text.strip()):
            raise argparse.ArgumentTypeError(
                f"expected a whole number (ASCII digits, at most 18), got {text!r}"
            )
        value = int(text, 10)
        if value < minimum or (maximum is not None and value > maximum):
            upper = f" and <= {maximum:,}" if maximum is not None else ""
            raise argparse.ArgumentTypeError(f"must be >= {minimum}{upper}, got {value:,}")
        return value

    parse.__name__ = "count"
    return parse


def finite(minimum: float | None = None, maximum: float | None = None, *, open_min=False):
    """An argparse ``type``: a finite float in the range (``open_min``: strictly above it)."""

    def parse(text: str) -> float:
        if text.strip().lower().lstrip("+-") in ("inf", "infinity", "nan"):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
        if not NUMBER.fullmatch(text.strip()):
            raise argparse.ArgumentTypeError(
                f"expected a number (ASCII digits, e.g. 0.5 or 1e-3), got {text!r}"
            )
        value = float(text)
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
        low_bad = minimum is not None and (value <= minimum if open_min else value < minimum)
        if low_bad or (maximum is not None and value > maximum):
            low = "" if minimum is None else (f"> {minimum:g}" if open_min else f">= {minimum:g}")
            high = "" if maximum is None else f"<= {maximum:g}"
            raise argparse.ArgumentTypeError(
                f"must be {' and '.join(x for x in (low, high) if x)}, got {value:g}"
            )
        return value

    parse.__name__ = "number"
    return parse


def add_command(sub, name: str, help: str, example: str) -> argparse.ArgumentParser:
    """Register a subcommand whose ``--help`` ends with an example (and every command's
    ``--allow-mesh-dir``, ``--package-dir`` and ``--no-meshes``)."""
    p = sub.add_parser(
        name,
        help=help,
        description=help,
        epilog=f"example:\n  {example}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--allow-mesh-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="also read meshes from DIR (default: only the URDF's folder and its packages'; "
        "repeatable)",
    )
    p.add_argument(
        "--package-dir",
        action="append",
        default=None,
        metavar="DIR",
        help="a folder that holds the URDF's package:// packages (repeatable; also "
        "HOCTL_PACKAGE_PATH and ROS_PACKAGE_PATH)",
    )
    p.add_argument(
        "--no-meshes",
        action="store_true",
        help="read no mesh file (the dynamics do not need them; playback draws stand-ins)",
    )
    return p


def add_import_option(p: argparse.ArgumentParser) -> None:
    """``--import MODULE_OR_FILE.py`` (repeatable): controllers of one's own, registered before
    the command runs."""
    p.add_argument(
        "--import",
        dest="imports",
        action="append",
        default=[],
        metavar="MODULE_OR_FILE",
        help="import your own controllers from a .py file or a module (repeatable); "
        "docs/controllers.md",
    )
    p.add_argument(
        "--trust-imports",
        action="store_true",
        help="run the code a scenario file's import = [...] names (a scenario file is data: "
        "without this, hoctl refuses to run code it names; docs/security.md)",
    )


def print_json(obj: Any, stream=None) -> None:
    """Print one JSON object on ``stream`` (default stdout; non-finite floats as
    "inf"/"-inf"/null)."""
    from hoctl._io import jsonable

    stream = sys.stdout if stream is None else stream
    json.dump(jsonable(obj), stream, indent=2, allow_nan=False)
    stream.write("\n")
    stream.flush()


def _fmt(x: Any) -> str:
    if isinstance(x, float):
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return f"{x:.6g}"
    return str(x)


def metric_rows(summary: dict, keys: Sequence[str], joint_types) -> list[tuple]:
    """Rows ``(label, value per joint...)`` of a metrics table: the unit in the label when every
    joint has the same (``rmse [rad]``), else in each cell (``0.012 rad``, ``0.0031 m``)."""
    from hoctl.metrics import joint_units

    rows = []
    for k in keys:
        units = joint_units(k, joint_types)
        values = [float(x) for x in summary[k]]
        if len(set(units)) <= 1:
            rows.append((f"{k} [{units[0] if units else ''}]", *values))
        else:
            rows.append((k, *[f"{_fmt(v)} {u}" for v, u in zip(values, units, strict=True)]))
    return rows


def format_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A plain-text table with aligned columns."""
    cells = [[_fmt(c) for c in row] for row in rows]
    widths = [
        max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(headers)
    ]
    line = "  ".join(h.ljust(w) for h, w in zip(headers, widths, strict=True))
    out = [line, "  ".join("-" * w for w in widths)]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in cells]
    return "\n".join(out)
