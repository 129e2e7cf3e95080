"""100 000 random, truncated and corrupted datagrams at each endpoint: no crash, no state change."""

from __future__ import annotations

import math
import random
import socket
import time

from link_support import free_udp_port, running_sitl, wait_until

from floatgs.link import protocol
from floatgs.link.codec import mavlink
from floatgs.link.intake import Intake
from floatgs.link.vehicle import MavlinkVehicle
from floatgs.vehicle import Setpoint

N_DATAGRAMS = 100_000


class ParseAll(Intake):
    """Never sheds: these tests are for the parser, so it sees every datagram (load shedding: test_link_storm)."""

    def admit(self, data: bytes, from_peer: bool, now_s: float, behind: bool = False) -> bool:
        return True


def _packets(system_id: int) -> list[bytes]:
    """Valid packets worth corrupting: the ones that would change state if accepted."""
    mav = mavlink().MAVLink(None, srcSystem=system_id, srcComponent=1)
    m = mavlink()
    msgs = [
        m.MAVLink_command_long_message(1, 1, protocol.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0, 0, 0, 0),
        m.MAVLink_command_long_message(1, 1, protocol.MAV_CMD_DO_SET_MODE, 0, 1, 0x460002, 0, 0, 0, 0, 0),
        m.MAVLink_set_position_target_local_ned_message(0, 1, 1, 1, protocol.POSITION_TYPE_MASK, 3, 3, -3,
                                                        0, 0, 0, 0, 0, 0, 1, 0),
        m.MAVLink_heartbeat_message(protocol.MAV_TYPE_COAXIAL, 0, 0, 0x460002, 4, 3),  # disarmed, UA
        m.MAVLink_heartbeat_message(protocol.MAV_TYPE_GCS, 8, 0, 0, 4, 3),
        m.MAVLink_local_position_ned_message(0, 9.0, 9.0, -9.0, 0, 0, 0),
    ]
    return [bytes(msg.pack(mav)) for msg in msgs]


def _datagram(rng: random.Random, packets: list[bytes]) -> bytes:
    kind = rng.randrange(5)
    if kind == 0:  # random bytes
        return rng.randbytes(rng.randrange(0, 300))
    pkt = rng.choice(packets)
    if kind == 1:  # truncated
        return pkt[:rng.randrange(0, len(pkt))]
    if kind == 2:  # one corrupted byte (a CRC-16 catches every single-byte error)
        b = bytearray(pkt)
        i = rng.randrange(1, len(b))
        b[i] ^= rng.randrange(1, 256)
        return bytes(b)
    if kind == 3:  # a truncated packet followed by another truncated one
        other = rng.choice(packets)
        return pkt[:rng.randrange(1, len(pkt))] + other[:rng.randrange(1, len(other))]
    return bytes([rng.choice((0xFD, 0xFE))]) + rng.randbytes(rng.randrange(0, 60))  # a start marker, then junk


def _blast(port: int, seed: int, received) -> int:
    """Send N_DATAGRAMS, keeping at most a few hundred in flight (the receiver's counter paces us)."""
    rng = random.Random(seed)
    packets = _packets(system_id=1) + _packets(system_id=255)
    sent = 0
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.setblocking(False)
        start = received()
        deadline = time.monotonic() + 60.0
        while sent < N_DATAGRAMS and time.monotonic() < deadline:
            if sent - (received() - start) > 400:
                time.sleep(0.001)
                continue
            try:
                s.sendto(_datagram(rng, packets), ("127.0.0.1", port))
                sent += 1
            except BlockingIOError:
                time.sleep(0.001)
        wait_until(lambda: received() - start >= sent * 0.98, 10)
        return received() - start


def test_fuzz_vehicle_endpoint_while_hovering():
    port = free_udp_port()
    with running_sitl(f"udpin:127.0.0.1:{port}") as (sim, server), \
            MavlinkVehicle(f"udpout:127.0.0.1:{port}") as gcs:
        assert wait_until(lambda: gcs.link_status()["connected"], 5)
        assert gcs.arm().accepted
        assert gcs.set_setpoint(Setpoint((0.0, 0.0, 0.5))).accepted
        assert wait_until(lambda: math.dist(sim.state().position_m, (0, 0, 0.5)) < 0.03, 6)
        commands, setpoints = list(server.commands), server.setpoints.received
        server.endpoint.intake = server.endpoint.stray_intake = ParseAll()
        got = _blast(port, seed=1, received=lambda: server.endpoint.datagrams)
        assert got >= 0.98 * N_DATAGRAMS  # the parser really saw them
        assert server.endpoint.bad_packets > 0.5 * N_DATAGRAMS
        st = sim.state()
        assert st.armed and st.mode.value == "fa" and not server.failsafe.active
        assert math.dist(st.position_m, (0, 0, 0.5)) < 0.05
        assert server.commands == commands
        assert server.setpoints.received >= setpoints  # only the ground station's own stream
        assert gcs.link_status()["connected"]
        assert gcs.kill().accepted  # still answering (in the air only a forced disarm stops it)


def test_fuzz_ground_station_endpoint():
    port = free_udp_port()
    with running_sitl(f"udpout:127.0.0.1:{port}") as (sim, server), \
            MavlinkVehicle(f"udpin:127.0.0.1:{port}") as gcs:
        assert wait_until(lambda: gcs.link_status()["connected"] and len(gcs.decoder.rates.counts) >= 12, 5)
        target = gcs.decoder.target
        types_before = set(gcs.decoder.rates.counts)
        gcs._endpoint.intake = gcs._endpoint.stray_intake = ParseAll()
        got = _blast(port, seed=2, received=lambda: gcs._endpoint.datagrams)
        assert got >= 0.98 * N_DATAGRAMS
        assert gcs._endpoint.bad_packets > 0.5 * N_DATAGRAMS
        assert wait_until(lambda: math.dist(gcs.state().position_m, sim.state().position_m) < 0.01, 1)
        st = gcs.state()
        assert not st.armed and st.mode.value == "fa" and gcs.decoder.target == target
        assert set(gcs.decoder.rates.counts) == types_before  # nothing decoded that the vehicle did not send
        assert gcs.link_status()["connected"] and gcs.decoder.is_float
        assert gcs.arm().accepted and sim.state().armed  # still commanding
