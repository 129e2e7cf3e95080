"""The personas driven by a plain pymavlink client, written from the autopilots' documentation and what
ArduCopter 4.5's own SITL was seen to do, not from our ground station:

- ArduCopter (Copter docs, "Commands in Guided mode"; MAVProxy's `arm throttle` then `takeoff 1.5`):
  every COMMAND_LONG has one COMMAND_ACK; an ACCEPTED arm is armed for the very next command, so a
  NAV_TAKEOFF sent on that ACK climbs; the landed state (EXTENDED_SYS_STATE) comes once it is asked for;
  a position target sent while it is still on the ground ends the take-off, it stays down and disarms
  itself DISARM_DELAY later ("Disarming motors").
- PX4 (Offboard mode docs; MAVLink command protocol): every COMMAND_LONG is acknowledged, the DO_SET_MODE
  to OFFBOARD included (TEMPORARILY_REJECTED without a setpoint stream, ACCEPTED with one); a SET_MODE
  message is acknowledged as DO_SET_MODE.
"""

from __future__ import annotations

import os
import time

os.environ["MAVLINK20"] = "1"  # before pymavlink picks its wire protocol

import pytest  # noqa: E402
from link_support import free_udp_port, running_sitl  # noqa: E402
from pymavlink import mavutil  # noqa: E402

STANDING_M = 0.146  # the FLOAT's CoM standing on the floor (its airframe file)


class Client:
    """A bare ground station: pymavlink's connection, COMMAND_LONG and a wait for its COMMAND_ACK."""

    def __init__(self, port: int) -> None:
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, source_component=190)
        self.mav = self.conn.mav
        self.seen: list = []  # every message received, in order
        self.times: list[float] = []  # when each was received (monotonic)
        hb = self.wait("HEARTBEAT", 20, lambda m: m.get_srcComponent() == 1)
        assert hb is not None, "no heartbeat from the flight controller"
        self.target = (hb.get_srcSystem(), 1)
        self.last_heartbeat = hb

    def close(self) -> None:
        self.conn.close()

    def recv(self, timeout_s: float) -> object | None:
        m = self.conn.recv_match(blocking=True, timeout=timeout_s)
        if m is not None and m.get_type() != "BAD_DATA":
            self.seen.append(m)
            self.times.append(time.monotonic())
            if m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1:
                self.last_heartbeat = m
        return m

    def wait(self, mtype: str, timeout_s: float, pred=lambda m: True) -> object | None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            m = self.recv(max(0.01, deadline - time.monotonic()))
            if m is not None and m.get_type() == mtype and pred(m):
                return m
        return None

    def heartbeat(self) -> None:
        self.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def command(self, command: int, *params: float) -> int | None:
        """COMMAND_LONG to the flight controller; the result of its one COMMAND_ACK (None: none came)."""
        self.heartbeat()
        p = list(params) + [0.0] * (7 - len(params))
        self.mav.command_long_send(*self.target, command, 0, *p)
        ack = self.wait("COMMAND_ACK", 3, lambda m: m.command == command)
        return None if ack is None else ack.result

    def count_acks(self, command: int, window_s: float) -> int:
        end = time.monotonic() + window_s
        n = 0
        while time.monotonic() < end:
            m = self.recv(0.05)
            n += m is not None and m.get_type() == "COMMAND_ACK" and m.command == command
        return n

    def armed(self) -> bool:
        return bool(self.last_heartbeat.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    def height_m(self, timeout_s: float = 2.0) -> float:
        m = self.wait("LOCAL_POSITION_NED", timeout_s)
        assert m is not None, "no LOCAL_POSITION_NED"
        return -m.z

    def position_target(self, x: float, y: float, z_up: float) -> None:
        """SET_POSITION_TARGET_LOCAL_NED, position and yaw (type_mask 2552 as MAVProxy's `guided` sends)."""
        self.mav.set_position_target_local_ned_send(0, *self.target, mavutil.mavlink.MAV_FRAME_LOCAL_NED, 2552,
                                                    x, y, -z_up, 0, 0, 0, 0, 0, 0, 0, 0)

    def keep_link(self, seconds: float, each=lambda: None) -> None:
        """Heartbeats at 1 Hz (and `each()` at 10 Hz) for `seconds`, reading everything meanwhile."""
        end, next_hb = time.monotonic() + seconds, 0.0
        while time.monotonic() < end:
            if time.monotonic() >= next_hb:
                self.heartbeat()
                next_hb = time.monotonic() + 1.0
            each()
            self.recv(0.1)


@pytest.fixture
def ardupilot():
    port = free_udp_port()
    with running_sitl(f"udpout:127.0.0.1:{port}", autopilot="ardupilot") as (sim, server):
        client = Client(port)
        try:
            yield client, sim, server
        finally:
            client.close()


def test_ardupilot_arm_then_takeoff_at_once_climbs_and_the_landed_state_comes_when_asked(ardupilot):
    c, sim, _ = ardupilot
    mav = mavutil.mavlink
    c.keep_link(1.5)
    assert not any(m.get_type() == "EXTENDED_SYS_STATE" for m in c.seen), "sent before it was asked for"
    assert c.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, 245, 200_000) == mav.MAV_RESULT_ACCEPTED
    ess = c.wait("EXTENDED_SYS_STATE", 2)
    assert ess is not None and ess.landed_state == mav.MAV_LANDED_STATE_ON_GROUND

    assert c.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4) == mav.MAV_RESULT_ACCEPTED
    start_m = c.height_m()
    # MAVProxy's "arm throttle" then "takeoff 1.5": the take-off goes out on the arm's ACK
    assert c.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mav.MAV_RESULT_ACCEPTED
    assert c.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, float("nan"), 0, 0, 1.5) == mav.MAV_RESULT_ACCEPTED
    c.keep_link(12)
    states = [m.landed_state for m in c.seen if m.get_type() == "EXTENDED_SYS_STATE"]
    assert mav.MAV_LANDED_STATE_TAKEOFF in states and states[-1] == mav.MAV_LANDED_STATE_IN_AIR, states
    assert c.height_m() - start_m == pytest.approx(1.5, abs=0.1)
    assert c.armed()

    # a second take-off in the air is FAILED, as do_user_takeoff refuses one once airborne
    assert c.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 3.0) == mav.MAV_RESULT_FAILED
    # in the air a position target flies it
    here = c.wait("LOCAL_POSITION_NED", 2)
    c.keep_link(6, lambda: c.position_target(here.x + 0.5, here.y, 1.5 + start_m))
    assert c.wait("LOCAL_POSITION_NED", 2).x == pytest.approx(here.x + 0.5, abs=0.1)

    assert c.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 9) == mav.MAV_RESULT_ACCEPTED
    c.keep_link(15)
    assert not c.armed() and c.height_m() < start_m + 0.05


def test_ardupilot_a_position_target_while_landed_ends_the_takeoff_and_it_disarms_itself(ardupilot):
    c, sim, _ = ardupilot
    mav = mavutil.mavlink
    c.mav.param_set_send(*c.target, b"DISARM_DELAY", 3.0, mav.MAV_PARAM_TYPE_REAL32)
    echoed = c.wait("PARAM_VALUE", 3, lambda m: m.param_id == "DISARM_DELAY")
    assert echoed is not None and echoed.param_value == 3.0
    assert c.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4) == mav.MAV_RESULT_ACCEPTED
    start_m = c.height_m()
    assert c.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mav.MAV_RESULT_ACCEPTED
    armed_at = time.monotonic()
    assert c.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, float("nan"), 0, 0, 2.0) == mav.MAV_RESULT_ACCEPTED
    here = c.wait("LOCAL_POSITION_NED", 2)
    first = len(c.seen)
    # the stream our ground station used to start at once: a target 2 m up, at 10 Hz
    c.keep_link(6, lambda: c.position_target(here.x, here.y, start_m + 2.0))
    after = list(zip(c.times[first:], c.seen[first:], strict=True))
    highest = max(-m.z - start_m for _, m in after if m.get_type() == "LOCAL_POSITION_NED")
    assert highest < 0.05, f"it left the ground ({highest:.2f} m)"
    disarmed = [t - armed_at for t, m in after if m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1
                and not m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED]
    assert disarmed and 2.5 < disarmed[0] < 5.0, disarmed[:1]
    texts = [m.text for m in c.seen if m.get_type() == "STATUSTEXT"]
    assert "Disarming motors" in texts, texts
    assert not sim.state().armed


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot", "float"])
def test_every_command_long_gets_exactly_one_ack(autopilot):
    mav = mavutil.mavlink
    port = free_udp_port()
    with running_sitl(f"udpout:127.0.0.1:{port}", autopilot=autopilot):
        c = Client(port)
        try:
            for command, params in [(mav.MAV_CMD_DO_SET_SERVO, (5, 1500)),  # not one it takes: UNSUPPORTED
                                    (mav.MAV_CMD_COMPONENT_ARM_DISARM, (1,)),
                                    (mav.MAV_CMD_COMPONENT_ARM_DISARM, (0,))]:
                c.heartbeat()
                c.mav.command_long_send(*c.target, command, 0, *(list(params) + [0.0] * (7 - len(params))))
                assert c.count_acks(command, 1.0) == 1, (autopilot, command)
        finally:
            c.close()


def test_px4_acknowledges_the_offboard_mode_change_with_and_without_a_stream():
    mav = mavutil.mavlink
    port = free_udp_port()
    with running_sitl(f"udpout:127.0.0.1:{port}", autopilot="px4"):
        c = Client(port)
        try:
            offboard = (mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 6, 0)
            assert c.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mav.MAV_RESULT_ACCEPTED
            assert c.command(mav.MAV_CMD_DO_SET_MODE, *offboard) == mav.MAV_RESULT_TEMPORARILY_REJECTED
            here = c.wait("LOCAL_POSITION_NED", 2)
            c.keep_link(1.5, lambda: c.position_target(here.x, here.y, 1.0))  # > 2 Hz for more than a second
            c.position_target(here.x, here.y, 1.0)
            assert c.command(mav.MAV_CMD_DO_SET_MODE, *offboard) == mav.MAV_RESULT_ACCEPTED
            hb = c.wait("HEARTBEAT", 2, lambda m: m.get_srcComponent() == 1 and (m.custom_mode >> 16) & 0xFF == 6)
            assert hb is not None, "the heartbeat never showed OFFBOARD"
            # a SET_MODE message (not a command) is acknowledged as a DO_SET_MODE too (AUTO.LOITER)
            c.mav.set_mode_send(c.target[0], mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, (3 << 24) | (4 << 16))
            ack = c.wait("COMMAND_ACK", 3, lambda m: m.command == mav.MAV_CMD_DO_SET_MODE)
            assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED
        finally:
            c.close()
