"""`floatgs fly` against ArduCopter's own SITL (ArduPilot built from source, `ARDUCOPTER_BIN`): arm, take
off, fly to a point, hold, land, the way a user runs it. The persona tests say what we think ArduCopter
does; this says what it does.

ArduCopter's SITL binds every interface, so these run only inside a private network namespace (loopback
only), as the README shows:
    unshare -n sh -c 'ip link set lo up && ARDUCOPTER_BIN=.../build/sitl/bin/arducopter \
        python -m pytest tests/test_arducopter_sitl.py'
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from link_support import wait_until

BIN = os.environ.get("ARDUCOPTER_BIN", "")
pytestmark = [
    pytest.mark.skipif(not BIN, reason="ArduCopter's SITL is not built on this machine: set ARDUCOPTER_BIN "
                                       "(README, 'Against ArduCopter's own SITL')"),
    pytest.mark.skipif(bool(BIN) and {n for _, n in socket.if_nameindex()} != {"lo"},
                       reason="ArduCopter's SITL binds every interface: run these inside `unshare -n` (README)"),
]


def _defaults(binary: Path) -> Path:
    """Tools/autotest/default_params/copter.parm of the tree the binary was built in (or ARDUCOPTER_DEFAULTS)."""
    given = os.environ.get("ARDUCOPTER_DEFAULTS")
    if given:
        return Path(given)
    return binary.resolve().parents[3] / "Tools" / "autotest" / "default_params" / "copter.parm"


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


@pytest.fixture
def arducopter(tmp_path):
    """A fresh ArduCopter SITL (quad, +), booted (SERIAL0 connected) and past its pre-arm checks."""
    binary = Path(BIN)
    proc = subprocess.Popen([str(binary), "--model", "+", "--speedup", "1", "--defaults", str(_defaults(binary)),
                             "-I0"], cwd=tmp_path, stdout=open(tmp_path / "sitl.log", "w"), stderr=subprocess.STDOUT)
    try:
        assert wait_until(lambda: _listening(5760), 30), "the SITL never listened on TCP 5760"
        from floatgs.link.codec import mavutil

        boot = mavutil.mavlink_connection("tcp:127.0.0.1:5760", source_system=255, source_component=190)
        prearm = 0x10000000  # MAV_SYS_STATUS_PREARM_CHECK: set in SYS_STATUS health once pre-arm checks pass
        deadline = time.monotonic() + 120
        ready = False
        while not ready and time.monotonic() < deadline:
            m = boot.recv_match(type="SYS_STATUS", blocking=True, timeout=2)
            ready = m is not None and bool(m.onboard_control_sensors_health & prearm)
        boot.close()
        assert ready, "ArduCopter never passed its pre-arm checks"
        yield proc
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def _fly(*args: str) -> dict:
    out = subprocess.run([sys.executable, "-m", "floatgs.cli", "fly", "tcp:127.0.0.1:5762", *args, "--json"],
                         capture_output=True, text=True, timeout=300)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_floatgs_fly_takes_off_flies_holds_and_lands_a_real_arducopter(arducopter):
    for _ in range(6):
        result = _fly("--takeoff", "2", "--goto", "2,0,2", "--hold", "3", "--land", "--timeout", "40")
        first = result["steps"][0] if result["steps"] else {"step": "", "ok": True}
        if result["ok"] or first["step"] != "arm" or first["ok"]:
            break
        time.sleep(5)  # arming refused (the EKF not yet ready for GUIDED): as a user would, try again
    steps = {s["step"]: s for s in result["steps"]}
    assert result["ok"], json.dumps(result["steps"], indent=1)
    assert [s["step"] for s in result["steps"]] == ["arm", "takeoff", "climb", "goto", "follow", "arrive", "hold",
                                                    "land", "landed"]
    assert result["autopilot"] == "ARDUPILOTMEGA" and not result["armed"]
    assert steps["hold"]["max_error_m"] < 0.10
