"""MAVLink 2 signing: a signed SITL obeys only correctly signed, fresh packets — forged ones cannot lock
the real sender out, and nothing it acted on is accepted again after it is killed and restarted."""

from __future__ import annotations

import socket
import subprocess
import sys
import time

from link_support import free_udp_port, raw_client, running_sitl, wait_until

from floatgs.link import protocol
from floatgs.link.codec import mavlink
from floatgs.link.param_codec import param_id
from floatgs.link.signing import key_from_passphrase
from floatgs.link.vehicle import MavlinkVehicle

PASS = "correct horse battery staple"


def _arm_packet(ep, arm: bool) -> bytes:
    msg = mavlink().MAVLink_command_long_message(1, 1, protocol.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                 1.0 if arm else 0.0, 0, 0, 0, 0, 0, 0)
    return bytes(msg.pack(ep.mav))  # signed with ep's key (if any), timestamp advanced


def _heartbeat(ep) -> None:
    ep.send(mavlink().MAVLink_heartbeat_message(protocol.MAV_TYPE_GCS, protocol.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3))


def test_signed_link_ignores_unsigned_wrong_and_replayed_commands():
    port = free_udp_port()
    url = f"udpout:127.0.0.1:{port}"
    with running_sitl(f"udpin:127.0.0.1:{port}", signing_passphrase=PASS) as (sim, server):
        # the ground station with the passphrase flies it
        with MavlinkVehicle(url, signing_passphrase=PASS) as gcs:
            assert wait_until(lambda: gcs.link_status()["connected"], 5)
            assert gcs.arm().accepted and sim.state().armed
            assert gcs.disarm().accepted and not sim.state().armed
        n_commands = len(server.commands)

        # unsigned and wrongly signed commands are dropped before they are decoded: no ACK, no effect
        for key in (None, key_from_passphrase("wrong horse")):
            with raw_client(url, signing_key=key) as ep:
                bad_before = server.endpoint.bad_packets
                _heartbeat(ep)
                for _ in range(3):
                    ep.conn.write(_arm_packet(ep, arm=True))
                assert wait_until(lambda b=bad_before: server.endpoint.bad_packets >= b + 4, 2)
                time.sleep(0.2)
                assert not sim.state().armed and len(server.commands) == n_commands
                assert not any(m.get_type() == "COMMAND_ACK" for m in ep.receive())

        # a correctly signed packet works once; replayed later it is rejected (its timestamp is old)
        with raw_client(url, signing_key=key_from_passphrase(PASS)) as ep:
            _heartbeat(ep)
            arm = _arm_packet(ep, arm=True)
            ep.conn.write(arm)
            assert wait_until(lambda: sim.state().armed, 2)
            ep.conn.write(_arm_packet(ep, arm=False))
            assert wait_until(lambda: not sim.state().armed, 2)
            ep.conn.write(arm)  # replay
            time.sleep(0.3)
            assert not sim.state().armed

        # an unsigned ground station still sees the vehicle, but its commands go unanswered
        with MavlinkVehicle(url, command_timeout_s=0.4, command_retries=2) as gcs:
            assert wait_until(lambda: gcs.link_status()["vehicle_detected"], 5)
            r = gcs.arm()
            assert not r.accepted and "no COMMAND_ACK" in r.message
            assert not sim.state().armed


def test_forged_packets_do_not_move_a_streams_timestamp_or_add_streams():
    port = free_udp_port()
    url = f"udpout:127.0.0.1:{port}"
    with running_sitl(f"udpin:127.0.0.1:{port}", signing_passphrase=PASS) as (sim, server), \
            raw_client(url, signing_key=key_from_passphrase("wrong horse")) as forger, \
            raw_client(url, signing_key=key_from_passphrase(PASS)) as pilot:
        forger.mav.signing.timestamp = (1 << 48) - 1000  # the end of time, on the pilot's stream and 300 others
        for system in [250] + list(range(1, 250)) + list(range(251, 255)):
            forger.mav.srcSystem = system
            _heartbeat(forger)
        assert wait_until(lambda: server.endpoint.bad_packets >= 250, 3)
        assert len(server.endpoint.mav.signing.stream_timestamps) == 0
        _heartbeat(pilot)
        pilot.conn.write(_arm_packet(pilot, arm=True))  # the real pilot's stream is not locked out
        assert wait_until(lambda: sim.state().armed, 2)
        assert list(server.endpoint.mav.signing.stream_timestamps) == [(0, 250, 1)]


def _sitl_process(port: int, state: str) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-m", "floatgs.cli", "sitl", "--connect", f"udpin:127.0.0.1:{port}",
                             "--signing-passphrase", PASS, "--signing-state", state, "--seconds", "60"],
                            stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    for line in proc.stderr:  # serving once it says so
        if "Ctrl-C to stop" in line:
            return proc
    raise AssertionError(f"floatgs sitl did not start (exit {proc.wait()})")


def _param(ep, name: str, timeout_s: float = 3.0) -> float | None:
    """Read `name` from the vehicle with a fresh signed request; its value, or None."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        _heartbeat(ep)
        ep.send(mavlink().MAVLink_param_request_read_message(1, 1, name.encode(), -1))
        end = time.monotonic() + 0.3
        while time.monotonic() < end:
            ep.wait(0.05)
            for msg in ep.receive():
                if msg.get_type() == "PARAM_VALUE" and param_id(msg) == name:
                    return float(msg.param_value)
    return None


def test_a_signed_param_set_replayed_after_the_sitl_is_killed_and_restarted_is_refused(tmp_path):
    port, state = free_udp_port(), str(tmp_path / "signing.json")
    sitl = _sitl_process(port, state)
    try:
        with raw_client(f"udpout:127.0.0.1:{port}", signing_key=key_from_passphrase(PASS)) as pilot:
            assert _param(pilot, "FLT_FS_LINK_S") == 2.0
            captured = bytes(mavlink().MAVLink_param_set_message(1, 1, b"FLT_FS_LINK_S", 33.0, 9).pack(pilot.mav))
            pilot.conn.write(captured)  # the pilot's change, recorded by an attacker on the way
            assert wait_until(lambda: any(m.get_type() == "PARAM_VALUE" and m.param_value == 33.0
                                          for m in pilot.receive()), 3)
            sitl.kill()  # SIGKILL at once: no clean shutdown, no periodic save
            sitl.wait()
            sitl = _sitl_process(port, state)
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as attacker:
                for _ in range(3):
                    attacker.sendto(captured, ("127.0.0.1", port))
                    time.sleep(0.1)
                time.sleep(0.5)
            assert _param(pilot, "FLT_FS_LINK_S") == 2.0  # the restarted vehicle kept its own value
    finally:
        sitl.kill()
        sitl.wait()
