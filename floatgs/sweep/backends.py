"""Where a sweep's flights run: a local process pool (the default) or a Ray cluster.

A backend takes flights (picklable `Flight`s) and hands each finished flight's row to a callback in
the calling thread, in the order they finish; every backend runs the same `run_flight`.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any, Protocol

from floatgs.sweep.targets import run_flight

Row = dict[str, Any]
# Ray's single-machine mode: its node address stays 127.0.0.1, so every Ray server (GCS, raylet,
# workers, agents) listens on loopback only (else Ray swaps 127.0.0.1 for the host's address and its
# gRPC servers listen on every interface). Read when Ray is imported, and by the processes it starts.
RAY_LOOPBACK_ENV = {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@dataclass(frozen=True)
class BackendOptions:
    workers: int | None = None  # None: one per core
    address: str | None = None  # Ray: "auto" starts a local cluster, else the address of a running one

    @property
    def worker_count(self) -> int:
        return self.workers if self.workers is not None else (os.cpu_count() or 1)


class Backend(Protocol):
    def run(self, flights: Sequence[Any], on_done: Callable[[Row], None]) -> None:
        """Run every flight; call `on_done(row)` as each one ends. Returns when all have."""

    def close(self) -> None: ...


def _failed_row(flight: Any, exc: BaseException) -> Row:
    return {"flight": flight.index, **flight.labels, **flight.params, "status": "failed",
            "reason": f"worker lost: {type(exc).__name__}: {exc}", "wall_s": 0.0}


def _worker_init() -> None:
    """numpy in a worker: one thread each (the workers fill the cores); its stdout (PyBullet's
    banner) to /dev/null, so the caller's stdout stays its own."""
    os.environ.update(ONE_THREAD)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)


class PoolBackend:
    """A local pool of worker processes (spawned: no state shared with the caller)."""

    def __init__(self, options: BackendOptions) -> None:
        self.workers = options.worker_count
        self.pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"),
                                        initializer=_worker_init)

    def run(self, flights: Sequence[Any], on_done: Callable[[Row], None]) -> None:
        pending = {self.pool.submit(run_flight, f): f for f in flights}
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    flight = pending.pop(fut)
                    exc = fut.exception()
                    on_done(_failed_row(flight, exc) if exc is not None else fut.result())
        finally:
            for fut in pending:
                fut.cancel()

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


def start_local_ray(workers: int, env_vars: dict[str, str] | None = None) -> None:
    """A Ray cluster of `workers` CPUs on this machine, loopback only, no dashboard."""
    os.environ.update(RAY_LOOPBACK_ENV)
    import ray

    env = {**ONE_THREAD, "PYTHONPATH": os.environ.get("PYTHONPATH", ""), **(env_vars or {})}
    ray.init(num_cpus=workers, include_dashboard=False, _node_ip_address="127.0.0.1", log_to_driver=False,
             runtime_env={"env_vars": env})


class RayBackend:
    """Ray tasks, one CPU each: a local cluster (`auto`, loopback only) or a running one (an address)."""

    def __init__(self, options: BackendOptions) -> None:
        local = options.address in (None, "auto")
        if local:
            os.environ.update(RAY_LOOPBACK_ENV)  # before Ray is imported
        try:
            import ray
        except ImportError as exc:
            raise ValueError("--ray: Ray is not installed (pip install -e \".[sweep]\")") from exc

        self.ray = ray
        self.workers = options.worker_count
        self.started = False
        if not ray.is_initialized():
            if local:
                start_local_ray(self.workers)
            else:
                env = {"env_vars": {**ONE_THREAD, "PYTHONPATH": os.environ.get("PYTHONPATH", "")}}
                ray.init(address=options.address, runtime_env=env, log_to_driver=False)
            self.started = True
        self.task = ray.remote(num_cpus=1, max_retries=0)(run_flight)

    def run(self, flights: Sequence[Any], on_done: Callable[[Row], None]) -> None:
        ray = self.ray
        pending = {self.task.remote(f): f for f in flights}
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    flight = pending.pop(ref)
                    try:
                        row = ray.get(ref)
                    except Exception as exc:  # the worker died (a crash in native code)
                        row = _failed_row(flight, exc)
                    on_done(row)
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)

    def close(self) -> None:
        if self.started:
            self.ray.shutdown()


BACKENDS: dict[str, Callable[[BackendOptions], Backend]] = {"pool": PoolBackend, "ray": RayBackend}


def make_backend(name: str, options: BackendOptions) -> Backend:
    if name not in BACKENDS:
        raise ValueError(f"backend: expected one of {', '.join(BACKENDS)}, got {name!r}")
    if options.workers is not None and options.workers < 1:
        raise ValueError(f"--workers: must be at least 1, got {options.workers}")
    return BACKENDS[name](options)
