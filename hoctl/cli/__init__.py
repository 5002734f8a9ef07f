"""The ``hoctl`` command line: ``hoctl SUBCOMMAND [options]``.

Each subcommand lives in its own module with ``register(subparsers)`` and ``run(args) -> int``;
heavy dependencies are imported inside ``run`` so ``hoctl --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from hoctl.errors import HoctlError

__all__ = ["COMMANDS", "build_parser", "main"]

#: Subcommand modules, in the order ``hoctl --help`` lists them.
COMMANDS: tuple[str, ...] = (
    "hoctl.cli.robots",
    "hoctl.cli.simulate",
    "hoctl.cli.design",
    "hoctl.cli.tune",
    "hoctl.cli.compare",
    "hoctl.cli.reproduce",
    "hoctl.cli.bench_pso",
    "hoctl.cli.play",
)

EXIT_OK, EXIT_ERROR, EXIT_USAGE = 0, 1, 2


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    from hoctl import __version__

    parser = argparse.ArgumentParser(
        prog="hoctl",
        description="Model-driven control of robot arms (sliding-mode, high-order sliding-mode "
        "and neural controllers on any URDF arm).",
        epilog="Run `hoctl COMMAND --help` for a command's options and an example.",
    )
    parser.add_argument("--version", action="version", version=f"hoctl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 1 failure, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    try:
        return int(args.run(args) or EXIT_OK)
    except HoctlError as exc:
        print(f"hoctl {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"hoctl {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
