"""File output shared by every layer: atomic writes, output folders, JSON of NumPy values.

Everything hoctl writes goes through :func:`atomic_write` (a temporary file beside the target,
then a rename), so an interrupted or failed write never leaves a half-written file.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from hoctl.errors import HoctlError

__all__ = [
    "atomic_write",
    "check_writable",
    "forget_created",
    "jsonable",
    "keep_on_failure",
    "make_folder",
    "output_folder",
    "output_lock",
    "read_json",
    "read_text",
    "reason",
    "remove_created",
    "remove_created_folders",
    "unpacked_size",
    "write_bytes",
    "write_text",
]


#: Folders this process created, in creation order (see :func:`remove_created_folders`).
_CREATED: list[Path] = []


def make_folder(folder: str | os.PathLike) -> Path:
    """``mkdir -p`` that remembers which folders it created (so a failed command can remove
    them again if they stayed empty).

    Raises:
        OSError: As :meth:`pathlib.Path.mkdir`.
    """
    folder = Path(folder)
    missing = []
    probe = folder.absolute()
    while not probe.exists() and probe != probe.parent:
        missing.append(probe)
        probe = probe.parent
    folder.mkdir(parents=True, exist_ok=True)
    _CREATED.extend(reversed(missing))
    return folder


#: Files :func:`atomic_write` created (that did not exist before), in creation order.
_WRITTEN: list[Path] = []


def forget_created() -> None:
    """Start a new record of created files and folders (the command line does, per command)."""
    _CREATED.clear()
    _WRITTEN.clear()


def keep_on_failure(path: str | os.PathLike) -> None:
    """Exempt ``path`` from :func:`remove_created`: a file worth keeping when the command
    fails later (the tuner's checkpoint, which ``--resume`` continues)."""
    path = Path(path).absolute()
    _WRITTEN[:] = [p for p in _WRITTEN if p != path]
    for folder in path.parents:  # its folders stay too
        _CREATED[:] = [f for f in _CREATED if f != folder]


def remove_created() -> None:
    """Remove what this command created: its new files (but those kept with
    :func:`keep_on_failure`), then its folders that are left empty (deepest first).

    The command line calls this when a command stops on an error or an interrupt, so it leaves
    no partial set of derived files (a metrics file without its figures) and no empty folder.
    Results (``.npz``) and checkpoints are kept (:func:`keep_on_failure`), and a command that
    returns — a diverged run's exit 1 included — keeps everything it wrote.
    """
    while _WRITTEN:
        try:
            _WRITTEN.pop().unlink()
        except OSError:
            pass
    remove_created_folders()


def remove_created_folders() -> None:
    """Remove the folders :func:`make_folder` created that are still empty (deepest first)."""
    while _CREATED:
        folder = _CREATED.pop()
        try:
            folder.rmdir()  # only succeeds if empty
        except OSError:
            pass


def output_folder(path: str | os.PathLike) -> Path:
    """Create ``path`` (and parents) if needed and check it is writable.

    Raises:
        HoctlError: It cannot be created (a file in the way, no permission) or written.
    """
    folder = Path(path)
    try:
        if folder.exists() and not folder.is_dir():
            raise HoctlError(
                f"output folder '{folder}' is a file, not a folder; choose another name."
            )
        make_folder(folder)
    except OSError as exc:
        raise HoctlError(f"cannot create output folder '{folder}': {exc.strerror}.") from exc
    if not os.access(folder, os.W_OK):
        raise HoctlError(f"output folder '{folder}' is not writable; choose another one.")
    return folder


#: The lock file a command holds in its output folder while it writes there.
LOCK_NAME = ".hoctl-lock"


@contextlib.contextmanager
def output_lock(folder: str | os.PathLike, what: str):
    """Hold an exclusive lock on the output ``folder`` while the block runs: a second hoctl
    command writing into the same folder (two ``hoctl tune --out o`` started together) is refused
    at once instead of overwriting the first's files.

    Args:
        folder: The output folder (it exists: :func:`output_folder`).
        what: The command, for the message (``"hoctl tune"``).

    Raises:
        HoctlError: Another process holds the folder (its pid is named).
    """
    try:
        import fcntl
    except ImportError:  # no flock (Windows): no lock
        yield
        return
    path = Path(folder) / LOCK_NAME
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise HoctlError(f"cannot lock output folder '{folder}': {exc.strerror}.") from exc
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "another process"
            os.close(fd)
            raise HoctlError(
                f"output folder '{folder}' is in use by another hoctl command ({holder}); wait "
                f"for it to finish, or give {what} another output folder."
            ) from None
        try:  # the file locked is still the folder's lock file (not one removed meanwhile)
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except OSError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()}".encode(), 0)
        yield
    finally:
        try:
            os.unlink(path)  # removed while still locked: nothing is left in the folder
        except OSError:
            pass
        os.close(fd)


def atomic_write(path: str | os.PathLike, write: Callable[[str], Any]) -> Path:
    """Write a file atomically: ``write(tmp_path)`` fills a temporary file beside ``path``, which
    is then renamed over ``path`` (never a half-written file; the usual permissions).

    Raises:
        HoctlError: The folder cannot be created or written.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        check_writable(path)
        make_folder(folder)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise HoctlError(
            f"cannot write '{path}': {exc.strerror}; choose a writable folder."
        ) from exc
    os.close(fd)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 is for the temporary file only
        existed = path.exists()
        os.replace(tmp, path)
        if not existed:
            _WRITTEN.append(path.absolute())
    except OSError as exc:  # a full disk, a file-size limit, a vanished folder
        _unlink_quietly(tmp)
        raise HoctlError(
            f"cannot write '{path}': {exc.strerror or exc}; nothing was written (free some "
            "space or choose another folder)."
        ) from exc
    except BaseException:
        _unlink_quietly(tmp)
        raise
    return path


def _refuse_special(path: Path) -> None:
    """A device, FIFO or socket at ``path`` is not replaced by a regular file (the rename
    would turn ``/dev/full`` into a file): refused, one line."""
    import stat

    try:
        mode = os.stat(path).st_mode
    except OSError:
        return  # nothing there (or a dangling link): a new file
    if stat.S_ISREG(mode):
        return
    kind = (
        "a character device" if stat.S_ISCHR(mode)
        else "a block device" if stat.S_ISBLK(mode)
        else "a FIFO" if stat.S_ISFIFO(mode)
        else "a socket" if stat.S_ISSOCK(mode)
        else "not a regular file"
    )  # fmt: skip
    raise HoctlError(
        f"cannot write '{path}': it is {kind}, which hoctl does not replace; give the name of "
        "a regular file."
    )


def check_writable(path: str | os.PathLike) -> Path:
    """Refuse, before any work, a file name :func:`atomic_write` could not write: a folder, a
    device, FIFO or socket in its place (one line). Returns the path."""
    path = Path(path)
    if path.is_dir():
        raise HoctlError(f"cannot write '{path}': it is a folder; give a file name.")
    _refuse_special(path)
    return path


def _unlink_quietly(tmp: str) -> None:
    try:
        os.unlink(tmp)
    except OSError:
        pass


def write_text(path: str | os.PathLike, text: str) -> Path:
    """:func:`atomic_write` of a text file (UTF-8)."""
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """:func:`atomic_write` of a binary file."""
    return atomic_write(path, lambda tmp: Path(tmp).write_bytes(data))


def read_text(path: str | os.PathLike, what: str) -> str:
    """The text of the file ``path`` (UTF-8).

    Args:
        path: The file.
        what: What it is, for the messages (``"params file"``).

    Raises:
        HoctlError: It does not exist, or cannot be read or decoded.
    """
    path = Path(path)
    if path.is_dir():
        raise HoctlError(f"{what} '{path}' is a folder; give the file's path.")
    if not path.is_file():
        raise HoctlError(f"{what} '{path}' does not exist.")
    size = path.stat().st_size
    if size > MAX_TEXT_BYTES:
        raise HoctlError(
            f"{what} '{path}' is {size / 2**20:.1f} MiB, more than the "
            f"{MAX_TEXT_BYTES // 2**20} MiB hoctl reads; is this the right file?"
        )
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise HoctlError(
            f"{what} '{path}' is not UTF-8 text (byte {exc.start} cannot be decoded); is this "
            "the right file?"
        ) from exc
    except OSError as exc:
        raise HoctlError(f"cannot read {what} '{path}': {exc.strerror or exc}.") from exc


#: Largest text file (parameters, scenarios) hoctl reads [bytes].
MAX_TEXT_BYTES = 16 * 2**20


def unpacked_size(source: str | os.PathLike | bytes) -> int:
    """The total size [bytes] of a zip's members once unpacked (an ``.npz``: a file or its
    bytes), read from its directory without unpacking anything.

    Raises:
        zipfile.BadZipFile: Not a zip (empty, truncated).
    """
    import io
    import zipfile

    with zipfile.ZipFile(io.BytesIO(source) if isinstance(source, bytes) else source) as zf:
        return sum(info.file_size for info in zf.infolist())


def read_json(path: str | os.PathLike, what: str) -> Any:
    """The JSON content of the file ``path``.

    Raises:
        HoctlError: It does not exist, is not UTF-8 text, not JSON, nested too deeply or holds
            an integer too long to read.
    """
    import json

    text = read_text(path, what)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise HoctlError(f"{what} '{path}' is not valid JSON: {exc}.") from exc
    except RecursionError:
        raise HoctlError(f"{what} '{path}' nests JSON too deeply to be a {what}.") from None
    except ValueError as exc:  # an integer of thousands of digits
        raise HoctlError(f"{what} '{path}' holds a number hoctl cannot read ({exc}).") from exc


def jsonable(x: Any) -> Any:
    """Plain JSON data from NumPy values (non-finite floats as ``"inf"``/``"-inf"``/``None``)."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not np.isfinite(x):
        return None if np.isnan(x) else ("inf" if x > 0 else "-inf")
    return x


def reason(exc: BaseException) -> str:
    """A one-line account of why a file could not be read, in the user's terms: the first line
    of the exception's message, without NumPy's advice to load untrusted data with pickle."""
    text = str(exc).split("\n")[0].strip()
    if "pickle" in text.lower():
        return "it holds pickled Python objects, which hoctl never loads"
    text = text.rstrip(". ")
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
