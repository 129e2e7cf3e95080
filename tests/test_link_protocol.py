"""The SITL's side of the contract, driven packet by packet; the CLI; the .tlog."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest
from link_support import free_udp_port, raw_client, running_sitl, wait_until

from floatgs.cli import main
from floatgs.link import protocol
from floatgs.link.codec import mavlink, mavutil
from floatgs.scene import load_scene


def _acks(ep, timeout_s=1.5):
    out = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ep.wait(0.05)
        out += [m for m in ep.receive() if m.get_type() == "COMMAND_ACK"]
        if out:
            break
    return out


def _command(ep, command, *params):
    p = list(params) + [0.0] * (7 - len(params))
    ep.send(mavlink().MAVLink_command_long_message(1, 1, command, 0, *p))
    acks = _acks(ep)
    assert acks, f"no COMMAND_ACK for command {command}"
    assert acks[-1].command == command
    return acks[-1].result


def test_commands_setpoints_and_telemetry_rates():
    mav = mavlink()
    port = free_udp_port()
    with running_sitl(f"udpin:127.0.0.1:{port}") as (sim, server), raw_client(f"udpout:127.0.0.1:{port}") as ep:
        ep.send(mav.MAVLink_heartbeat_message(protocol.MAV_TYPE_GCS, protocol.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3))
        # unknown commands, bad arguments
        assert _command(ep, 31000, 1.0) == mav.MAV_RESULT_UNSUPPORTED
        assert _command(ep, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 2.0) == mav.MAV_RESULT_UNSUPPORTED
        assert _command(ep, protocol.MAV_CMD_COMPONENT_ARM_DISARM, 2.0) == mav.MAV_RESULT_DENIED
        assert _command(ep, protocol.MAV_CMD_DO_SET_MODE, 1.0, 0x460007) == mav.MAV_RESULT_DENIED
        assert _command(ep, protocol.MAV_CMD_DO_SET_MODE, 0.0, 0x460002) == mav.MAV_RESULT_DENIED  # no custom flag
        assert _command(ep, protocol.MAV_CMD_DO_SET_MODE, 1.0, float("nan")) == mav.MAV_RESULT_DENIED
        assert not sim.state().armed and sim.state().mode.value == "fa"

        # setpoints while disarmed are ignored
        ignored = server.setpoints.ignored
        ep.send(mav.MAVLink_set_position_target_local_ned_message(
            0, 1, 1, protocol.MAV_FRAME_LOCAL_NED, protocol.POSITION_TYPE_MASK, 0, 0, -1.0, 0, 0, 0, 0, 0, 0, 0, 0))
        assert wait_until(lambda: server.setpoints.ignored > ignored, 1)
        assert server.setpoints.received == 0

        # the bare control code a user may type in a generic ground station sets UA
        assert _command(ep, protocol.MAV_CMD_DO_SET_MODE, 1.0, 2.0) == mav.MAV_RESULT_ACCEPTED
        assert wait_until(lambda: sim.state().mode.value == "ua", 1)

        # armed: a LOCAL_NED setpoint is flown; other frames and other systems' setpoints are not
        assert _command(ep, protocol.MAV_CMD_COMPONENT_ARM_DISARM, 1.0) == mav.MAV_RESULT_ACCEPTED
        assert wait_until(lambda: sim.state().armed, 1)
        ignored = server.setpoints.ignored
        ep.send(mav.MAVLink_set_position_target_local_ned_message(
            0, 1, 1, 8, protocol.POSITION_TYPE_MASK, 0, 0, -1.0, 0, 0, 0, 0, 0, 0, 0, 0))  # BODY_NED
        assert wait_until(lambda: server.setpoints.ignored > ignored, 1)
        ep.send(mav.MAVLink_set_position_target_local_ned_message(
            0, 7, 1, protocol.MAV_FRAME_LOCAL_NED, protocol.POSITION_TYPE_MASK, 0, 0, -1.0, 0, 0, 0, 0, 0, 0, 0, 0))
        ep.send(mav.MAVLink_set_position_target_local_ned_message(
            0, 1, 1, protocol.MAV_FRAME_LOCAL_NED, protocol.POSITION_TYPE_MASK, 0.2, 0.1, -0.5, 0, 0, 0, 0, 0, 0,
            0, 0))
        assert wait_until(lambda: server.setpoints.received == 1, 1)
        assert wait_until(lambda: sim.state().position_m[2] > 0.4, 4)
        x, y, _ = sim.state().position_m
        assert x > 0.05 and y > 0.1  # north 0.2 → ENU y; east 0.1 → ENU x

        # telemetry, in the vehicle's clock: attitude and position streaming, the rest present
        stamps: dict[str, list[float]] = {}
        deadline = time.monotonic() + 2.5
        while time.monotonic() < deadline:
            ep.wait(0.02)
            for m in ep.receive():
                t = getattr(m, "time_boot_ms", None)
                stamps.setdefault(m.get_type(), []).append(t if t is not None else 0)
        # nominal 50 Hz both; the SITL keeps its grid through jitter but restarts it after a stall of three
        # periods, which a host at load 10-20 causes: the bound checks the stream runs at its rate's order
        # (≥ 33 Hz), not how fast the host is
        for mtype, max_gap_ms in (("ATTITUDE_QUATERNION", 30.0), ("LOCAL_POSITION_NED", 30.0)):
            t = stamps[mtype]
            mean_gap_ms = (t[-1] - t[0]) / (len(t) - 1)  # vehicle time per message
            assert mean_gap_ms <= max_gap_ms, (mtype, mean_gap_ms)
        for mtype in ("HEARTBEAT", "SERVO_OUTPUT_RAW", "ACTUATOR_OUTPUT_STATUS", "BATTERY_STATUS", "SYS_STATUS",
                      "ATTITUDE", "POSITION_TARGET_LOCAL_NED", "ATTITUDE_TARGET", "NAMED_VALUE_FLOAT",
                      "NAMED_VALUE_INT"):
            assert mtype in stamps, mtype
        # in the air a plain disarm is refused, with the reason; the forced one (21196) stops the motors
        assert _command(ep, protocol.MAV_CMD_COMPONENT_ARM_DISARM, 0.0) == mav.MAV_RESULT_DENIED
        assert sim.state().armed
        assert _command(ep, protocol.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, 21196.0) == mav.MAV_RESULT_ACCEPTED
        assert wait_until(lambda: not sim.state().armed, 1)


def test_cli_sitl_and_connect_with_tlog(tmp_path):
    port = free_udp_port()
    sitl = subprocess.Popen([sys.executable, "-m", "floatgs.cli", "sitl", "--connect", f"udpout:127.0.0.1:{port}",
                             "--scene", "gap", "--seconds", "20", "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    start = load_scene("gap").start_position_m
    try:
        assert "Ctrl-C to stop" in sitl.stderr.readline() + sitl.stderr.readline()  # built and serving (slow
        #                                                                          on a loaded machine)
        out = subprocess.run([sys.executable, "-m", "floatgs.cli", "connect", f"udpin:127.0.0.1:{port}",
                              "--seconds", "3", "--json", "--tlog-dir", str(tmp_path)],
                             capture_output=True, text=True, timeout=60)
        assert out.returncode == 0, out.stderr
        report = json.loads(out.stdout.strip().splitlines()[-1])
        assert report["vehicle_detected"] and report["autopilot"] == "GENERIC"
        assert report["vehicle_type"] == "COAXIAL" and report["mode"] == "fa" and report["armed"] is False
        assert report["message_rates_hz"]["ATTITUDE_QUATERNION"] > 30
        assert report["position_enu_m"][:2] == pytest.approx(start[:2], abs=0.02)  # at the scene's start
        assert report["battery_v"] > 14
        tlog = report["tlog"]
    finally:
        sitl.terminate()
        sitl.wait(timeout=10)
    # the session's .tlog is what pymavlink reads: both directions, timestamped
    dump = subprocess.run(["mavlogdump.py", "--types", "HEARTBEAT,ATTITUDE_QUATERNION", tlog],
                          capture_output=True, text=True, timeout=60)
    assert dump.returncode == 0, dump.stderr
    assert dump.stdout.count("ATTITUDE_QUATERNION") > 20 and "HEARTBEAT {type : 3, autopilot : 0" in dump.stdout
    log = mavutil.mavlink_connection(tlog)
    sources = set()
    while (m := log.recv_match(type="HEARTBEAT")) is not None:
        sources.add(m.get_srcSystem())
    assert sources == {1, 255}  # the vehicle's heartbeats and ours


def test_cli_rejects_bad_arguments(capsys):
    assert main(["sitl", "--connect", "bogus"]) == 2
    assert "url" in capsys.readouterr().err
    assert main(["sitl", "--failsafe-land-s", "-1"]) == 2
    assert "--failsafe-land-s" in capsys.readouterr().err
    assert main(["connect", "udpin:127.0.0.1:1", "--seconds", "0"]) == 2
    assert "--seconds" in capsys.readouterr().err
