"""The vehicle side defends itself and the failsafe never depends on I/O: unwritable tlogs, dead link
threads, a flipping attitude setpoint, a signed command replayed across a restart, an empty passphrase,
a read-only tlog folder."""

from __future__ import annotations

import json
import math
import os
import resource
import subprocess
import sys
import threading
import time

import pytest
from link_support import free_udp_port, raw_client, running_sitl, wait_until

from floatgs.cli import main
from floatgs.control.so3 import rpy_to_quat
from floatgs.link import frames, protocol
from floatgs.link.codec import mavlink
from floatgs.link.signing import key_from_passphrase
from floatgs.link.tlog import TlogWriter
from floatgs.link.vehicle import MavlinkVehicle
from floatgs.vehicle import Setpoint

PASS = "correct horse battery staple"


def _fly_to(gcs, sim, z=0.8):
    assert wait_until(lambda: gcs.link_status()["connected"], 8)
    assert gcs.arm().accepted
    assert gcs.set_setpoint(Setpoint((0.0, 0.0, z))).accepted
    assert wait_until(lambda: abs(sim.state().position_m[2] - z) < 0.05, 10)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_full_disk_tlogs_are_dropped_and_the_failsafe_still_lands_both_sides():
    port = free_udp_port()
    with running_sitl(f"udpin:127.0.0.1:{port}", tlog_path="/dev/full", failsafe_land_s=0.5) as (sim, server):
        with MavlinkVehicle(f"udpout:127.0.0.1:{port}", link_timeout_s=1.0) as gcs:
            gcs_ep = None
            assert wait_until(lambda: gcs._endpoint is not None, 3)
            gcs_ep = gcs._endpoint
            gcs_ep.tlog = TlogWriter("/dev/full")  # the ground station's log hits a full disk too
            _fly_to(gcs, sim)
            assert wait_until(lambda: "stopped" in gcs.link_status()["tlog_warning"], 3)
            assert "stopped" in server.endpoint.tlog.error  # the vehicle's log gave up, its link did not
            assert server.link_alive and gcs.state().link_ok
            sim_alive = gcs._thread.is_alive()
        assert sim_alive
        # the ground station is gone: the vehicle holds, lands and disarms on its own
        assert wait_until(lambda: server.failsafe.triggered == 1, 4)
        assert wait_until(lambda: not sim.state().armed, 12)
        assert sim.state().position_m[2] < 0.2


def test_a_file_size_limit_only_stops_the_log(tmp_path):
    path = tmp_path / "big.tlog"
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (4096, hard))
    try:
        w = TlogWriter(path)
        w.FLUSH_EVERY_S = 0.0
        for _ in range(500):
            w.write(b"\xfd" + bytes(40))  # ~25 kB: past the limit
        w.close()
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
    assert "stopped" in w.error and path.stat().st_size <= 4096


def test_a_dead_link_thread_reads_as_lost_on_the_ground_and_triggers_the_failsafe_on_the_vehicle():
    port = free_udp_port()
    with running_sitl(f"udpin:127.0.0.1:{port}", failsafe_land_s=0.5) as (sim, server):
        with MavlinkVehicle(f"udpout:127.0.0.1:{port}") as gcs:
            _fly_to(gcs, sim)

            def boom(*_a, **_k):
                raise RuntimeError("injected I/O fault")

            gcs._publish = boom  # the ground station's I/O thread fails at every status publish from now on
            assert wait_until(lambda: not gcs.state().link_ok, 4)  # stale telemetry is not shown as live
            assert not gcs.link_status()["connected"] and "injected I/O fault" in gcs.state().status_text
            assert not gcs.set_setpoint(Setpoint((0.0, 0.0, 1.0))).accepted
            gcs._stop.set()
            gcs._thread.join(3)
            gcs._stop.clear()
            gcs._run = boom
            gcs._thread = threading.Thread(target=gcs._run_guarded, daemon=True)  # now a thread that dies outright
            gcs._thread.start()
            gcs._thread.join(3)
            assert not gcs.state().link_ok and "thread stopped" in gcs.link_status()["message"]
            server.endpoint.receive = boom  # and now the vehicle's link thread dies as well
            assert wait_until(lambda: not server.link_alive, 3)
            assert "injected" in server.link_error
            # the failsafe thread runs on: hold, then land and disarm
            assert wait_until(lambda: server.failsafe.triggered == 1, 4)
            assert wait_until(lambda: not sim.state().armed, 12)


def test_a_flipping_attitude_setpoint_is_clamped_and_a_flip_disarms():
    port = free_udp_port()
    with running_sitl(f"udpin:127.0.0.1:{port}") as (sim, server), \
            MavlinkVehicle(f"udpout:127.0.0.1:{port}") as gcs:
        _fly_to(gcs, sim, 1.2)
        q = frames.quat_enu_flu_to_ned_frd(rpy_to_quat(math.radians(179.0), 0.0, 0.0))
        with raw_client(f"udpout:127.0.0.1:{port}") as ep:
            for _ in range(30):
                ep.send(mavlink().MAVLink_set_attitude_target_message(0, 1, 1, protocol.ATTITUDE_TYPE_MASK, q,
                                                                      0, 0, 0, 0))
                time.sleep(0.05)
        assert server.setpoints.attitude_clamped >= 20
        roll_limit = math.degrees(server.setpoints.tilt.max_tilt_rad(0.0)) + 3.0
        assert abs(math.degrees(sim.state().rpy_rad[0])) < roll_limit and sim.state().armed  # clamped, flying
        # tipped over anyway (a collision): the vehicle stops its motors by itself
        sim.sim.reset((0.0, 0.0, 1.2), rpy=(math.radians(120.0), 0.0, 0.0), airborne=True)
        assert wait_until(lambda: not sim.state().armed, 2)
        assert wait_until(lambda: "crash" in sim.state().status_text, 1) and server.crashes == 1


def test_a_signed_arm_replayed_to_a_restarted_vehicle_is_refused(tmp_path):
    port = free_udp_port()
    state = str(tmp_path / "signing.json")
    with running_sitl(f"udpin:127.0.0.1:{port}", signing_passphrase=PASS, signing_state=state) as (sim, server), \
            raw_client(f"udpout:127.0.0.1:{port}", signing_key=key_from_passphrase(PASS)) as ep:
        ep.send(mavlink().MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3))
        arm = bytes(mavlink().MAVLink_command_long_message(1, 1, protocol.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                           1.0, 0, 0, 0, 0, 0, 0).pack(ep.mav))
        ep.conn.write(arm)
        assert wait_until(lambda: sim.state().armed, 3)  # captured by an attacker on the way
    assert os.stat(state).st_mode & 0o077 == 0 and json.loads(open(state).read())["streams"]
    with running_sitl(f"udpin:127.0.0.1:{port}", signing_passphrase=PASS, signing_state=state) as (sim, server), \
            raw_client(f"udpout:127.0.0.1:{port}") as attacker:
        time.sleep(0.3)
        attacker.conn.write(arm)  # the same bytes, 1-2 s later, to the restarted vehicle
        time.sleep(0.5)
        assert not sim.state().armed and server.commands == []
    # without the state file the spec's rule cannot hold: that is what the file is for
    os.remove(state)
    with running_sitl(f"udpin:127.0.0.1:{port}", signing_passphrase=PASS) as (sim, server), \
            raw_client(f"udpout:127.0.0.1:{port}") as attacker:
        time.sleep(0.3)
        attacker.conn.write(arm)
        assert wait_until(lambda: sim.state().armed, 2)


def test_an_empty_passphrase_is_an_error_not_an_unsigned_link(capsys):
    assert main(["sitl", "--connect", "udpout:127.0.0.1:9", "--signing-passphrase", "", "--seconds", "1"]) == 2
    assert "empty" in capsys.readouterr().err
    assert main(["connect", "udpin:127.0.0.1:9", "--signing-passphrase", "", "--seconds", "1"]) == 2
    with pytest.raises(ValueError, match="non-empty"):
        MavlinkVehicle("udpin:127.0.0.1:9", signing_passphrase="")


def test_a_read_only_tlog_folder_only_disables_the_tlog(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)  # read-only for a normal user; root writes anyway, so also a folder that cannot exist
    (tmp_path / "a-file").write_text("")
    try:
        for folder in (ro / "logs", tmp_path / "a-file" / "logs"):
            if folder.parent == ro and os.geteuid() == 0:
                continue
            out = subprocess.run([sys.executable, "-m", "floatgs.cli", "connect",
                                  f"udpin:127.0.0.1:{free_udp_port()}", "--seconds", "0.5", "--json",
                                  "--tlog-dir", str(folder)], capture_output=True, text=True, timeout=60)
            assert "Traceback" not in out.stderr and "tlog disabled" in out.stderr, out.stderr
            report = json.loads(out.stdout.strip().splitlines()[-1])
            assert report["tlog"] is None and "tlog disabled" in report["tlog_warning"]
            assert out.returncode == 1  # nothing answered (no vehicle), but no crash
    finally:
        ro.chmod(0o700)
