"""The ``hoctl`` command line: ``hoctl SUBCOMMAND [options]``.

Each subcommand lives in its own module with ``register(subparsers)`` and ``run(args) -> int``;
heavy dependencies are imported inside ``run`` so ``hoctl --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from hoctl.errors import BackendError, HoctlError

__all__ = ["COMMANDS", "build_parser", "main"]

#: Subcommand modules, in the order ``hoctl --help`` lists them.
COMMANDS: tuple[str, ...] = (
    "hoctl.cli.robots",
    "hoctl.cli.simulate",
    "hoctl.cli.design",
    "hoctl.cli.tune",
    "hoctl.cli.compare",
    "hoctl.cli.crosscheck",
    "hoctl.cli.robustness",
    "hoctl.cli.reproduce",
    "hoctl.cli.bench_pso",
    "hoctl.cli.bench_tuners",
    "hoctl.cli.play",
)

EXIT_OK, EXIT_ERROR, EXIT_USAGE = 0, 1, 2
#: A reader that closed the pipe (128 + SIGPIPE, as a shell reports it).
EXIT_BROKEN_PIPE = 141


def _quiet_stdout() -> None:
    """Point stdout at /dev/null: Python's final flush of a broken pipe would print a
    traceback at exit."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # a stdout without a file descriptor
        pass


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    from hoctl import __version__
    from hoctl.cli._common import OnePassParser

    parser = OnePassParser(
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
    """Run the command line; return the exit code (0 ok, 1 failure, 2 bad input, 128 + the
    signal's number when interrupted: 130 for SIGINT, 143 for SIGTERM)."""
    import signal
    import threading

    from hoctl import _signals

    saved = None
    if threading.current_thread() is threading.main_thread():
        saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
        _signals.install()  # before any heavy import: Ctrl-C and SIGTERM work from here on
    try:
        return _main(argv)
    finally:
        for signum, handler in (saved or {}).items():
            # the command's work is done: a signal arriving while the process exits is
            # ignored rather than turned into a traceback at interpreter shutdown
            signal.signal(signum, signal.SIG_IGN if argv is None else handler)


def _main(argv: Sequence[str] | None) -> int:
    import os
    import warnings

    from hoctl._signals import Interrupted, raise_pending

    saved_env = {
        k: os.environ.get(k)
        for k in ("HOCTL_ALLOW_MESH_DIRS", "HOCTL_PACKAGE_PATH", "HOCTL_NO_MESHES")
    }
    words = list(sys.argv[1:] if argv is None else argv)
    command = next((w for w in words if not w.startswith("-")), "")
    ok = False
    io = sys.modules.get("hoctl._io")
    if io is not None:  # what an earlier command (same process) created is not this one's
        io.forget_created()
    default_format = warnings.formatwarning

    def one_line(message, category, *args, **kwargs):  # hoctl's warnings: one line, no source
        if category.__module__.startswith("hoctl"):
            return f"hoctl {command}: warning: {message}\n".replace("  ", " ")
        return default_format(message, category, *args, **kwargs)

    warnings.formatwarning = one_line
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help, --version (0) or a usage error (2, one line)
            ok = exc.code == 0
            return int(exc.code or 0)
        command = args.command
        if args.command is None:
            parser.print_help()
            return EXIT_USAGE
        _allow_mesh_dirs(getattr(args, "allow_mesh_dir", None))
        _mesh_options(getattr(args, "package_dir", None), getattr(args, "no_meshes", False))
        if getattr(args, "imports", None):
            from hoctl.controllers.plugins import import_controllers

            for spec in args.imports:
                import_controllers(spec)
        code = int(args.run(args) or EXIT_OK)
        raise_pending()  # a signal held until the end still counts as an interrupt
        ok = True  # a command that returns wrote all it meant to: a diverged run's result stays
        return code
    except BackendError as exc:  # the machinery failed, not the input
        print(f"hoctl {command}: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except HoctlError as exc:
        print(f"hoctl {command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as exc:
        print(f"hoctl {command}: interrupted".replace("  ", " "), file=sys.stderr)
        return exc.exit_code if isinstance(exc, Interrupted) else 130
    except BrokenPipeError:  # `hoctl robots | head -1`: the reader has gone, quietly
        _quiet_stdout()
        ok = True  # what was written stays: the output was read as far as it was wanted
        return EXIT_BROKEN_PIPE
    finally:
        warnings.formatwarning = default_format
        for key, value in saved_env.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        io = sys.modules.get("hoctl._io")  # imported by any command that writes
        if not ok and io is not None:  # a failed command leaves no partial output behind
            io.remove_created()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())


def _allow_mesh_dirs(dirs) -> None:
    """``--allow-mesh-dir``: the folders go to the environment every robot loader reads (worker
    processes included)."""
    from hoctl.robot.meshes import MESH_DIRS_ENV

    _prepend_folders(MESH_DIRS_ENV, dirs, "--allow-mesh-dir", absolute=False)


def _mesh_options(package_dirs, no_meshes: bool) -> None:
    """``--package-dir`` and ``--no-meshes``: to the environment every robot loader reads (worker
    processes included)."""
    import os

    from hoctl.robot.meshes import NO_MESHES_ENV, PACKAGE_PATH_ENV

    if no_meshes:
        os.environ[NO_MESHES_ENV] = "1"
    _prepend_folders(PACKAGE_PATH_ENV, package_dirs, "--package-dir", absolute=True)


def _prepend_folders(var: str, dirs, flag: str, *, absolute: bool) -> None:
    """The folders of a repeatable ``flag``, each checked to be one, put before those of the
    environment variable ``var``."""
    import os

    if not dirs:
        return
    for d in dirs:
        if not os.path.isdir(d):
            raise HoctlError(f"{flag} '{d}' is not a folder.")
    dirs = [os.path.abspath(d) for d in dirs] if absolute else list(dirs)
    old = os.environ.get(var)
    os.environ[var] = os.pathsep.join([*dirs, *([old] if old else [])])
