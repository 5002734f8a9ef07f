"""Second hardening pass (issue 26): one test per defect of the review, each of which failed on
the code before its fix."""

from __future__ import annotations

import os
import socket

import pytest

import hoctl
from hoctl.cli import main


# ---------------------------------------------------------------- D1: writes onto special files
@pytest.fixture
def specials(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    sock_path = tmp_path / "sock"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    sock.bind(str(sock_path))
    yield {"fifo": fifo, "socket": sock_path}
    sock.close()


@pytest.mark.parametrize("kind", ["fifo", "socket"])
def test_a_special_file_is_never_replaced(specials, kind):
    from hoctl._io import write_bytes, write_text

    path = specials[kind]
    for write in (write_text, write_bytes):
        with pytest.raises(hoctl.HoctlError, match="which hoctl does not replace"):
            write(path, "x" if write is write_text else b"x")
        assert not path.is_file() and path.exists()  # still the FIFO or socket
    assert not [p for p in path.parent.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.parametrize("kind", ["fifo", "socket"])
def test_cli_outputs_onto_special_files_are_one_line(specials, kind, tmp_path, capsys):
    path = specials[kind]
    assert main(["simulate", "--T", "0.1", "--out", str(tmp_path / "r")]) == 0
    result = tmp_path / "r" / "hosmc-nna.npz"
    capsys.readouterr()
    assert main(["play", str(result), "--html", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "does not replace" in err, err
    assert path.exists() and not path.is_file()


def test_a_character_device_is_refused(tmp_path, monkeypatch):
    """As /dev/full is (the review turned it into a regular file, run as root); faked here so a
    regression cannot break a device of the machine running the tests."""
    import stat

    from hoctl import _io

    target = tmp_path / "device"
    real_stat = os.stat

    class Device:
        st_mode = stat.S_IFCHR | 0o666

    monkeypatch.setattr(_io.os, "stat", lambda p, *a, **k: Device() if str(p) == str(target)
                        else real_stat(p, *a, **k))  # fmt: skip
    with pytest.raises(hoctl.HoctlError, match="it is a character device"):
        _io.write_text(target, "x")
    assert not os.path.lexists(target)  # nothing written (lstat: not the faked stat)


# ---------------------------------------------------------------- D2: one writer per output folder
def test_two_commands_cannot_write_one_output_folder(tmp_path, capsys):
    import subprocess
    import sys
    import time

    from hoctl._io import LOCK_NAME, output_lock

    out = tmp_path / "o"
    out.mkdir()
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time; from hoctl._io import output_lock\n"
         f"with output_lock({str(out)!r}, 'test'):\n    print('held', flush=True)\n"
         "    time.sleep(30)\n"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "held"
        for argv in (
            ["tune", "--particles", "2", "--iters", "1", "--horizon", "0.5", "--out", str(out),
             "--backend", "serial", "--no-progress"],
            ["compare", "--T", "0.1", "--controllers", "pd", "--out", str(out), "--no-playback"],
            ["robustness", "--samples", "2", "--T", "0.1", "--controllers", "pd", "--out", str(out)],
        ):  # fmt: skip
            t0 = time.perf_counter()
            assert main(argv) == 2, argv
            err = capsys.readouterr().err.strip()
            assert f"pid {holder.pid}" in err and "another output folder" in err, err
            assert time.perf_counter() - t0 < 20  # refused at once, not after the run
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]  # nothing of theirs written
    finally:
        holder.kill()
        holder.wait()
    with output_lock(out, "test"):  # free again once the holder is gone
        pass
    assert not list(out.iterdir())  # and the lock file does not stay
