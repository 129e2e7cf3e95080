"""An object built and kept in a child process, its methods called over a socket, in order.

Why: PyBullet holds the GIL for the whole of `stepSimulation`, so a second PyBullet world stepped by
the simulation's thread (the curtain's cloth) takes the one core the ground station's other threads
(rendering, the websocket server) share with it. In a process of its own it steps on the other core.

The child is a fresh interpreter (`python -m floatgs.sim.process_host FD`, not a fork of a process
that runs threads, nor multiprocessing's `spawn`, which would run the caller's main script again),
given one end of a socket pair. It builds its object with `factory(*args)`, then answers `(method,
args)` requests until told to stop or until the socket closes: a parent that dies, even by kill -9,
takes its children with it. Arguments and results are pickled, so floats cross unchanged and a world
stepped there gives the same numbers as in the parent.

With `spin_s`, the child polls for its next call for up to that long before it blocks on the socket.
On a virtual machine whose physical cores are shared, a core that idles between calls a few
milliseconds apart halts, is given to another machine, and wakes late: the hypervisor's steal. The
curtain's cloth, stepped 250 times a second, had 0.8 of the host's 2 cores stolen while it flew and
its loop waited 0.68 s a second for the cloth; polling, the steal fell to 0.01–0.07 and the curtain
kept real time. Polling, the child yields its core to any other thread that wants it (sharing one
core with a busy process, it leaves that process 99 % of it), so the core never halts and is never
taken from the simulation. An object left without calls for `spin_s` costs nothing: the child then
blocks.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

STOP_TIMEOUT_S = 5.0


class HostedCallError(RuntimeError):
    """A hosted object's method raised, or its process is gone; the message names which and why."""


def _next_request(conn: Connection, spin_s: float) -> Any:
    """The next request, polled for up to `spin_s` (the core kept from halting), then waited for."""
    if spin_s > 0.0:
        t_end = time.perf_counter() + spin_s
        while not conn.poll(0) and time.perf_counter() < t_end:
            os.sched_yield()  # the core stays awake, but any other thread that wants it has it
    return conn.recv()


def _serve(conn: Connection) -> None:
    """The child's whole life: build the object, then answer calls until `None` or end of socket."""
    try:
        factory, args, spin_s = conn.recv()
        obj = factory(*args)
    except Exception as exc:  # told to the parent, which raises it as the construction's error
        conn.send((False, f"{type(exc).__name__}: {exc}", traceback.format_exc()))
        return
    conn.send((True, None, ""))
    while True:
        try:
            request = _next_request(conn, spin_s)
        except (EOFError, OSError):  # the parent is gone
            break
        if request is None:
            break
        method, call_args = request
        try:
            reply = (True, getattr(obj, method)(*call_args), "")
        except Exception as exc:
            reply = (False, f"{type(exc).__name__}: {exc}", traceback.format_exc())
        try:
            conn.send(reply)
        except (BrokenPipeError, OSError):
            break
    obj.close()


class ProcessHosted:
    """`factory(*args)` in a child process named `name`: an object with a `close()`, the factory and
    the arguments picklable (a module's function or class, not one of `__main__`'s). `call(method,
    *args)` runs one of its methods there and returns (or raises, as `HostedCallError`) what it did;
    `submit` sends a call without waiting and `result` waits for the oldest submitted call's answer,
    so the caller works while the child does. Calls run, and are answered, in the order they were
    sent. Thread-safe; `close()` stops the child, the object's own `close()` run last in it.
    `spin_s`: how long the child polls for its next call before blocking (see the module's
    docstring); none on a machine that gives this process one core, where polling would take it."""

    def __init__(self, name: str, factory: Callable[..., Any], *args: Any, spin_s: float = 0.0) -> None:
        if not spin_s >= 0.0:
            raise ValueError(f"{name}: spin_s must be a duration ≥ 0 s, got {spin_s}")
        self.name = name
        self.spin_s = spin_s if len(os.sched_getaffinity(0)) > 1 else 0.0
        ours, theirs = socket.socketpair()
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))  # the parent's imports
        try:
            self._process = subprocess.Popen([sys.executable, "-m", "floatgs.sim.process_host", str(theirs.fileno())],
                                             pass_fds=(theirs.fileno(),), stdin=subprocess.DEVNULL, env=env)
        finally:
            theirs.close()
        self._conn = Connection(ours.detach())
        self._lock = threading.Lock()
        self._waiting: deque[str] = deque()  # the methods submitted and not answered yet, oldest first
        self._send("construction", (factory, args, self.spin_s))
        self._check("construction", self._receive("construction"))

    @property
    def alive(self) -> bool:
        return self._process.poll() is None

    @property
    def pid(self) -> int:
        return self._process.pid

    def call(self, method: str, *args: Any) -> Any:
        with self._lock:
            if self._waiting:
                raise HostedCallError(f"{self.name}.{method}: the answer to {self._waiting[0]} is still due")
            self._send(method, (method, args))
            return self._check(method, self._receive(method))

    def submit(self, method: str, *args: Any) -> None:
        with self._lock:
            self._send(method, (method, args))
            self._waiting.append(method)

    def result(self) -> Any:
        with self._lock:
            if not self._waiting:
                raise HostedCallError(f"{self.name}: no call is waiting for its answer")
            method = self._waiting.popleft()
            return self._check(method, self._receive(method))

    def _send(self, method: str, request: Any) -> None:
        try:
            self._conn.send(request)
        except (BrokenPipeError, OSError) as exc:
            raise HostedCallError(f"{self.name}.{method}: its process is gone ({self._exit()})") from exc

    def _receive(self, what: str) -> tuple[bool, Any, str]:
        try:
            return self._conn.recv()
        except (EOFError, OSError) as exc:
            raise HostedCallError(f"{self.name}.{what}: its process is gone ({self._exit()})") from exc

    def _check(self, what: str, reply: tuple[bool, Any, str]) -> Any:
        ok, value, trace = reply
        if not ok:
            raise HostedCallError(f"{self.name}.{what} failed in its process: {value}\n{trace}")
        return value

    def _exit(self) -> str:
        try:
            code = self._process.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            return "still running"
        return f"exit code {code}"

    def close(self) -> None:
        """Ask the child to stop (it closes its object), then make sure it has."""
        with self._lock:
            if self._process.poll() is None:
                try:
                    self._conn.send(None)
                except (BrokenPipeError, OSError):
                    pass
            try:
                self._process.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait(timeout=STOP_TIMEOUT_S)
            self._conn.close()
            self._waiting.clear()


if __name__ == "__main__":  # the child: its socket's descriptor is the one argument
    _serve(Connection(int(sys.argv[1])))
