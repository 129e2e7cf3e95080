"""The typed capabilities beside `Vehicle` (control modes, autopilot modes, flight actions, parameters)
on the in-process simulated FLOAT: each really flies the simulated drone."""

import math

import pytest

from floatgs.sim.simulation import SimConfig
from floatgs.sim.vehicle import SimulatedVehicle
from floatgs.vehicle import (
    AutopilotModes,
    ControlModes,
    FlightActions,
    LinkStatus,
    Missions,
    Parameters,
    Pausable,
    Resettable,
    SceneSnapshots,
    Setpoint,
    Vehicle,
)


@pytest.fixture
def vehicle():
    v = SimulatedVehicle(config=SimConfig(seed=5))
    yield v
    v.close()


def test_the_simulated_float_has_every_capability(vehicle):
    for protocol in (Vehicle, ControlModes, AutopilotModes, FlightActions, Parameters, Missions, Pausable,
                     Resettable, SceneSnapshots):
        assert isinstance(vehicle, protocol), protocol.__name__
    assert not isinstance(vehicle, LinkStatus)
    st = vehicle.state()
    assert st.float_component and st.autopilot_mode in vehicle.available_modes()


def test_takeoff_refused_while_disarmed_then_takeoff_hold_and_land(vehicle):
    r = vehicle.takeoff(1.0)
    assert not r.accepted and "arm" in r.message
    assert not vehicle.takeoff(math.nan).accepted and not vehicle.takeoff(50.0).accepted
    vehicle.arm()
    assert vehicle.takeoff(1.0).accepted
    vehicle.run_for(5.0)
    st = vehicle.state()
    assert st.armed and st.position_m[2] == pytest.approx(vehicle.standing_height_m + 1.0, abs=0.02)
    assert st.autopilot_mode == "SETPOINT"  # holding the take-off point until the next setpoint
    assert vehicle.land().accepted
    vehicle.run_for(1.0)
    assert vehicle.state().autopilot_mode == "LAND"
    vehicle.run_for(5.0)
    st = vehicle.state()
    assert not st.armed and st.position_m[2] < vehicle.standing_height_m + 0.02  # down and disarmed by itself
    assert not vehicle.land().accepted  # nothing to land


def test_return_home_flies_back_and_lands_at_the_arming_point(vehicle):
    vehicle.arm()
    vehicle.set_setpoint(Setpoint((1.0, 0.5, 1.0)))
    vehicle.run_for(5.0)
    assert vehicle.state().autopilot_mode == "SETPOINT"
    assert vehicle.return_home().accepted
    vehicle.run_for(12.0)
    st = vehicle.state()
    assert not st.armed and math.hypot(*st.position_m[:2]) < 0.08


def test_mode_by_name_and_unknown_mode_named(vehicle):
    vehicle.arm()
    vehicle.set_setpoint(Setpoint((0.0, 0.0, 0.8)))
    vehicle.run_for(3.0)
    assert vehicle.set_autopilot_mode("hold").accepted
    vehicle.run_for(0.1)
    assert vehicle.state().autopilot_mode == "HOLD"
    r = vehicle.set_autopilot_mode("OFFBOARD")
    assert not r.accepted and "OFFBOARD" in r.message and "SETPOINT" in r.message


def test_kill_stops_the_motors_in_the_air(vehicle):
    vehicle.arm()
    vehicle.set_setpoint(Setpoint((0.0, 0.0, 1.2)))
    vehicle.run_for(4.0)
    assert vehicle.kill().accepted
    vehicle.run_for(1.5)
    st = vehicle.state()
    assert not st.armed and st.position_m[2] < 0.4


def test_parameters_list_get_set_and_the_gain_changes_the_flight(vehicle):
    listed = vehicle.fetch_parameters()
    names = [p.name for p in listed.parameters]
    assert listed.complete and "FLT_POS_KP_Z" in names and all(len(n) <= 16 for n in names)
    kp = vehicle.get_parameter("FLT_POS_KP_Z").parameter
    assert kp is not None and kp.min_value > 0 and kp.value > 0
    r = vehicle.set_parameter("FLT_POS_KP_Z", 1000.0)
    assert not r.accepted and "outside" in r.message and r.parameter.value == kp.value
    assert not vehicle.set_parameter("NO_SUCH", 1.0).accepted
    assert not vehicle.get_parameter("NO_SUCH").accepted

    def worst_roll_deg(settings):
        v = SimulatedVehicle(config=SimConfig(seed=5))
        try:
            v.arm()
            v.set_setpoint(Setpoint((0.0, 0.0, 1.0)))
            v.run_for(3.0)
            for name, value in settings.items():
                assert v.set_parameter(name, value).accepted
            v.set_setpoint(Setpoint((0.5, 0.0, 1.5)))
            worst = 0.0
            for _ in range(20):
                v.run_for(0.2)
                worst = max(worst, abs(math.degrees(v.state().rpy_rad[0])))
            for name, value in settings.items():
                assert v.get_parameter(name).parameter.value == pytest.approx(value)
            return worst
        finally:
            v.close()

    assert worst_roll_deg({}) < 1.0
    assert worst_roll_deg({"FLT_RATE_KP_R": 0.001}) > 3.0  # a roll-rate gain near zero: it wobbles


def test_the_mavlink_vehicle_has_the_link_capabilities_and_not_the_simulation_ones():
    from floatgs.link.vehicle import MavlinkVehicle

    for protocol in (Vehicle, LinkStatus):
        assert issubclass(MavlinkVehicle, protocol), protocol.__name__
    for protocol in (Missions, Pausable, Resettable, SceneSnapshots):
        assert not issubclass(MavlinkVehicle, protocol), protocol.__name__


def test_a_mission_runs_pauses_and_resets(vehicle):
    from floatgs.control.trajectories import Hold

    assert vehicle.running_mission() is None
    vehicle.arm()
    vehicle.start_mission(Hold((0.0, 0.0, 0.6), duration_s=1.0), "hop")
    vehicle.run_for(0.1)
    assert vehicle.running_mission() == "hop"
    assert vehicle.set_paused(True).accepted and vehicle.paused
    vehicle.set_paused(False)
    vehicle.stop_mission()
    vehicle.run_for(0.1)
    assert vehicle.running_mission() is None
    vehicle.reset((1.0, 0.5, vehicle.standing_height_m))
    vehicle.run_for(0.2)
    st = vehicle.state()
    assert not st.armed and st.position_m[:2] == pytest.approx((1.0, 0.5), abs=0.01)


def test_after_a_kill_or_a_reset_nothing_is_shown_as_flown(vehicle):
    """Motors off by command: the guidance holds, the reference is the drone itself (no marker left in the
    air); a landing's own disarm keeps LAND, as autopilots show it."""
    vehicle.arm()
    vehicle.set_setpoint(Setpoint((0.0, 0.0, 1.0)))
    vehicle.run_for(4.0)
    assert vehicle.state().reference_position_m[2] == pytest.approx(1.0, abs=0.01)
    vehicle.kill()
    vehicle.run_for(2.0)
    st = vehicle.state()
    assert not st.armed and st.autopilot_mode == "HOLD" and st.position_m[2] < vehicle.standing_height_m + 0.05
    assert st.reference_position_m == st.position_m
    vehicle.arm()
    vehicle.set_setpoint(Setpoint((0.0, 0.0, 0.8)))
    vehicle.run_for(3.0)
    vehicle.land()
    vehicle.run_for(6.0)
    assert not vehicle.state().armed and vehicle.state().autopilot_mode == "LAND"
    vehicle.reset()
    vehicle.run_for(0.2)
    assert vehicle.state().autopilot_mode == "HOLD"
