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
            # time_remaining 245 s, charge_state 2 (LOW)
            ep.send(mav.MAVLink_battery_status_message(0, 1, 1, 32767, [4000] * 3 + [65535] * 7, 500, 100, -1, 80,
                                                       245, 2))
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
        assert st.power_w == pytest.approx(12.0 * 5.0)  # 3 cells of 4 V, current_battery 500 cA
        assert st.battery_time_s == 245.0 and st.battery_level == "low"  # BATTERY_STATUS's extensions
        assert st.actuators.f1_n == 0.0  # actuator layout is FLOAT-only


def test_lossy_link_reports_loss_and_commands_still_get_through():
    relay = UdpRelay()
    relay.drop_every = 10  # every 10th datagram, both ways
    try:
        with running_sitl(f"udpout:127.0.0.1:{relay.vehicle_port}") as (sim, server), \
                MavlinkVehicle(f"udpin:127.0.0.1:{relay.gcs_port}", command_retries=6) as gcs:
            # ~1 s when idle; once in a full CI run it took over 5 s (the status says why, if ever again)
            assert wait_until(lambda: gcs.link_status()["connected"], 10), gcs.link_status()
            assert wait_until(lambda: 5.0 < gcs.link_status()["packet_loss_pct"] < 15.0, 4), gcs.link_status()
            results = [gcs.set_control_mode("ua"), gcs.arm(), gcs.disarm(), gcs.set_control_mode("fa")]
            assert all(r.accepted for r in results), results
            assert not sim.state().armed and sim.state().mode is FlightMode.FULLY_ACTUATED
    finally:
        relay.close()


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_loss_is_counted_by_each_components_own_sequence(autopilot):
    """Two components on the vehicle (flight controller 1:1, FLOAT computer 1:191), each numbering its own
    packets as separate processes do: loopback reads 0 % loss, a relay dropping every 10th datagram ~10 %."""
    relay = UdpRelay()
    try:
        with running_sitl(f"udpout:127.0.0.1:{relay.vehicle_port}", autopilot=autopilot), \
                MavlinkVehicle(f"udpin:127.0.0.1:{relay.gcs_port}") as gcs:
            assert wait_until(lambda: gcs.link_status()["connected"] and gcs.state().float_component, 15)
            time.sleep(2.0)  # a window of the loss meter's own
            lossless = gcs.link_status()["packet_loss_pct"]
            relay.drop_every = 10
            assert wait_until(lambda: 5.0 < gcs.link_status()["packet_loss_pct"] < 15.0, 8), gcs.link_status()
        assert lossless == 0.0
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


def test_setpoint_stream_on_the_wire():
    """What the ground station sends, read by a bare endpoint playing an armed FLOAT."""
    from floatgs.control.so3 import quat_to_rpy
    from floatgs.link import frames, protocol
    from floatgs.vehicle import Setpoint

    mav = mavlink()
    port = free_udp_port()
    armed_fa = (mav.MAV_TYPE_COAXIAL, 0, 1 | 8 | 128, protocol.encode_custom_mode("fa"), 4, 3)
    with MavlinkVehicle(f"udpin:127.0.0.1:{port}") as gcs, raw_client(f"udpout:127.0.0.1:{port}", system_id=1) as ep:
        def pump(seconds, heartbeat=armed_fa, until=None):
            got, deadline, next_hb = [], time.monotonic() + seconds, 0.0
            while time.monotonic() < deadline and not (until and until()):
                if heartbeat is not None and time.monotonic() >= next_hb:
                    ep.send(mav.MAVLink_heartbeat_message(*heartbeat))
                    next_hb = time.monotonic() + 0.5
                ep.wait(0.02)
                got += ep.receive()
            return got

        pump(5.0, until=lambda: gcs.link_status()["connected"] and gcs.state().armed)
        assert gcs.link_status()["connected"] and gcs.state().armed
        assert gcs.set_setpoint(Setpoint((1.0, 2.0, 3.0), (0.1, -0.2, 0.3))).accepted
        msgs = pump(1.5)
        stream = [m for m in msgs if m.get_type().startswith("SET_")]
        # each tick sends the pair position then attitude; the window may cut a pair at either end
        if stream and stream[0].get_type() == "SET_ATTITUDE_TARGET":
            stream = stream[1:]
        if stream and stream[-1].get_type() == "SET_POSITION_TARGET_LOCAL_NED":
            stream = stream[:-1]
        pos, att = stream[0::2], stream[1::2]
        assert {m.get_type() for m in pos} == {"SET_POSITION_TARGET_LOCAL_NED"}
        assert {m.get_type() for m in att} == {"SET_ATTITUDE_TARGET"}
        assert len(pos) == len(att) >= 20
        assert all(p.time_boot_ms == a.time_boot_ms for p, a in zip(pos, att, strict=True))  # one tick, one pair
        p = pos[-1]
        assert (p.target_system, p.target_component, p.coordinate_frame, p.type_mask) == (1, 1, 1, 2552)
        assert (p.x, p.y, p.z) == pytest.approx((2.0, 1.0, -3.0)) and p.yaw == pytest.approx(math.pi / 2 - 0.3)
        a = att[-1]
        assert a.type_mask == 71
        assert quat_to_rpy(frames.quat_ned_frd_to_enu_flu(tuple(a.q))) == pytest.approx((0.1, -0.2, 0.3), abs=1e-6)
        stamps = [m.time_boot_ms for m in pos]
        assert 40.0 <= (stamps[-1] - stamps[0]) / (len(stamps) - 1) <= 60.0  # 20 Hz, on the sender's clock

        # the vehicle reports disarmed: the stream stops at once
        msgs = pump(1.0, heartbeat=(armed_fa[0], 0, 1 | 8, armed_fa[3], 3, 3))
        late = [m for m in msgs[len(msgs) // 2:] if m.get_type().startswith("SET_")]
        assert not gcs.state().armed and not late
        # armed again, a new setpoint streams; then the vehicle goes silent: link lost, the stream stops
        pump(3.0, until=lambda: gcs.state().armed)
        assert gcs.set_setpoint(Setpoint((0.0, 0.0, 1.0))).accepted
        assert any(m.get_type() == "SET_POSITION_TARGET_LOCAL_NED" for m in pump(0.5))
        msgs = pump(3.0, heartbeat=None)
        assert not gcs.link_status()["connected"]
        tail = [m for m in msgs if m.get_type().startswith("SET_")]
        assert len(tail) <= 2 * 20 * 2.1  # at most what was streamed before the 2 s timeout
        assert not any(m.get_type().startswith("SET_") for m in pump(0.5, heartbeat=None))


def test_state_and_link_status_agree_the_moment_the_link_is_lost():
    """The loss is one update: no window in which link_status() says lost and state() still says live."""
    relay = UdpRelay()
    try:
        with running_sitl(f"udpout:127.0.0.1:{relay.vehicle_port}"), \
                MavlinkVehicle(f"udpin:127.0.0.1:{relay.gcs_port}") as gcs:
            assert wait_until(lambda: gcs.link_status()["connected"] and gcs.state().link_ok, 5)
            # freeze the published telemetry (still counted as fresh) so only the loss itself can update state()
            gcs._publish = lambda now: setattr(gcs, "_published_s", time.monotonic())
            relay.cut = True
            assert wait_until(lambda: not gcs.link_status()["connected"], 4)
            state = gcs.state()
            assert not state.link_ok and "link lost" in state.status_text
    finally:
        relay.close()
