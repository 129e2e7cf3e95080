"""MAVProxy, an independent MAVLink ground station, against the SITL: detect, arm, set the mode."""

from __future__ import annotations

import os
import shutil
import subprocess
import threading

import pytest
from link_support import free_udp_port, running_sitl, wait_until

from floatgs.link import protocol

MAVPROXY = shutil.which("mavproxy.py")


class _Output:
    def __init__(self, stream) -> None:
        self.text = ""
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream) -> None:
        try:
            while chunk := os.read(stream.fileno(), 4096):
                with self._lock:
                    self.text += chunk.decode("utf-8", "replace")
        except (OSError, ValueError):  # the pipe was closed while we read
            pass

    def has(self, needle: str) -> bool:
        with self._lock:
            return needle in self.text


@pytest.mark.skipif(MAVPROXY is None, reason="MAVProxy is not installed (pip install mavproxy, in .[test])")
def test_mavproxy_detects_arms_and_sets_mode(tmp_path):
    port = free_udp_port()
    ua = protocol.encode_custom_mode("ua")
    with running_sitl(f"udpout:127.0.0.1:{port}") as (sim, server):
        proc = subprocess.Popen(["timeout", "90", MAVPROXY, f"--master=udpin:127.0.0.1:{port}", "--no-state"],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, cwd=tmp_path)
        out = _Output(proc.stdout)

        def say(line: str) -> None:
            proc.stdin.write((line + "\n").encode())
            proc.stdin.flush()

        try:
            assert wait_until(lambda: out.has("Detected vehicle 1:1"), 45), out.text
            assert wait_until(lambda: server.gcs_heartbeats > 0, 5)
            say("arm throttle")
            assert wait_until(lambda: sim.state().armed and out.has("COMPONENT_ARM_DISARM: ACCEPTED"), 10), out.text
            assert wait_until(lambda: out.has("ARMED"), 5), out.text
            say(f"long MAV_CMD_DO_SET_MODE 1 {ua}")
            assert wait_until(lambda: sim.state().mode.value == "ua" and out.has(f"Mode({ua})"), 10), out.text
            assert out.has("DO_SET_MODE: ACCEPTED")
            say("long 31000 1")  # a command the vehicle does not know
            assert wait_until(lambda: out.has("UNSUPPORTED"), 10), out.text
            say("disarm")
            assert wait_until(lambda: not sim.state().armed, 10), out.text
        finally:
            try:
                say("exit")
                proc.stdin.close()
            except (BrokenPipeError, OSError):
                pass
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5)
