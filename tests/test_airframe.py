"""Wrench map, mixer, allocation and actuator models."""

import math

import numpy as np
import pytest

from floatgs.airframe.actuators import ActuatorModel
from floatgs.airframe.params import load_airframe
from floatgs.airframe.wrench import S2, Allocator, allocate_wrench, body_wrench, body_wrench_of, mix

P = load_airframe()
S = P.surfaces
CONSTS = (S.kcs_per_rad, S.l1_m, S.l2_m, P.rotors.km_over_kf_m)


def test_mixer_inverts_linear_wrench_map_on_random_feasible_wrenches():
    rng = np.random.default_rng(1)
    for _ in range(2000):
        tz = rng.uniform(3.0, 20.0)
        thrust = (rng.uniform(-0.3, 0.3) * tz, rng.uniform(-0.3, 0.3) * tz, tz)
        torque = (rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.05, 0.05))
        u = mix(thrust, torque, *CONSTS)
        T, tau = body_wrench(*u, *CONSTS, flat_plate=False)
        assert np.allclose(T, thrust, atol=1e-9, rtol=0) and np.allclose(tau, torque, atol=1e-9, rtol=0)


def test_mixer_matches_paper_at_a_known_point():
    # pure +y body force: only the θ... and δ... pairs with +y components, lower/upper split 2 l2/l1
    u = mix((0.0, 1.0, 9.0), (0.0, 0.0, 0.0), *CONSTS)
    f1, f2, th1, th2, de1, de2 = u
    assert f1 == pytest.approx(4.5) and f2 == pytest.approx(4.5)
    assert th1 == pytest.approx(de1) and th2 == pytest.approx(de2)
    assert th1 / th2 == pytest.approx(2 * S.l2_m / S.l1_m)  # upper surfaces saturate first


def test_allocation_round_trips_the_flat_plate_map_including_thrust_loss():
    rng = np.random.default_rng(2)
    alloc = Allocator(P, passes=6)
    for _ in range(500):
        tz = rng.uniform(6.0, 14.0)
        thrust = (rng.uniform(-0.15, 0.15) * tz, rng.uniform(-0.15, 0.15) * tz, tz)
        torque = (rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-0.02, 0.02))
        a = alloc.allocate(*thrust, *torque)
        assert not a.saturated
        T, tau = body_wrench_of(a.u, P)
        assert np.allclose(T, thrust, atol=1e-5) and np.allclose(tau, torque, atol=1e-7)


def _tilt_demand(tilt_deg, azimuth_deg):
    mg = P.hover_thrust_n
    t, a = math.radians(tilt_deg), math.radians(azimuth_deg)
    lat = mg * math.sin(t)
    return (lat * math.cos(a), lat * math.sin(a), mg * math.cos(t))


def test_twenty_degree_roll_is_feasible_and_servos_split_as_designed():
    a = allocate_wrench(_tilt_demand(20, 90), (0.0, 0.0, 0.0), P)
    assert not a.saturated
    th1, th2 = a.u[2], a.u[3]
    assert 15 < math.degrees(th1) < 20 and 4 < math.degrees(th2) < 7  # DESIGN: ≈ 18.3° / 5.6° (linear)


def test_infeasible_diagonal_gives_up_lateral_force_but_keeps_the_torque():
    torque = (-0.02, 0.015, 0.005)  # loads the upper δ surface further
    a = allocate_wrench(_tilt_demand(20, 45), torque, P)  # 20° along a diagonal: one pair, beyond its servos
    assert a.saturated and "lateral" in a.saturation and a.lateral_scale < 1.0
    T, tau = body_wrench_of(a.u, P)
    assert np.allclose(tau, torque, atol=1e-3)
    assert all(abs(x) <= S.servo_limit_rad + 1e-12 for x in a.u[2:])
    demand = _tilt_demand(20, 45)
    assert np.dot(T[:2], demand[:2]) > 0  # what remains still points the demanded way


@pytest.mark.parametrize("thrust,torque", [
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),  # Tz → 0: the mixer is singular here
    ((3.0, -2.0, 1e-12), (0.1, 0.1, 0.1)),
    ((0.0, 0.0, -5.0), (0.0, 0.0, 0.0)),  # negative thrust demand
    ((50.0, 50.0, 9.0), (2.0, -2.0, 1.0)),  # everything far out of range
    ((0.0, 0.0, 100.0), (0.0, 0.0, -5.0)),
])
def test_allocation_never_returns_nan_and_stays_in_limits(thrust, torque):
    a = allocate_wrench(thrust, torque, P)
    assert all(math.isfinite(x) for x in a.u)
    assert P.rotors.thrust_min_n - 1e-12 <= a.u[0] <= P.rotors.thrust_max_n + 1e-12
    assert P.rotors.thrust_min_n - 1e-12 <= a.u[1] <= P.rotors.thrust_max_n + 1e-12
    assert all(abs(x) <= S.servo_limit_rad + 1e-12 for x in a.u[2:])


def test_allocation_rejects_a_nan_demand():
    with pytest.raises(ValueError, match="non-finite"):
        allocate_wrench((math.nan, 0.0, 9.0), (0.0, 0.0, 0.0), P)


def test_hover_trim_is_an_equilibrium():
    a = allocate_wrench((0.0, 0.0, P.hover_thrust_n), (0.0, 0.0, 0.0), P)
    T, tau = body_wrench_of(a.u, P)
    assert T[2] == pytest.approx(P.body.mass_kg * 9.81, abs=1e-9)
    assert np.allclose(T[:2], 0) and np.allclose(tau, 0)
    assert a.u[0] == pytest.approx(a.u[1])


def test_pairs_push_along_their_diagonals():
    # θ surfaces alone push along (−1, 1)/√2, δ surfaces along (1, 1)/√2
    T, _ = body_wrench(5.0, 5.0, 0.1, 0.1, 0.0, 0.0, *CONSTS, flat_plate=False)
    assert T[0] == pytest.approx(-T[1]) and T[1] > 0
    T, _ = body_wrench(5.0, 5.0, 0.0, 0.0, 0.1, 0.1, *CONSTS, flat_plate=False)
    assert T[0] == pytest.approx(T[1]) and T[1] > 0
    assert S2 == pytest.approx(math.sqrt(2) / 2)


def test_flat_plate_is_linear_at_small_angles_and_loses_thrust_at_large():
    lin, _ = body_wrench(5.0, 5.0, 0.01, 0.0, 0.0, 0.0, *CONSTS, flat_plate=False)
    flat, _ = body_wrench(5.0, 5.0, 0.01, 0.0, 0.0, 0.0, *CONSTS, flat_plate=True)
    assert flat[1] == pytest.approx(lin[1], rel=1e-3)
    big, _ = body_wrench(5.0, 5.0, math.radians(25), 0.0, 0.0, 0.0, *CONSTS, flat_plate=True)
    assert big[2] < 10.0 - 0.5  # Kcs f sin²θ drag along −z


def test_actuators_lag_rate_limit_and_saturate():
    act = ActuatorModel(P, 0.001)
    act.set_command((100.0, -3.0, 1.0, -1.0, 0.0, 0.0))
    assert act.command[0] == P.rotors.thrust_max_n and act.command[1] == 0.0
    assert act.command[2] == pytest.approx(S.servo_limit_rad)
    x = act.step()
    assert x[0] == pytest.approx(P.rotors.thrust_max_n * (1 - math.exp(-0.001 / P.rotors.motor_time_constant_s)))
    # the servo moves at most its rate limit in one step
    assert x[2] == pytest.approx(math.radians(S.servo_rate_limit_deg_s) * 0.001)
    for _ in range(3000):
        x = act.step()
    assert x[0] == pytest.approx(P.rotors.thrust_max_n, rel=1e-6)
    assert x[2] == pytest.approx(S.servo_limit_rad, rel=1e-6)


@pytest.mark.parametrize("override, key", [
    ({"body": {"mass_kg": 1e-6}}, "body.mass_kg"),  # was a NaN wrench that killed the loop
    ({"body": {"inertia_kg_m2": [1e-9, 7.5e-3, 7.0e-3]}}, "body.inertia_kg_m2[0]"),
    ({"body": {"mass_kg": 3.0, "inertia_kg_m2": [0.03, 0.03, 0.03]}}, "rotors.thrust_max_n"),  # cannot hover
    ({"rotors": {"thrust_min_n": 5.0}}, "rotors.thrust_min_n"),  # idle thrust lifts it
    ({"rotors": {"motor_time_constant_s": 1e-9}}, "rotors.motor_time_constant_s"),
    ({"surfaces": {"kcs_per_rad": 1e6}}, "surfaces.kcs_per_rad"),
    ({"sensors": {"mocap_rate_hz": 1e9}}, "sensors.mocap_rate_hz"),
    ({"control": {"rate_kp": [1e9, 0.27, 0.15]}}, "control.rate_kp[0]"),
])
def test_airframe_values_have_bounds_that_keep_the_simulation_finite(override, key):
    from floatgs.airframe.params import load_airframe
    from floatgs.config import ConfigError

    with pytest.raises(ConfigError) as exc:
        load_airframe(overrides=override)
    assert exc.value.key == key, str(exc.value)


def test_near_hull_takes_the_points_within_the_margin_of_the_hull():
    from floatgs.airframe.geometry import near_hull

    params = load_airframe()
    b = params.body
    front, side, top = 0.5 * b.hull_depth_m, 0.5 * b.hull_width_m, 0.5 * b.hull_height_m
    points = np.array([
        [front + 0.005, 0.0, 0.0],  # 5 mm in front of the hull's front face
        [front + 0.02, 0.0, 0.0],  # 2 cm in front
        [0.0, -side - 0.008, 0.1],  # 8 mm beside it
        [0.0, 0.0, top + 0.012],  # 12 mm above it
        [front, side, 0.0],  # the box's corner, cut off by the circumscribed circle
        [0.0, 0.0, 0.0],  # inside
    ])
    assert near_hull(points, params, 0.01).tolist() == [True, False, True, False, False, True]
    assert near_hull(points, params, 0.0).tolist() == [False, False, False, False, False, True]
