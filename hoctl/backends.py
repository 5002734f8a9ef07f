"""Where independent jobs run — this process, a local pool of spawned processes, or Ray — as
one backend system for every part of hoctl that spreads work: the tuner's evaluation of a swarm
(:mod:`hoctl.tuning.backends`) and robustness studies (:mod:`hoctl.robustness`).

An :class:`Executor` maps a module-level function over items, ``fn(shared, item)``, in order;
``shared`` (a scenario, a tuning problem) is sent to each worker once, not with every item. Every
job is a pure function of its inputs, so every executor gives the same results, bit for bit.

- :class:`SerialExecutor`: this process.
- :class:`ProcessExecutor`: spawned processes (not forked: Pinocchio's OpenMP threads must not
  be forked), kept while ``shared`` stays the same; a pool that breaks (a worker killed, out of
  memory) is started again and the call repeated once, then :class:`~hoctl.errors.BackendError`.
  A script that uses it must keep its code under ``if __name__ == "__main__":``.
- :class:`RayExecutor`: Ray tasks, on a local instance that listens on the loopback interface
  only, or on a cluster given by its address (``pip install hoctl[ray]``).
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

from hoctl.errors import BackendError, HoctlError, InvalidParameterError

__all__ = [
    "EXECUTORS",
    "RAY_CONNECT_TIMEOUT_S",
    "Executor",
    "ProcessExecutor",
    "RayExecutor",
    "SerialExecutor",
    "make_executor",
]


class Executor(ABC):
    """Runs ``fn(shared, item)`` for every item, in order."""

    name: ClassVar[str] = "executor"

    @abstractmethod
    def map(
        self,
        fn: Callable[[Any, Any], Any],
        items: Sequence,
        shared: Any = None,
        *,
        key: Any = None,
        progress: Callable[[str], None] | None = None,
    ) -> list:
        """``[fn(shared, item) for item in items]``.

        Args:
            fn: A module-level function (workers import it by name).
            items: The jobs' own inputs.
            shared: What every job also gets, sent to each worker once.
            key: What identifies ``shared`` between calls (default ``id(shared)``): a worker
                pool is kept while it stays the same.
            progress: Optional ``progress(message)`` after each job (this process only).
        """

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release the workers (nothing for this process)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class SerialExecutor(Executor):
    """One job after another, in this process."""

    name = "serial"

    def map(self, fn, items, shared=None, *, key=None, progress=None):
        out = []
        for k, item in enumerate(items):
            out.append(fn(shared, item))
            if progress is not None:
                progress(f"{k + 1}/{len(items)} jobs")
        return out


# ---------------------------------------------------------------- process pool
_SHARED: Any = None


def _worker_init(shared) -> None:
    import signal

    global _SHARED
    # Ctrl-C reaches the whole process group: the parent stops the work (and saves what it
    # saves); a worker must not die of it first and break the pool
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # idle OpenMP threads must not spin on a core another worker needs
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    _SHARED = shared


def _worker_call(fn, item):
    return fn(_SHARED, item)


def _whole_number(value, what: str, low: int, high: int) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise InvalidParameterError(f"{what} must be a whole number from {low} to {high}, got "
                                    f"{value!r}.")  # fmt: skip
    return value


class ProcessExecutor(Executor):
    """A local pool of spawned processes.

    Args:
        workers: Processes, 1 to 1024 (default, ``None``: one per CPU).
        hint: What the error of a pool that broke twice suggests (e.g. another backend).
    """

    name = "process"

    def __init__(self, workers: int | None = None, *, hint: str = "try fewer workers") -> None:
        workers = _whole_number(workers, "workers", 1, 1024)
        self.workers = (os.cpu_count() or 1) if workers is None else workers
        self.hint = hint
        self.pool = None
        self._key: Any = None

    def _get_pool(self, shared, key):
        if self.pool is None or self._key != key:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            self.close()
            self.pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=mp.get_context("spawn"),
                initializer=_worker_init,
                initargs=(shared,),
            )
            self._key = key
        return self.pool

    def map(self, fn, items, shared=None, *, key=None, progress=None):
        from concurrent.futures.process import BrokenProcessPool

        key = id(shared) if key is None else key
        for attempt in (1, 2):
            pool = self._get_pool(shared, key)
            try:
                out = []
                for k, value in enumerate(pool.map(_worker_call, [fn] * len(items), items)):
                    out.append(value)
                    if progress is not None:  # in order: a line as each job's result arrives
                        progress(f"{k + 1}/{len(items)} jobs")
                return out
            except (BrokenProcessPool, ValueError, OSError) as exc:
                # A worker killed while the pool is still spawning the others: the pool's
                # manager thread closes the queues whose descriptors the next spawn is about to
                # pass on, and that spawn fails with ValueError("bad value(s) in fds_to_keep")
                # or EBADF instead of BrokenProcessPool. Only a pool marked broken is retried.
                if not isinstance(exc, BrokenProcessPool) and not getattr(pool, "_broken", False):
                    raise
                _discard(pool)
                self.pool = None
                if attempt == 2:
                    raise BackendError(
                        "the process pool broke twice (a worker was killed: out of memory, or "
                        "by a signal; or, from a script, the script's code is not under "
                        '`if __name__ == "__main__":`, which spawned workers need): '
                        f"{exc}; {self.hint}."
                    ) from exc
        raise AssertionError("unreachable")  # pragma: no cover

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)
            self.pool = None


def _discard(pool) -> None:
    """Shut a broken pool down and end its surviving workers: a worker still waiting for work
    would otherwise keep the pool's manager thread — and the interpreter's exit, which joins
    it — waiting forever."""
    workers = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in workers:
        if proc.is_alive():
            proc.terminate()
    for proc in workers:
        proc.join(timeout=5.0)
        if proc.is_alive():
            proc.kill()
            proc.join(timeout=5.0)


# ---------------------------------------------------------------- ray
#: Seconds to wait for a given Ray address to answer before giving up.
RAY_CONNECT_TIMEOUT_S = 10.0

#: Ray's own switch (documented for laptops) that makes a local instance use the loopback
#: address as its node IP; every server it starts then listens on 127.0.0.1 only.
_RAY_LOCAL_ONLY = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def _check_reachable(address: str, timeout: float) -> None:
    """Refuse quickly a ``host:port`` (or ``ray://host:port``) nobody answers on."""
    import socket

    target = address.removeprefix("ray://").rsplit("/", 1)[0]
    host, sep, port = target.rpartition(":")
    usage = (
        f"Ray address {address!r} is not host:port (or ray://host:port, or 'auto'); give the "
        "head node's address, e.g. 10.0.0.5:6379."
    )
    if not sep or not port.isascii() or not port.isdigit() or not host:
        raise HoctlError(usage)
    if not 1 <= int(port) <= 65535:
        raise HoctlError(f"Ray address {address!r}: the port must be 1–65535, got {port}.")
    host = host.strip("[]")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout) as sock:
            grpc = _answers_http2(sock, timeout)
    except (UnicodeError, ValueError):  # a host name IDNA cannot encode (a..b, a long label)
        raise HoctlError(usage) from None
    except OSError as exc:
        raise HoctlError(
            f"no Ray cluster answers at {address!r} within {timeout:g} s ({exc.strerror or exc}); "
            "check the address (ray status on the head node prints it), or omit --ray-address "
            "to start a local instance."
        ) from exc
    if not grpc:
        raise HoctlError(
            f"something answers at {address!r}, but not a Ray cluster (it does not speak gRPC); "
            "check the address (ray status on the head node prints it), or omit --ray-address "
            "to start a local instance."
        )


#: HTTP/2's connection preface: a gRPC server (Ray's GCS and client server) answers it with its
#: own SETTINGS frame.
_H2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + b"\x00\x00\x00\x04\x00\x00\x00\x00\x00"


def _answers_http2(sock, timeout: float) -> bool:
    """Whether the server on ``sock`` answers HTTP/2's preface with a SETTINGS frame (what any
    gRPC server does at once), within ``timeout`` [s]."""
    import time

    deadline = time.monotonic() + timeout
    try:
        sock.sendall(_H2_PREFACE)
        head = b""
        while len(head) < 9 and time.monotonic() < deadline:
            sock.settimeout(max(0.05, deadline - time.monotonic()))
            chunk = sock.recv(9 - len(head))
            if not chunk:
                break
            head += chunk
    except OSError:
        return False
    return len(head) == 9 and head[3] == 0x04  # frame type SETTINGS


class RayExecutor(Executor):
    """Ray tasks.

    Without an address, a local Ray instance is started that listens on the loopback interface
    only (node IP 127.0.0.1, no dashboard): nothing on the network can reach it. With an
    address, the cluster is joined as given (its security is the cluster's); an address that
    does not answer within :data:`RAY_CONNECT_TIMEOUT_S` is an error.

    Args:
        address: Ray cluster to join (``"auto"``, ``"host:port"``, ``"ray://host:10001"``);
            default: the ``RAY_ADDRESS`` environment variable if set, else a new local instance.
        connect_timeout: Seconds to wait for ``address`` to answer.
    """

    name = "ray"

    def __init__(self, address: str | None = None,
                 connect_timeout: float = RAY_CONNECT_TIMEOUT_S) -> None:  # fmt: skip
        self.address = address or os.environ.get("RAY_ADDRESS") or None
        if self.address is None:
            # must be set before Ray reads its constants, and is inherited by its processes
            os.environ[_RAY_LOCAL_ONLY] = "0"
        try:
            import ray
        except ImportError as exc:
            raise HoctlError(
                "the 'ray' backend needs Ray: pip install hoctl[ray] "
                "(or pip install 'ray[default]')."
            ) from exc
        self.ray = ray
        self.connect_timeout = float(connect_timeout)
        self._started = False
        self._remotes: dict[Any, Any] = {}
        self._shared_ref = None
        self._key: Any = None

    def connect(self) -> None:
        """Start the local instance or join ``address`` now (otherwise: at the first
        :meth:`map`). Nothing happens if Ray is already initialised in this process.

        Raises:
            HoctlError: Ray cannot start, or ``address`` does not answer.
        """
        ray = self.ray
        if ray.is_initialized():
            return
        if self.address is None:
            from ray._private import ray_constants

            # Ray read its constants when first imported (maybe before this executor existed)
            ray_constants.ENABLE_RAY_CLUSTER = False
        elif self.address != "auto":
            _check_reachable(self.address, self.connect_timeout)
        options = {}
        if self.address is None:  # a local instance's session files: ours, removed on close
            import tempfile

            # Ray's socket paths must stay under 107 bytes: a short base (/tmp, as Ray's own
            # default /tmp/ray), not a long TMPDIR
            base = "/tmp" if os.path.isdir("/tmp") and os.access("/tmp", os.W_OK) else None
            self._session_dir = tempfile.mkdtemp(prefix="hoctl-ray-", dir=base)
            options["_temp_dir"] = self._session_dir
        try:
            ray.init(
                address=self.address,
                ignore_reinit_error=True,
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
                **options,
            )
        except Exception as exc:  # ray raises ConnectionError, RuntimeError, ...
            self._remove_session()
            raise HoctlError(f"cannot start or join Ray (address={self.address!r}): {exc}") from exc
        self._started = True

    def _remove_session(self) -> None:
        folder, self._session_dir = getattr(self, "_session_dir", None), None
        if folder:
            import shutil

            shutil.rmtree(folder, ignore_errors=True)

    def cpus(self) -> int:
        """The cluster's CPUs (at least 1)."""
        self.connect()
        return max(1, int(self.ray.cluster_resources().get("CPU", 1)))

    def map(self, fn, items, shared=None, *, key=None, progress=None):
        ray = self.ray
        self.connect()
        key = id(shared) if key is None else key
        try:
            remote = self._remotes.get(fn)
            if remote is None:
                remote = self._remotes[fn] = ray.remote(fn)
            if self._shared_ref is None or self._key != key:
                self._shared_ref, self._key = ray.put(shared), key
            # a top-level ObjectRef argument arrives resolved
            refs = [remote.remote(self._shared_ref, item) for item in items]
            if progress is None:
                return ray.get(refs)
            out = []
            for k, ref in enumerate(refs):  # in order: a line as each job's result arrives
                out.append(ray.get(ref))
                progress(f"{k + 1}/{len(items)} jobs")
            return out
        except ray.exceptions.RayError as exc:
            raise BackendError(
                f"the Ray cluster failed during the work ({type(exc).__name__}: "
                f"{str(exc).splitlines()[0] if str(exc) else ''})."
            ) from exc

    def close(self) -> None:
        """Shut down the Ray instance this executor started (a joined cluster keeps running)."""
        if self._started:
            self.ray.shutdown()
            self._started = False
            self._remove_session()
        self._remotes, self._shared_ref, self._key = {}, None, None


#: Executor classes by name.
EXECUTORS: dict[str, type[Executor]] = {
    "serial": SerialExecutor,
    "process": ProcessExecutor,
    "ray": RayExecutor,
}


def make_executor(name: str, **options) -> Executor:
    """The executor ``name`` (``serial``, ``process``, ``ray``) with its options.

    Raises:
        InvalidParameterError: An unknown name.
    """
    cls = EXECUTORS.get(name)
    if cls is None:
        raise InvalidParameterError(
            f"unknown backend {name!r}; choose one of {', '.join(EXECUTORS)}."
        )
    return cls(**options)
