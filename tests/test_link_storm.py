"""Hostile input on the ground station's link, sent with plain sockets as an attacker would: a flood of
PARAM_VALUEs of new names (the table stays bounded), a storm of any message (heartbeats and the
link-loss check keep working), the vehicle coming back from another address (the pilot is told)."""

from __future__ import annotations

import json
import logging
import socket
import subprocess
import sys
import time

import pytest
from link_support import free_udp_port, running_sitl, wait_until

from floatgs.link import codec
from floatgs.link.codec import mavlink
from floatgs.link.intake import BEHIND_RATE_HZ, VEHICLE_PRIORITY_MESSAGES, Intake, lone_packet_header
from floatgs.link.params_client import MAX_PARAMETERS, ParamClient
from floatgs.link.vehicle import MavlinkVehicle
from floatgs.ui.link_panel import health_html


def _packed(msg, system=1, component=1) -> bytes:
    return bytes(msg.pack(mavlink().MAVLink(None, srcSystem=system, srcComponent=component)))


def _heartbeat():
    return mavlink().MAVLink_heartbeat_message(2, 12, 0, 0, 4, 3)  # a PX4 quadrotor


def _param_value(i: int):
    return mavlink().MAVLink_param_value_message(f"N{i:09d}".encode(), float(i), 9, 65534, i % 65534)


def test_new_parameter_names_past_the_cap_are_refused_with_one_warning():
    warnings: list[str] = []
    client = ParamClient(lambda msg: None, lambda: (1, 1), lambda: False, warn=warnings.append)
    for i in range(MAX_PARAMETERS + 3000):
        client.on_param_value(_param_value(i))
    assert len(client.values) == MAX_PARAMETERS and client.refused_names == 3000
    assert len(warnings) == 1 and str(MAX_PARAMETERS) in warnings[0]
    client.on_param_value(mavlink().MAVLink_param_value_message(b"N000000007", 42.0, 9, 65534, 7))
    assert client.values["N000000007"].value == 42.0  # a known name still updates


def test_past_its_budget_the_intake_parses_only_the_vehicles_lone_heartbeats_and_acks():
    heartbeat, other_heartbeat = _packed(_heartbeat()), _packed(_heartbeat(), system=7)
    ack = _packed(mavlink().MAVLink_command_ack_message(400, 0, 0, 0, 255, 190))
    flood = _packed(_param_value(1))
    assert lone_packet_header(heartbeat) == (1, 1, 0) and lone_packet_header(flood) == (1, 1, 22)
    assert lone_packet_header(heartbeat + flood) is None and lone_packet_header(heartbeat[:-1]) is None
    intake = Intake(rate_hz=1000.0, burst=10)
    intake.priority_source = (1, 1)
    now = 5.0
    behind = Intake()
    for _ in range(int(BEHIND_RATE_HZ)):  # behind: the peer's datagrams within a small budget, nobody else's
        assert behind.admit(flood, True, now, behind=True) and not behind.admit(flood, False, now, behind=True)
        behind.charge(1)
    assert not behind.admit(flood, True, now, behind=True) and behind.admit(heartbeat, True, now, behind=True)
    assert behind.admit(flood, True, now) and behind.shed == BEHIND_RATE_HZ + 1  # caught up: all again
    for _ in range(10):
        assert intake.admit(flood, True, now)
        intake.charge(1)
    assert not intake.admit(flood, True, now) and intake.shed == 1
    assert intake.admit(heartbeat, True, now) and intake.admit(ack, True, now)
    assert not intake.admit(other_heartbeat, True, now)  # another vehicle's
    assert not intake.admit(heartbeat, False, now)  # from another address than the vehicle's
    assert not intake.admit(heartbeat + flood, True, now)  # a heartbeat carrying a flood
    assert intake.admit(flood, True, now + 0.002)  # the bucket refills at rate_hz
    vehicle = Intake()
    vehicle.priority_messages, vehicle.tokens = VEHICLE_PRIORITY_MESSAGES, 0  # its budget spent
    arm = _packed(mavlink().MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0), system=255)
    assert vehicle.admit(arm, True, now, behind=True) and not vehicle.admit(ack, True, now, behind=True)
    with pytest.raises(ValueError, match="rate_hz"):
        Intake(rate_hz=0.0)


def test_a_receiver_that_falls_behind_sheds_all_but_heartbeats_until_it_has_caught_up(monkeypatch):
    monkeypatch.setattr(codec, "RECEIVE_BUDGET_S", 2e-4)  # a slow computer: a read runs out of time at once
    port = free_udp_port()
    ep = codec.Endpoint(f"udpin:127.0.0.1:{port}", 255, 190)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as vehicle:
        flood = [_packed(_param_value(i)) for i in range(2000)]
        for data in flood[:1000] + [_packed(_heartbeat())] + flood[1000:]:
            vehicle.sendto(data, ("127.0.0.1", port))
        got: list = []
        while True:
            ep.wait(0.2)
            batch = ep.receive()
            got += batch
            if not batch and not ep.behind:
                break
    ep.close()
    assert ep.datagrams == 2001 and ep.intake.tokens > 0  # all read, well within the budget of messages/s
    assert "HEARTBEAT" in [m.get_type() for m in got] and ep.shed > 1000  # behind: only the heartbeat parsed
    assert not ep.behind  # caught up once a read found the socket empty


def _storm(port: int, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "floatgs.link.storm", str(port), "--names", "20000",
                             "--lead-s", "1.5", *args], stdout=subprocess.PIPE, text=True)


@pytest.mark.parametrize("also", ["ATTITUDE", "STATUSTEXT"])
def test_a_storm_from_the_vehicles_address_does_not_lose_the_link(also):
    port = free_udp_port()
    with MavlinkVehicle(f"udpin:127.0.0.1:{port}") as gcs:
        storm = _storm(port, "--count", "400000", "--seconds", "20", "--also", also)
        try:
            assert wait_until(lambda: gcs.link_status()["connected"], 10)
            while storm.poll() is None:
                assert gcs.link_losses == 0, gcs.link_status()["message"]
                time.sleep(0.05)
            sent = storm.stdout.read() if storm.stdout else ""
        finally:
            storm.kill()
            storm.wait()
        status = gcs.link_status()
        assert json.loads(sent)["sent"] > 200_000 and status["connected"] and gcs.link_losses == 0
        assert status["shed_messages"] > 100_000  # the storm was more than the budget: it was shed
        assert len(gcs.params.values) <= MAX_PARAMETERS
        texts = [text for _, _, text in status["status_history"]]
        assert any("message storm" in t for t in texts)


def test_heartbeats_stopping_during_a_storm_are_a_lost_link():
    port = free_udp_port()
    with MavlinkVehicle(f"udpin:127.0.0.1:{port}") as gcs:
        storm = _storm(port, "--count", "100000000", "--seconds", "15", "--heartbeats-s", "3", "--also", "ATTITUDE")
        try:
            assert wait_until(lambda: gcs.link_status()["connected"], 10)
            assert wait_until(lambda: gcs.link_losses == 1, 8)  # heartbeats stop at 3 s, the link timeout is 2 s
            assert storm.poll() is None  # ... while the storm goes on
            assert "no heartbeat" in gcs.link_status()["message"] and gcs.link_status()["shed_messages"] > 0
        finally:
            storm.kill()
            storm.wait()


def test_the_pilot_is_told_when_the_vehicle_speaks_from_another_address(caplog):
    port = free_udp_port()
    caplog.set_level(logging.WARNING, logger="floatgs.link")
    first, second = socket.socket(socket.AF_INET, socket.SOCK_DGRAM), socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    with first, second, MavlinkVehicle(f"udpin:127.0.0.1:{port}", link_timeout_s=0.6) as gcs:
        first.bind(("127.0.0.1", 0))
        second.bind(("127.0.0.1", 0))
        for _ in range(5):
            first.sendto(_packed(_heartbeat()), ("127.0.0.1", port))
            time.sleep(0.1)
        assert wait_until(lambda: gcs.link_status()["connected"], 2)
        assert gcs.link_status()["peer"] == f"127.0.0.1:{first.getsockname()[1]}"
        assert wait_until(lambda: gcs.link_losses == 1, 3)  # the vehicle went quiet
        second.sendto(_packed(_heartbeat()), ("127.0.0.1", port))  # someone with its ids, elsewhere
        assert wait_until(lambda: gcs.link_status()["peer_changes"] == 1, 2)
        status = gcs.link_status()
        new, old = f"127.0.0.1:{second.getsockname()[1]}", f"127.0.0.1:{first.getsockname()[1]}"
        assert status["peer"] == new
        warning = [t for _, severity, t in status["status_history"] if severity == 4 and new in t]
        assert warning and old in warning[0] and "unsigned" in warning[0]
        assert any(new in r.getMessage() and old in r.getMessage() for r in caplog.records)
        assert "now speaks from" in health_html(status, None)  # in the Link panel, whatever STATUSTEXT follows


def test_a_storm_from_another_address_does_not_shed_the_vehicles_telemetry():
    port = free_udp_port()
    # the simulated vehicle flies in this process, beside the storm: a longer link timeout than 2 s keeps a
    # heavily loaded host's stalls apart from what is tested here (the vehicle's telemetry is still read)
    with running_sitl(f"udpout:127.0.0.1:{port}"), MavlinkVehicle(f"udpin:127.0.0.1:{port}", link_timeout_s=5.0) as gcs:
        assert wait_until(lambda: gcs.link_status()["connected"], 10)
        storm = _storm(port, "--count", "300000", "--seconds", "20", "--also", "ATTITUDE")  # claims the ids too
        try:
            assert wait_until(lambda: gcs.link_status()["shed_messages"] > 10_000, 15)  # it is on
            counts, t0 = gcs.decoder.rates.counts["LOCAL_POSITION_NED"], time.monotonic()
            storm.wait(30)
            during_s, got = time.monotonic() - t0, gcs.decoder.rates.counts["LOCAL_POSITION_NED"] - counts
        finally:
            storm.kill()
            storm.wait()
        assert got >= 10 * during_s  # sent at 50 Hz: the vehicle's own telemetry was read throughout
        assert gcs.link_losses == 0 and gcs.link_status()["stray_messages"] > 0
        assert len(gcs.params.values) == 0  # the storm's PARAM_VALUEs never reached the table
