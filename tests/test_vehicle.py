"""The simulated vehicle behind the Vehicle interface, and bad input."""

import json
import math
import subprocess
import sys

import pytest

from floatgs.sim.simulation import SimConfig
from floatgs.sim.vehicle import SimulatedVehicle
from floatgs.vehicle import FlightMode, Setpoint, Vehicle


@pytest.fixture
def vehicle():
    v = SimulatedVehicle(config=SimConfig(seed=3))
    yield v
    v.close()


def test_is_a_vehicle_and_starts_disarmed_on_the_ground(vehicle):
    assert isinstance(vehicle, Vehicle)
    vehicle.run_for(0.5)
    s = vehicle.state()
    assert not s.armed and s.position_m[2] == pytest.approx(vehicle.standing_height_m, abs=0.005)
    assert s.power_w == pytest.approx(5.0)  # disarmed: the avionics only
    assert s.energy_wh == pytest.approx(5.0 * 0.5 / 3600.0, rel=0.03)


def test_state_carries_power_and_the_battery_draining(vehicle):
    vehicle.arm()
    vehicle.set_setpoint(Setpoint((0.0, 0.0, 1.0)))
    vehicle.run_for(3.0)
    s = vehicle.state()
    assert 250.0 < s.power_w < 330.0  # hover: ≈ 278 W rotors + 5 W avionics + servos
    assert 0.99 < s.battery_soc < 1.0 and 15.0 < s.battery_v < 16.8  # 4S, sagging under ≈ 18 A
    vehicle.run_for(3.0)
    later = vehicle.state()
    assert later.battery_soc < s.battery_soc and later.energy_wh > s.energy_wh + 0.2


def test_state_reports_the_realism_plants_pack_when_it_simulates_one():
    from floatgs.airframe.realism import load_realism

    v = SimulatedVehicle(config=SimConfig(seed=1, realism=load_realism("hardware")),
                         start_position=(0.0, 0.0, 1.0), armed=True)
    try:
        v.set_setpoint(Setpoint((0.0, 0.0, 1.0)))
        v.run_for(1.0)
        s, hw = v.state(), v.sim.hardware
        assert s.battery_soc == pytest.approx(hw.pack.charge, abs=1e-3) and s.battery_soc < 0.9  # the profile's pack
        assert s.battery_v == pytest.approx(hw.pack.voltage_v, abs=0.05) and s.power_w > 250.0
    finally:
        v.close()


def test_arm_take_off_fly_to_a_tilted_setpoint_and_switch_modes(vehicle):
    vehicle.arm()
    vehicle.set_setpoint(Setpoint((0.5, -0.3, 1.2), (math.radians(15), 0.0, math.radians(30))))
    vehicle.run_for(8.0)
    s = vehicle.state()
    assert s.armed and math.dist(s.position_m, (0.5, -0.3, 1.2)) < 0.01
    roll, pitch, yaw = s.rpy_rad
    assert math.degrees(roll) == pytest.approx(15, abs=0.5) and math.degrees(yaw) == pytest.approx(30, abs=0.5)
    vehicle.set_control_mode("ua")
    vehicle.run_for(4.0)
    s = vehicle.state()
    assert s.mode is FlightMode.UNDERACTUATED and s.mode_blend == 1.0
    assert abs(math.degrees(s.rpy_rad[0])) < 1.0  # UA: roll follows the thrust, which is vertical
    assert math.dist(s.position_m, (0.5, -0.3, 1.2)) < 0.02
    vehicle.disarm()
    vehicle.run_for(2.0)
    assert not vehicle.state().armed and vehicle.state().position_m[2] < 0.3  # motors off: it falls


def test_status_says_a_setpoint_after_a_take_off_is_flown(vehicle):
    vehicle.arm()
    vehicle.takeoff(1.0)
    vehicle.run_for(0.5)
    assert vehicle.status_text == "taking off to 1 m"
    for _ in range(40):  # at its height, it says so (not "taking off" for ever)
        vehicle.run_for(0.25)
        if vehicle.status_text != "taking off to 1 m":
            break
    assert vehicle.status_text == "took off: holding 1 m up", vehicle.status_text
    vehicle.set_setpoint(Setpoint((0.4, 0.2, 0.8)))
    vehicle.run_for(0.1)
    assert vehicle.status_text == "flying to setpoint (0.40, 0.20, 0.80) m"
    vehicle.run_for(6.0)
    assert vehicle.status_text == "at setpoint (0.40, 0.20, 0.80) m"
    vehicle.disarm()
    vehicle.run_for(0.1)
    vehicle.set_setpoint(Setpoint((0.0, 0.0, 1.0)))
    vehicle.run_for(0.1)
    assert vehicle.status_text == "disarmed"  # a setpoint does not fly a disarmed drone


@pytest.mark.parametrize("bad", [
    dict(position_m=(math.nan, 0.0, 1.0)),
    dict(position_m=(0.0, math.inf, 1.0)),
    dict(position_m=(0.0, 0.0, 1.0), attitude_rpy_rad=(0.0, -math.inf, 0.0)),
    dict(position_m=(0.0, 0.0)),
    dict(position_m=("a", 0.0, 1.0)),
])
def test_non_finite_setpoint_raises_naming_the_field(bad):
    with pytest.raises(ValueError) as e:
        Setpoint(**bad)
    assert ("position_m" in str(e.value)) or ("attitude_rpy_rad" in str(e.value))


def test_bypassed_setpoint_validation_is_refused_and_state_unchanged(vehicle):
    vehicle.arm()
    vehicle.set_setpoint(Setpoint((0.0, 0.0, 1.0)))
    vehicle.run_for(8.0)
    before = vehicle.state()
    sp = Setpoint((0.0, 0.0, 1.0))
    object.__setattr__(sp, "position_m", (0.0, math.nan, 1.0))  # built around the validation
    with pytest.raises(ValueError, match=r"position_m\[1\]"):
        vehicle.set_setpoint(sp)
    with pytest.raises(ValueError, match="setpoint"):
        vehicle.set_setpoint((0.0, 0.0, 1.0))  # not a Setpoint
    with pytest.raises(ValueError, match="mode"):
        vehicle.set_control_mode("sideways")
    vehicle.run_for(1.0)
    after = vehicle.state()
    assert math.dist(after.position_m, before.position_m) < 0.005
    assert after.reference_position_m == pytest.approx((0.0, 0.0, 1.0), abs=1e-4)
    assert all(math.isfinite(x) for x in after.actuator_commands.as_tuple())


def test_mission_flies_to_start_then_runs_and_holds_after(vehicle):
    from floatgs.control.trajectories import Figure8

    vehicle.arm()
    traj = Figure8.constant(0.5, 0.3, laps=0.25, ramp_s=2.0, center=(0.0, 0.0, 1.0))
    vehicle.start_mission(traj, "small figure-8")
    vehicle.run_for(6.0)  # take-off to the start point
    assert "running" in vehicle.status_text or "done" in vehicle.status_text
    vehicle.run_for(traj.duration_s + 2.0)
    assert "done" in vehicle.status_text
    end = traj.sample(traj.duration_s).position
    assert math.dist(vehicle.state().position_m, end) < 0.02


def test_paced_loop_runs_in_real_time_thread():
    """The loop runs in its own thread and is paced: simulated time never gets ahead of the wall clock
    (free-running it would be ~20× ahead). How closely it keeps up is `floatgs bench`'s business."""
    import time

    v = SimulatedVehicle(start_position=(0.0, 0.0, 1.0), armed=True)
    try:
        t0 = time.monotonic()
        v.start()
        deadline = t0 + 120.0  # generous: a loaded machine may run it slower than real time
        while v.state().time_s < 1.0 and time.monotonic() < deadline:
            time.sleep(0.05)
        v.set_setpoint(Setpoint((0.2, 0.0, 1.0)))
        time.sleep(0.5)
        s = v.state()
        elapsed_s = time.monotonic() - t0
        assert s.time_s >= 1.0, s.time_s  # it runs
        assert s.time_s <= elapsed_s + 0.1, (s.time_s, elapsed_s)  # paced: not ahead of the wall clock
    finally:
        v.close()


def test_paced_loop_catches_up_a_stall_of_the_host():
    """A stall shorter than `CATCH_UP_S` (here the loop's own thread blocked 0.6 s once, as a busy host
    or a long GIL-holding call does) is caught up: simulated time rejoins the wall clock instead of
    staying behind by the stall."""
    import time

    v = SimulatedVehicle(start_position=(0.0, 0.0, 1.0), armed=True)
    stalled: list[float] = []

    def stall_once(vehicle: SimulatedVehicle) -> None:
        if not stalled and vehicle.sim.time_s >= 0.5:
            stalled.append(vehicle.sim.time_s)
            time.sleep(0.6)

    v.listeners.append(stall_once)
    try:
        t0 = time.monotonic()
        v.start()
        lag_s = []
        deadline = t0 + 60.0
        while time.monotonic() < deadline:
            time.sleep(0.05)
            if stalled and time.monotonic() - t0 > stalled[0] + 0.7:
                lag_s.append((time.monotonic() - t0) - v.state().time_s)
                if lag_s[-1] < 0.15 or len(lag_s) > 40:
                    break
        assert stalled, "the loop never reached 0.5 s"
        assert min(lag_s) < 0.15, lag_s  # dropping the stall would leave it ≥ 0.6 s behind
    finally:
        v.close()


def test_cli_experiment_json_is_the_last_stdout_line(tmp_path):
    out = subprocess.run([sys.executable, "-m", "floatgs.cli", "experiment", "attitude", "--json", "--out",
                          str(tmp_path)], capture_output=True, text=True, timeout=300, check=True)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    for key in ("att_rmse_deg", "pos_rmse_m", "sim_s", "wall_s"):
        assert key in result and math.isfinite(result[key])
    assert (tmp_path / "attitude.csv").stat().st_size > 10_000
    assert (tmp_path / "attitude.png").stat().st_size > 10_000
    assert "[" not in out.stdout  # the progress bar goes to stderr only
