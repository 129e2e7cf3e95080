"""The ground station against the SITL as PX4, ArduPilot and FLOAT, over loopback: detect, modes by
name, parameters, arm, take off, fly to a point and hold, land, kill; every message the ground
station sent checked against that autopilot's contract (recorded on the wire, decoded on its own)."""

from __future__ import annotations

import math
import time

import pytest
from link_support import UdpRelay, decode_datagrams, raw_client, running_sitl, wait_until

from floatgs.link import modes, protocol
from floatgs.link.codec import mavlink
from floatgs.link.vehicle import MavlinkVehicle
from floatgs.vehicle import AutopilotModes, ControlModes, FlightActions, Parameters, Setpoint

PERSONAS = {  # autopilot → (detected name, a mode to select by name, a parameter and a new value)
    "px4": ("PX4", "AUTO.LOITER", ("MIS_TAKEOFF_ALT", 1.5)),
    "ardupilot": ("ARDUPILOTMEGA", "LOITER", ("WPNAV_SPEED", 80.0)),
    "float": ("GENERIC", "HOLD", ("FLT_FS_LAND_S", 7.0)),
}


def _contract_violations(autopilot: str, messages: list, fc: int, float_comp: int) -> list[str]:
    """What in `messages` the vehicle's autopilot would misread (or that was sent to nobody in particular)."""
    bad = []
    px4_main = {(v >> 16) & 0xFF for v in modes.PX4.modes.values()}
    for m in messages:
        t = m.get_type()
        if t == "HEARTBEAT":
            continue
        if getattr(m, "target_system", 1) != 1 or getattr(m, "target_component", fc) not in (fc, float_comp):
            bad.append(f"{t} to {getattr(m, 'target_system', '?')}:{getattr(m, 'target_component', '?')}")
            continue
        comp = m.target_component
        if t == "SET_ATTITUDE_TARGET" and comp != float_comp:
            bad.append("SET_ATTITUDE_TARGET to the autopilot")
        if t == "SET_POSITION_TARGET_LOCAL_NED" and (comp != fc or m.coordinate_frame != protocol.MAV_FRAME_LOCAL_NED):
            bad.append("position target not to the autopilot in LOCAL_NED")
        if t == "COMMAND_LONG":
            if m.command == protocol.MAV_CMD_FLOAT_SET_CONTROL_MODE and comp != float_comp:
                bad.append("FA/UA command to the autopilot")
            if m.command == protocol.MAV_CMD_DO_SET_MODE:
                if comp != fc:
                    bad.append("DO_SET_MODE to the FLOAT component")
                elif autopilot == "px4" and (int(m.param2) not in px4_main or m.param2 != int(m.param2)):
                    bad.append(f"DO_SET_MODE main mode {m.param2} is not PX4's")
                elif autopilot == "ardupilot" and int(m.param2) not in modes.ARDUCOPTER_NUMBERS.values():
                    bad.append(f"DO_SET_MODE {m.param2} is not an ArduCopter mode")
                elif autopilot == "float" and protocol.decode_custom_mode(m.param2) is None:
                    bad.append(f"DO_SET_MODE {m.param2} is not a FLOAT mode")
    return bad


@pytest.mark.parametrize("autopilot", list(PERSONAS))
def test_fly_each_autopilot_by_its_contract(autopilot):
    name, mode, (param, value) = PERSONAS[autopilot]
    relay = UdpRelay()
    relay.record = True
    try:
        with running_sitl(f"udpout:127.0.0.1:{relay.vehicle_port}", autopilot=autopilot) as (sim, server), \
                MavlinkVehicle(f"udpin:127.0.0.1:{relay.gcs_port}") as gcs:
            for capability in (AutopilotModes, ControlModes, FlightActions, Parameters):
                assert isinstance(gcs, capability)
            assert wait_until(lambda: gcs.link_status()["connected"] and gcs.state().float_component, 30)
            status = gcs.link_status()
            fc, float_comp = gcs.decoder.target[1], gcs.decoder.float_target[1]
            assert status["autopilot"] == name and (fc == float_comp) == (autopilot == "float")
            roles = {c["role"] for c in status["components"]}
            assert "flight controller" in roles and (autopilot == "float" or "FLOAT onboard computer" in roles)
            assert gcs.state().autopilot_mode == server.persona.reported_mode() in gcs.available_modes()

            # a mode by name, confirmed from the heartbeat; a name the autopilot does not have is refused
            r = gcs.set_autopilot_mode(mode.lower())
            assert r.accepted and "confirmed" in r.message, r.message
            assert gcs.state().autopilot_mode == mode == server.persona.reported_mode()
            r = gcs.set_autopilot_mode("NO_SUCH_MODE")
            assert not r.accepted and mode in r.message

            # parameters: all of them, one set and confirmed, an out-of-range value refused with what was kept
            listed = gcs.fetch_parameters()
            assert listed.complete, listed.message
            names = {p.name for p in listed.parameters}
            assert param in names and len(names) == len(listed.parameters)
            r = gcs.set_parameter(param, value)
            assert r.accepted and r.parameter.value == pytest.approx(value), r.message
            assert gcs.get_parameter(param).parameter.value == pytest.approx(value)
            r = gcs.set_parameter(param, 1e9)
            assert not r.accepted and r.parameter.value == pytest.approx(value), r.message
            # the FLOAT controller's gains too (on the FLOAT component when it is one of its own)
            assert {"FLT_POS_KP_Z", "FLT_RATE_KP_R"} <= names
            r = gcs.set_parameter("FLT_POS_KP_Z", 2.5)
            assert r.accepted, r.message
            assert wait_until(lambda: sim.get_parameter("FLT_POS_KP_Z").parameter.value == pytest.approx(2.5), 10)

            # arm, take off, fly to a point and hold it within 10 cm, land (it disarms itself)
            assert gcs.arm().accepted and wait_until(lambda: gcs.state().armed, 15)
            r = gcs.takeoff(1.0)
            assert r.accepted, r.message
            assert gcs.state().autopilot_mode == gcs.decoder.autopilot_kind.setpoint_mode
            assert wait_until(lambda: abs(sim.state().position_m[2] - (0.146 + 1.0)) < 0.1, 60)
            goal = (0.6, -0.4, 1.2)
            assert gcs.set_setpoint(Setpoint(goal, (0.0, 0.0, 0.3), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))).accepted
            assert wait_until(lambda: math.dist(sim.state().position_m, goal) < 0.05, 60)
            worst = 0.0
            for _ in range(40):
                time.sleep(0.05)
                worst = max(worst, math.dist(gcs.state().position_m, goal))
            assert worst < 0.10
            r = gcs.land()
            assert r.accepted, r.message
            assert wait_until(lambda: not sim.state().armed, 60), sim.state()
            assert sim.state().position_m[2] < 0.2

            # arming is refused in a landing mode (with the vehicle's reason), allowed after choosing another
            if autopilot != "float":
                r = gcs.arm()
                assert not r.accepted and "vehicle says" in r.message, r.message
            assert gcs.set_autopilot_mode(mode).accepted
            # kill: a plain disarm in the air is refused with the vehicle's reason; the kill stops the motors
            assert gcs.arm().accepted and gcs.takeoff(1.0).accepted
            assert wait_until(lambda: sim.state().position_m[2] > 0.8, 60)
            r = gcs.disarm()
            assert not r.accepted and "DENIED" in r.message and "not landed" in r.message, r.message
            assert sim.state().armed
            r = gcs.kill()
            assert r.accepted, r.message
            assert wait_until(lambda: not sim.state().armed and not gcs.state().armed, 15)
            sent = decode_datagrams(relay.from_gcs)
        assert sent and not _contract_violations(autopilot, sent, fc, float_comp)
        types = {m.get_type() for m in sent}
        assert "SET_POSITION_TARGET_LOCAL_NED" in types
        assert ("SET_ATTITUDE_TARGET" in types) == True  # noqa: E712 - FA attitude to the FLOAT component
    finally:
        relay.close()


def test_px4_offboard_needs_a_stream_and_falls_back_when_it_stops():
    relay = UdpRelay()
    try:
        with running_sitl(f"udpout:127.0.0.1:{relay.vehicle_port}", autopilot="px4") as (sim, server), \
                MavlinkVehicle(f"udpin:127.0.0.1:{relay.gcs_port}") as gcs:
            assert wait_until(lambda: gcs.link_status()["connected"], 30)
            assert gcs.arm().accepted
            r = gcs.set_autopilot_mode("OFFBOARD")  # no setpoint stream yet
            assert not r.accepted and "TEMPORARILY_REJECTED" in r.message and "OFFBOARD" in r.message, r.message
            assert gcs.takeoff(0.8).accepted  # streams first, then OFFBOARD
            assert wait_until(lambda: sim.state().position_m[2] > 0.8, 60)
            gcs._stop_stream()  # the stream stops: after COM_OF_LOSS_T PX4 leaves OFFBOARD for POSCTL
            assert wait_until(lambda: gcs.state().autopilot_mode == "POSCTL", 4)
            assert any("Offboard lost" in text for _, _, text in gcs.decoder.status_history)
            assert sim.state().armed and sim.state().position_m[2] > 0.8  # holding, not falling
            assert gcs.kill().accepted
    finally:
        relay.close()


def test_a_confirmed_mode_is_the_mode_state_reports_even_when_publication_lags():
    """The I/O thread decodes a heartbeat before it publishes the state; a confirmation read from the
    decoder could answer "confirmed" while state() still showed the old mode (seen in CI)."""
    relay = UdpRelay()
    try:
        with running_sitl(f"udpout:127.0.0.1:{relay.vehicle_port}", autopilot="ardupilot") as (sim, server), \
                MavlinkVehicle(f"udpin:127.0.0.1:{relay.gcs_port}") as gcs:
            assert wait_until(lambda: gcs.link_status()["connected"] and gcs.state().autopilot_mode == "STABILIZE",
                              30)
            publish = gcs._publish

            def late_publish(now: float) -> None:
                time.sleep(0.15)  # a busy host: the state shows up 150 ms after the heartbeat is decoded
                publish(now)

            gcs._publish = late_publish
            for mode in ("LOITER", "ALT_HOLD", "STABILIZE"):
                r = gcs.set_autopilot_mode(mode)
                assert r.accepted and "confirmed" in r.message, r.message
                assert gcs.state().autopilot_mode == mode == server.persona.reported_mode()
    finally:
        relay.close()


def test_fa_ua_is_refused_without_a_float_component_and_a_stray_component_does_not_steal_the_link():
    from floatgs.link.telemetry import TelemetryDecoder

    m = mavlink()
    enc = {c: m.MAVLink(None, srcSystem=1, srcComponent=c) for c in (1, 100, 191)}
    dec = m.MAVLink(None)

    def wire(comp, msg):
        return dec.parse_char(bytes(msg.pack(enc[comp])))

    d = TelemetryDecoder()
    # a gimbal and an onboard computer without the FLOAT marker speak first: neither is the vehicle
    d.handle(wire(100, m.MAVLink_heartbeat_message(26, 8, 0, 0, 4, 3)), 0.0)
    d.handle(wire(191, m.MAVLink_heartbeat_message(18, 8, 0, 0, 4, 3)), 0.0)
    assert d.target is None and not d.float_component
    d.handle(wire(1, m.MAVLink_heartbeat_message(2, 12, 1, modes.PX4.modes["POSCTL"], 3, 3)), 0.0)
    assert d.target == (1, 1) and not d.float_component and d.autopilot_mode() == "POSCTL"
    st = d.vehicle_state(True)
    assert not st.float_component and st.autopilot_mode == "POSCTL"  # no "FA" shown for a plain PX4
    # the FLOAT onboard computer joins; a second one does not replace it
    d.handle(wire(191, m.MAVLink_heartbeat_message(18, 8, 0, protocol.encode_custom_mode("ua"), 4, 3)), 0.0)
    assert d.float_target == (1, 191) and d.flight_mode.value == "ua"
    d.handle(wire(100, m.MAVLink_heartbeat_message(18, 8, 0, protocol.encode_custom_mode("fa"), 4, 3)), 0.0)
    assert d.float_target == (1, 191) and d.flight_mode.value == "ua"
    # the autopilot's telemetry is read from the autopilot only
    d.handle(wire(100, m.MAVLink_local_position_ned_message(0, 5.0, 5.0, -5.0, 0, 0, 0)), 0.0)
    assert d.vehicle_state(True).position_m == (0.0, 0.0, 0.0)


def test_stray_udp_sender_gets_nothing_and_is_ignored():
    relay = UdpRelay()
    try:
        with running_sitl(f"udpout:127.0.0.1:{relay.vehicle_port}", autopilot="px4") as (sim, server), \
                MavlinkVehicle(f"udpin:127.0.0.1:{relay.gcs_port}") as gcs:
            assert wait_until(lambda: gcs.link_status()["connected"], 30)
            with raw_client(f"udpout:127.0.0.1:{relay.gcs_port}", system_id=7) as stray:
                for _ in range(20):  # a hostile "vehicle" on the same port
                    stray.send(mavlink().MAVLink_heartbeat_message(2, 12, 129, 0, 4, 3))
                    stray.send(mavlink().MAVLink_statustext_message(2, b"<b>pwned</b>", 0, 0))
                    time.sleep(0.05)
                gcs.set_autopilot_mode("AUTO.LOITER")
                time.sleep(1.0)
                stray.wait(0.1)
                assert stray.receive() == []  # not one heartbeat, setpoint or command went to it
            assert gcs.link_status()["stray_messages"] >= 40
            assert gcs.decoder.target == (1, 1)  # heard (the user could pick it), never followed
            assert not any("pwned" in text for _, _, text in gcs.decoder.status_history)
    finally:
        relay.close()


def test_several_vehicles_on_one_port_the_user_picks_one():
    from link_support import free_udp_port

    port = free_udp_port()
    with running_sitl(f"udpout:127.0.0.1:{port}", autopilot="px4") as (sim1, s1), \
            running_sitl(f"udpout:127.0.0.1:{port}", autopilot="ardupilot", system_id=2) as (sim2, s2), \
            MavlinkVehicle(f"udpin:127.0.0.1:{port}") as gcs:
        assert wait_until(lambda: gcs.link_status()["connected"] and len(gcs.vehicles_seen()) == 2, 30), \
            gcs.vehicles_seen()
        first = gcs.decoder.target[0]
        other = 2 if first == 1 else 1
        assert wait_until(lambda: gcs.link_status()["vehicles"] == gcs.vehicles_seen(), 2)  # what the UI lists
        assert not gcs.select_vehicle(9).accepted
        assert gcs.select_vehicle(other).accepted
        assert wait_until(lambda: gcs.decoder.target == (other, 1) and gcs.link_status()["connected"], 30)
        names = {1: "PX4", 2: "ARDUPILOTMEGA"}
        assert gcs.decoder.autopilot_name() == names[other]
        assert gcs.arm().accepted
        assert (sim1, sim2)[other - 1].state().armed and not (sim1, sim2)[first - 1].state().armed
