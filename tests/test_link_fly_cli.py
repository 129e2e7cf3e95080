"""`floatgs fly` and `floatgs params` against the SITL personas, through the UI's vehicle code;
SET_MESSAGE_INTERVAL changes what the SITL streams."""

from __future__ import annotations

import json
import math
import time

import pytest
from link_support import free_udp_port, raw_client, running_sitl, wait_until

from floatgs.cli import main
from floatgs.link import protocol
from floatgs.link.codec import mavlink


def _last_json(capsys):
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_fly_takes_off_goes_holds_and_lands(autopilot, capsys):
    port = free_udp_port()
    with running_sitl(f"udpout:127.0.0.1:{port}", autopilot=autopilot) as (sim, server):
        code = main(["fly", f"udpin:127.0.0.1:{port}", "--takeoff", "1.0", "--goto", "0.5,-0.3,1.2",
                     "--hold", "2", "--land", "--timeout", "120", "--json"])  # a generous step deadline
        out = _last_json(capsys)
        assert code == 0 and out["ok"], out
        steps = [s["step"] for s in out["steps"]]
        assert steps == ["arm", "takeoff", "climb", "goto", "follow", "arrive", "hold", "land", "landed"]
        hold = next(s for s in out["steps"] if s["step"] == "hold")
        # the hold starts at arrival (within 10 cm, not yet settled): held if it never strayed farther
        assert hold["ok"] and hold["max_error_m"] <= 0.10, hold  # the figure rounded to 0.1 mm
        assert out["armed"] is False and out["position_m"][2] < 0.25
        assert math.hypot(out["position_m"][0] - 0.5, out["position_m"][1] + 0.3) < 0.15
        assert not sim.state().armed


def test_fly_reports_a_failed_step_and_bad_arguments(capsys):
    assert main(["fly", "udpin:127.0.0.1:9", "--goto", "1,2"]) == 2
    assert "--goto" in capsys.readouterr().err
    port = free_udp_port()
    with running_sitl(f"udpout:127.0.0.1:{port}", autopilot="px4") as (sim, server):
        code = main(["fly", f"udpin:127.0.0.1:{port}", "--land", "--json"])  # disarmed: nothing to land
        out = _last_json(capsys)
        assert code == 1 and not out["ok"] and out["steps"][0]["step"] == "land"
        assert "disarmed" in out["steps"][0]["message"]


def test_params_list_get_and_set_confirmed(capsys):
    port = free_udp_port()
    with running_sitl(f"udpout:127.0.0.1:{port}", autopilot="px4") as (sim, server):
        url = f"udpin:127.0.0.1:{port}"
        assert main(["params", url, "--json"]) == 0
        listed = _last_json(capsys)
        assert listed["ok"] and listed["count"] == len(listed["parameters"])
        assert "COM_OBL_RC_ACT" in listed["parameters"]
        assert main(["params", url, "--set", "COM_OBL_RC_ACT=4", "--json"]) == 0  # an integer, bytewise for PX4
        assert _last_json(capsys)["value"] == 4 and server.persona.offboard_loss_action == 4
        assert main(["params", url, "--get", "COM_OBL_RC_ACT", "--json"]) == 0
        assert _last_json(capsys)["value"] == 4
        assert main(["params", url, "--set", "COM_OBL_RC_ACT=9", "--json"]) == 1  # out of range: refused
        out = _last_json(capsys)
        assert "kept 4" in out["message"] and server.persona.offboard_loss_action == 4
    assert main(["params", "udpin:127.0.0.1:9", "--set", "X"]) == 2
    assert "NAME=VALUE" in capsys.readouterr().err


def test_set_message_interval_changes_the_stream():
    mav = mavlink()
    port = free_udp_port()
    with running_sitl(f"udpin:127.0.0.1:{port}", autopilot="px4") as (sim, server), \
            raw_client(f"udpout:127.0.0.1:{port}") as ep:
        ep.send(mav.MAVLink_heartbeat_message(protocol.MAV_TYPE_GCS, protocol.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3))
        ep.send(mav.MAVLink_command_long_message(1, 1, protocol.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                                 32.0, 1e6 / 5.0, 0, 0, 0, 0, 0))  # LOCAL_POSITION_NED at 5 Hz
        ep.send(mav.MAVLink_command_long_message(1, 1, protocol.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                                 9999.0, 1e5, 0, 0, 0, 0, 0))  # a message it does not send
        acks, count = [], 0
        time.sleep(0.5)
        ep.receive()
        t0 = time.monotonic()
        while time.monotonic() - t0 < 2.0:
            ep.wait(0.05)
            for m in ep.receive():
                count += m.get_type() == "LOCAL_POSITION_NED"
                if m.get_type() == "COMMAND_ACK":
                    acks.append(m.result)
        assert 6 <= count <= 14, count  # 5 Hz over 2 s (was 50 Hz)
        assert wait_until(lambda: (protocol.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAV_RESULT_DENIED) in server.commands, 1)


def test_cli_sitl_as_px4_shows_both_components_to_connect():
    import subprocess
    import sys

    port = free_udp_port()
    sitl = subprocess.Popen([sys.executable, "-m", "floatgs.cli", "sitl", "--autopilot", "px4", "--connect",
                             f"udpout:127.0.0.1:{port}", "--seconds", "30"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        assert "as px4" in sitl.stderr.readline() + sitl.stderr.readline()
        out = subprocess.run([sys.executable, "-m", "floatgs.cli", "connect", f"udpin:127.0.0.1:{port}",
                              "--seconds", "2.5", "--json", "--no-tlog"], capture_output=True, text=True, timeout=60)
        report = json.loads(out.stdout.strip().splitlines()[-1])
    finally:
        sitl.terminate()
        sitl.wait(timeout=10)
    assert out.returncode == 0 and report["autopilot"] == "PX4" and report["autopilot_mode"] == "POSCTL"
    assert report["float_component"] and report["float_component_id"] == 191
    assert [c["role"] for c in report["components"]] == ["flight controller", "FLOAT onboard computer"]
    assert "OFFBOARD" in report["available_modes"]
    with pytest.raises(SystemExit):  # argparse names the choices
        main(["sitl", "--autopilot", "inav", "--seconds", "1"])
