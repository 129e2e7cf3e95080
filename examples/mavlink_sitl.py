"""Connect to `floatgs sitl` over MAVLink as a ground station would: start the simulated FLOAT as a
MAVLink vehicle in its own process, connect, arm, fly it up 0.5 m with a setpoint, read its telemetry.

    python examples/mavlink_sitl.py
"""

import socket
import subprocess
import sys
import time

from floatgs.link.vehicle import MavlinkVehicle
from floatgs.vehicle import Setpoint


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(condition, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise SystemExit(f"timed out waiting for {what}")
        time.sleep(0.1)


def main() -> float:
    port = free_udp_port()
    sitl = subprocess.Popen([sys.executable, "-m", "floatgs.cli", "sitl", "--connect", f"udpout:127.0.0.1:{port}",
                             "--seconds", "120"], stderr=subprocess.DEVNULL)
    vehicle = MavlinkVehicle(f"udpin:127.0.0.1:{port}")
    try:
        wait_for(lambda: vehicle.state().link_ok, 60.0, "the vehicle's heartbeat")
        start = vehicle.state().position_m
        result = vehicle.arm()
        print(f"arm: {result.accepted} {result.message}")
        wait_for(lambda: vehicle.state().armed, 20.0, "the vehicle to report armed")
        target = (start[0], start[1], start[2] + 0.5)
        deadline = time.monotonic() + 30.0
        while abs(vehicle.state().position_m[2] - target[2]) > 0.05 and time.monotonic() < deadline:
            vehicle.set_setpoint(Setpoint(target))  # streamed, as a ground station does
            time.sleep(0.05)
        z = vehicle.state().position_m[2]
        print(f"climbed from z = {start[2]:.3f} m to z = {z:.3f} m over MAVLink")
        vehicle.disarm()
        return z - start[2]
    finally:
        vehicle.close()
        sitl.terminate()
        sitl.wait(timeout=30)


if __name__ == "__main__":
    main()
