"""Where a sweep's jobs run: in this process, in a spawn process pool, or as Ray tasks.

The runner (:mod:`pushbench.baselines.evaluation`) and the tuning commands hand an
:class:`Executor` a list of ``(function, argument)`` jobs (top-level functions, plain-data
arguments) and get each result back as it arrives. Jobs are seeded and independent, so what
they return does not depend on the backend, the worker count or the order they finish in.

* ``process`` (default): ``workers == 1`` runs the jobs here, one after the other; more
  start a ``spawn`` pool of that many processes on this machine (fork after MuJoCo/torch
  init is unsafe), kept for the executor's life.
* ``ray``: each job is a Ray task of one CPU. Without an address a local Ray of ``workers``
  CPUs is started (once per process, reused by later sweeps with the same size); with
  ``address`` (or ``RAY_ADDRESS``) an existing cluster is joined, and its CPUs decide how
  many jobs run at once. Every node needs the same pushbench installed. Ray is the optional
  ``distributed`` extra.

The first failure (or Ctrl-C) cancels what has not started and is re-raised; the results
handed over before it stay handed over (the runner has saved them).
"""

from __future__ import annotations

import logging
import os
import re
import signal
import socket
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from typing import Any

BACKENDS: tuple[str, ...] = ("process", "ray")
Job = tuple[Callable[[Any], Any], Any]
OnResult = Callable[[int, Any], None]
_ADDRESS = re.compile(r"^(?:ray://)?(?P<host>[A-Za-z0-9._-]+|\[[0-9A-Fa-f:]+\]):(?P<port>\d{1,5})$")
_CONNECT_TIMEOUT_S = 5.0


def _ignore_sigint() -> None:
    """Pool initializer: Ctrl-C is the parent's to handle (it reaches the whole process
    group); a worker that died of it would print a traceback per process."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class Executor:
    """Runs jobs and reports each result as it arrives (see the module docstring)."""

    backend = "serial"

    def run(self, jobs: Sequence[Job], on_result: OnResult) -> None:
        for i, (fn, arg) in enumerate(jobs):
            on_result(i, fn(arg))

    def map(self, fn: Callable[[Any], Any], args: Sequence[Any]) -> list[Any]:
        """``[fn(a) for a in args]``, in order, run on this executor."""
        out: list[Any] = [None] * len(args)

        def keep(i: int, value: Any) -> None:
            out[i] = value

        self.run([(fn, a) for a in args], keep)
        return out

    def close(self) -> None:
        """Release the workers (a no-op for the serial executor)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class ProcessExecutor(Executor):
    """A spawn process pool on this machine, created at the first batch of jobs."""

    backend = "process"

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None

    def run(self, jobs: Sequence[Job], on_result: OnResult) -> None:
        if not jobs:
            return
        if self.workers == 1:
            super().run(jobs, on_result)
            return
        if self._pool is None:
            import multiprocessing

            self._pool = ProcessPoolExecutor(
                max_workers=min(self.workers, len(jobs)),
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_ignore_sigint,
            )
        futures: dict[Future, int] = {
            self._pool.submit(fn, arg): i for i, (fn, arg) in enumerate(jobs)
        }
        try:
            for fut in as_completed(futures):
                on_result(futures[fut], fut.result())
        except BaseException:
            # What has not started is dropped; the running jobs finish, their results unread.
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
            raise

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


def check_address(address: str | None) -> str | None:
    """``address`` as Ray takes it (``auto``, ``HOST:PORT`` or ``ray://HOST:PORT``), or None
    for a local Ray; anything else is a ValueError naming it."""
    if address is None:
        return None
    if not isinstance(address, str):
        raise TypeError(f"address must be a str or None, got {type(address).__name__}")
    if address == "auto" or (
        (m := _ADDRESS.match(address)) is not None and 1 <= int(m["port"]) <= 65535
    ):
        return address
    raise ValueError(
        f"--address must be 'auto', HOST:PORT or ray://HOST:PORT (port 1-65535), got {address!r}"
    )


def import_ray() -> Any:
    """The ``ray`` module, or a ValueError saying how to install the ``distributed`` extra."""
    try:
        import ray
    except ModuleNotFoundError as exc:
        if exc.name != "ray":
            raise
        from pushbench.baselines.extras import install_hint

        raise ValueError(
            f"--backend ray needs Ray, which is not installed: {install_hint('distributed')}"
        ) from None
    return ray


def _reachable(address: str) -> None:
    """Fail in seconds, not after Ray's minutes of retries, when nothing listens there."""
    m = _ADDRESS.match(address)
    assert m is not None
    host, port = m["host"].strip("[]"), int(m["port"])
    try:
        socket.create_connection((host, port), timeout=_CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ValueError(
            f"--address {address!r}: no Ray cluster reachable there ({reason})"
        ) from None


_STARTED: dict[str, Any] = {}
"""The Ray this module started or joined in this process: {"address": …, "workers": …}."""


def _call(fn: Callable[[Any], Any], arg: Any) -> Any:
    return fn(arg)


class RayExecutor(Executor):
    """Jobs as Ray tasks of one CPU each, on a local Ray or a cluster (module docstring)."""

    backend = "ray"

    def __init__(self, workers: int, address: str | None = None) -> None:
        self.ray = import_ray()
        self.workers = workers
        self.address = check_address(address or os.environ.get("RAY_ADDRESS") or None)
        self._remote: Any = None

    def _connect(self) -> None:
        ray = self.ray
        wanted = {"address": self.address, "workers": None if self.address else self.workers}
        if ray.is_initialized() and _STARTED and _STARTED != wanted:
            ray.shutdown()  # ours, of another size or place
            _STARTED.clear()
        if not ray.is_initialized():
            quiet = {"logging_level": logging.WARNING, "log_to_driver": False}
            if self.address is None:
                ray.init(address="local", num_cpus=self.workers, include_dashboard=False, **quiet)
            else:
                if self.address != "auto":
                    _reachable(self.address)
                try:
                    ray.init(address=self.address, **quiet)
                except (ConnectionError, RuntimeError) as exc:
                    first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                    raise ValueError(
                        f"--address {self.address!r}: cannot join a Ray cluster there ({first})"
                    ) from None
            _STARTED.update(wanted)
        if self._remote is None:
            self._remote = ray.remote(num_cpus=1)(_call)

    def run(self, jobs: Sequence[Job], on_result: OnResult) -> None:
        if not jobs:
            return
        self._connect()
        ray = self.ray
        refs = {self._remote.remote(fn, arg): i for i, (fn, arg) in enumerate(jobs)}
        pending = list(refs)
        try:
            while pending:
                # A timeout keeps Ctrl-C responsive while every task is still running.
                done, pending = ray.wait(pending, num_returns=1, timeout=1.0)
                for ref in done:
                    on_result(refs[ref], ray.get(ref))
        except BaseException:
            for ref in pending:
                ray.cancel(ref)
            raise


def shutdown_ray() -> None:
    """Stop the Ray this module started or joined (tests; a process exits without it)."""
    if _STARTED:
        import ray

        ray.shutdown()
        _STARTED.clear()


def check_backend(backend: str, workers: int, address: str | None = None) -> None:
    """Validate the arguments of :func:`make_executor` without starting anything."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers must be an int >= 1, got {workers!r}")
    if backend == "process" and address is not None:
        raise ValueError(f"--address {address!r} is for --backend ray, not {backend!r}")
    if backend == "ray":
        import_ray()
        check_address(address)


def make_executor(
    backend: str = "process", workers: int = 1, address: str | None = None
) -> Executor:
    """An executor of ``backend`` with ``workers`` (local Ray: its CPUs); a ValueError for a
    bad backend, address or a Ray that is not installed. Nothing starts until jobs arrive."""
    check_backend(backend, workers, address)
    if backend == "ray":
        return RayExecutor(workers, address)
    return ProcessExecutor(workers)


__all__ = [
    "BACKENDS",
    "Executor",
    "ProcessExecutor",
    "RayExecutor",
    "check_address",
    "check_backend",
    "import_ray",
    "make_executor",
    "shutdown_ray",
]
