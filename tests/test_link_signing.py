"""MAVLink 2 signing: a signed SITL obeys only correctly signed, fresh commands."""

from __future__ import annotations

import time

from link_support import free_udp_port, raw_client, running_sitl, wait_until

from floatgs.link import protocol
from floatgs.link.codec import mavlink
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
