"""Ground station (MavlinkVehicle) ⇄ SITL over loopback UDP: fly, switch modes, lose the link, get it back."""

from __future__ import annotations

import math

from link_support import UdpRelay, running_sitl, wait_until

from floatgs.link import protocol
from floatgs.link.vehicle import MavlinkVehicle
from floatgs.vehicle import FlightMode, Setpoint, Vehicle


def _near(a, b, tol):
    return math.dist(a, b) < tol


def _angle_err_deg(a, b):
    return max(abs(math.degrees(math.remainder(x - y, 2 * math.pi))) for x, y in zip(a, b, strict=True))


def test_fly_switch_mode_lose_link_and_reconnect():
    relay = UdpRelay()
    try:
        with running_sitl(f"udpout:127.0.0.1:{relay.vehicle_port}", failsafe_land_s=1.0) as (sim, server), \
                MavlinkVehicle(f"udpin:127.0.0.1:{relay.gcs_port}") as gcs:
            assert isinstance(gcs, Vehicle)
            assert wait_until(lambda: gcs.link_status()["vehicle_detected"] and gcs.link_status()["connected"], 5)
            status = gcs.link_status()
            assert status["autopilot"] == "GENERIC" and status["heartbeat_age_s"] < 1.5
            assert gcs.decoder.is_float

            # disarmed: a setpoint is refused by the ground station and never reaches the vehicle
            assert not gcs.set_setpoint(Setpoint((0.0, 0.0, 1.0))).accepted

            r = gcs.set_control_mode(FlightMode.FULLY_ACTUATED)
            assert r.accepted, r.message
            r = gcs.arm()
            assert r.accepted, r.message
            assert gcs.state().armed and sim.state().armed

            # position + yaw setpoint, reached in the simulation and reported back in ENU
            target, yaw = (0.3, -0.2, 1.0), 0.5
            assert gcs.set_setpoint(Setpoint(target, (0.0, 0.0, yaw))).accepted
            assert wait_until(lambda: _near(sim.state().position_m, target, 0.02)
                              and _angle_err_deg(sim.state().rpy_rad, (0, 0, yaw)) < 2.0, 10)
            assert wait_until(lambda: _near(gcs.state().position_m, sim.state().position_m, 0.02), 1)
            assert wait_until(lambda: _angle_err_deg(gcs.state().rpy_rad, sim.state().rpy_rad) < 1.0, 1)
            assert wait_until(lambda: _near(gcs.state().reference_position_m, target, 0.03), 1)
            assert gcs.state().actuators.f1_n > 1.0 and gcs.state().actuators.f2_n > 1.0

            # fully-actuated: a tilted attitude held at the same position
            rpy = (math.radians(8.0), math.radians(-6.0), yaw)
            assert gcs.set_setpoint(Setpoint(target, rpy)).accepted
            assert wait_until(lambda: _angle_err_deg(sim.state().rpy_rad, rpy) < 1.5
                              and _near(sim.state().position_m, target, 0.05), 6)
            assert wait_until(lambda: _angle_err_deg(gcs.state().rpy_rad, rpy) < 2.0, 1)

            # underactuated: roll and pitch follow from the thrust direction, so the hull levels out
            r = gcs.set_control_mode("ua")
            assert r.accepted, r.message
            assert gcs.state().mode is FlightMode.UNDERACTUATED and sim.state().mode is FlightMode.UNDERACTUATED
            blends = []
            assert wait_until(lambda: blends.append(gcs.state().mode_blend) or blends[-1] == 1.0, 4)
            assert any(0.0 < b < 1.0 for b in blends)  # the blend is reported while it happens
            assert wait_until(lambda: max(abs(math.degrees(a)) for a in sim.state().rpy_rad[:2]) < 2.0, 5)
            assert _near(sim.state().position_m, target, 0.06)

            # the radio goes down: the vehicle holds, then lands and disarms; the ground station says so
            held = sim.state().position_m
            sent_before = gcs.setpoints_sent
            relay.cut = True
            assert wait_until(lambda: server.failsafe.state == protocol.GUIDANCE_HOLD, 4)
            assert wait_until(lambda: "failsafe" in sim.state().status_text, 1)
            assert _near(sim.state().position_m, held, 0.08)
            assert wait_until(lambda: not gcs.link_status()["connected"], 4)
            assert "link lost" in gcs.link_status()["message"] and not gcs.state().link_ok
            assert "link lost" in gcs.state().status_text
            stopped_at = gcs.setpoints_sent
            assert gcs.set_setpoint(Setpoint(target, rpy)).accepted is False
            assert wait_until(lambda: not sim.state().armed, 8), "failsafe did not land and disarm"
            assert sim.state().position_m[2] < 0.2
            assert gcs.setpoints_sent == stopped_at >= sent_before  # streaming stopped with the link

            # the link comes back: detected again, the vehicle reports disarmed, control can be taken again
            relay.cut = False
            assert wait_until(lambda: gcs.link_status()["connected"], 4)
            assert "restored" in gcs.link_status()["message"]
            assert wait_until(lambda: not gcs.state().armed, 2)
            r = gcs.arm()
            assert r.accepted, r.message
            assert gcs.set_setpoint(Setpoint((0.0, 0.0, 0.6))).accepted
            assert wait_until(lambda: sim.state().position_m[2] > 0.45, 5)
            assert server.failsafe.triggered == 1
    finally:
        relay.close()
