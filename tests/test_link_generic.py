"""The ground station against vehicles that are not ours (PX4, ArduPilot) and over a lossy link."""

from __future__ import annotations

import math
import time

import pytest
from link_support import UdpRelay, free_tcp_port, free_udp_port, raw_client, running_sitl, wait_until

from floatgs.link.bench import decode_rate
from floatgs.link.codec import mavlink
from floatgs.link.vehicle import MavlinkVehicle
from floatgs.vehicle import FlightMode


def _fake_vehicle_burst(ep, autopilot, mav_type, base_mode, custom_mode, seconds=1.2):
    mav = mavlink()
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        ep.send(mav.MAVLink_heartbeat_message(mav_type, autopilot, base_mode, custom_mode, 4, 3))
        for _ in range(10):
            ep.send(mav.MAVLink_attitude_message(1000, 0.1, -0.2, 0.0, 0.01, 0.02, 0.03))  # NED: heading north
            ep.send(mav.MAVLink_local_position_ned_message(1000, 5.0, 2.0, -3.0, 1.0, 0.0, 0.0))
            ep.send(mav.MAVLink_battery_status_message(0, 1, 1, 32767, [4000] * 3 + [65535] * 7, 500, 100, -1, 80))
            time.sleep(0.01)


@pytest.mark.parametrize("autopilot, mav_type, custom_mode, base_mode, name, mode", [
    (12, 2, 6 << 16, 1 | 128, "PX4", "OFFBOARD"),  # MAV_AUTOPILOT_PX4, quadrotor, main mode 6
    (3, 2, 4, 1, "ARDUPILOTMEGA", "GUIDED"),  # ArduCopter GUIDED
])
def test_decodes_other_autopilots_generically(autopilot, mav_type, custom_mode, base_mode, name, mode):
    port = free_udp_port()
    with MavlinkVehicle(f"udpin:127.0.0.1:{port}") as gcs, raw_client(f"udpout:127.0.0.1:{port}", system_id=1) as ep:
        _fake_vehicle_burst(ep, autopilot, mav_type, base_mode, custom_mode)
        assert wait_until(lambda: gcs.link_status()["connected"], 2)
        d = gcs.decoder
        assert d.autopilot_name() == name and d.vehicle_type_name() == "QUADROTOR" and d.mode_string() == mode
        assert not d.is_float and d.armed == bool(base_mode & 128)
        assert wait_until(lambda: gcs.state().position_m == pytest.approx((2.0, 5.0, 3.0)), 1)
        st = gcs.state()
        assert st.velocity_m_s == pytest.approx((0.0, 1.0, 0.0))
        roll, pitch, yaw = st.rpy_rad
        assert (roll, pitch, yaw) == pytest.approx((0.1, 0.2, math.pi / 2), abs=1e-6)  # ENU: facing north
        assert st.body_rate_rad_s == pytest.approx((0.01, -0.02, -0.03))
        assert st.battery_v == pytest.approx(12.0) and st.mode is FlightMode.FULLY_ACTUATED
        assert st.actuators.f1_n == 0.0  # actuator layout is FLOAT-only


def test_lossy_link_reports_loss_and_commands_still_get_through():
    relay = UdpRelay()
    relay.drop_every = 5  # every 5th datagram, both ways
    try:
        with running_sitl(f"udpout:127.0.0.1:{relay.vehicle_port}") as (sim, server), \
                MavlinkVehicle(f"udpin:127.0.0.1:{relay.gcs_port}") as gcs:
            assert wait_until(lambda: gcs.link_status()["connected"], 5)
            assert wait_until(lambda: 10.0 < gcs.link_status()["packet_loss_pct"] < 30.0, 4), gcs.link_status()
            results = [gcs.set_mode("ua"), gcs.arm(), gcs.disarm(), gcs.set_mode("fa")]
            assert all(r.accepted for r in results), results
            assert not sim.state().armed and sim.state().mode is FlightMode.FULLY_ACTUATED
    finally:
        relay.close()


def test_decode_bench_path_decodes_everything():
    assert decode_rate(n=300) > 0  # raises if any of the 300 telemetry packets failed to decode


def test_nothing_there_is_reported_not_raised(capsys):
    from floatgs.cli import main
    from floatgs.link.commands import connect_report

    port = free_udp_port()
    report = connect_report(f"udpin:127.0.0.1:{port}", 0.4)
    assert report["vehicle_detected"] is False and report["armed"] is None
    assert "waiting for a vehicle heartbeat" in report["link_message"]
    assert main(["connect", f"udpin:127.0.0.1:{port}", "--seconds", "0.3", "--no-tlog", "--json"]) == 1
    assert '"vehicle_detected": false' in capsys.readouterr().out.strip().splitlines()[-1]
    # a serial device that is not plugged in: retried, and said so; commands answer instead of hanging
    with MavlinkVehicle("/dev/ttyFLOAT-missing,57600") as gcs:
        assert wait_until(lambda: "cannot open" in gcs.link_status()["message"], 3)
        assert not gcs.link_status()["connected"]
        r = gcs.arm()
        assert not r.accepted and "no vehicle" in r.message


def test_tcp_ground_station_reconnects_after_the_vehicle_restarts():
    port = free_tcp_port()
    url = f"tcp:127.0.0.1:{port}"
    with running_sitl(f"tcpin:127.0.0.1:{port}") as (sim, server):
        gcs = MavlinkVehicle(url)
        try:
            assert wait_until(lambda: gcs.link_status()["connected"], 5)
            assert gcs.arm().accepted and sim.state().armed
        except BaseException:
            gcs.close()
            raise
    try:  # the vehicle is gone (its port closed): link lost, the ground station keeps retrying
        assert wait_until(lambda: not gcs.link_status()["connected"], 5)
        assert "link lost" in gcs.link_status()["message"] and not gcs.state().link_ok
        with running_sitl(f"tcpin:127.0.0.1:{port}") as (sim, server):  # it reboots, disarmed
            assert wait_until(lambda: gcs.link_status()["connected"], 10), gcs.link_status()
            assert wait_until(lambda: not gcs.state().armed, 2)
            assert gcs.arm().accepted and sim.state().armed
    finally:
        gcs.close()
