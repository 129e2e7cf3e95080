"""ENU/FLU ↔ NED/FRD conversion, the FLOAT mode encoding and the link's pure parts."""

from __future__ import annotations

import math
import random

import pytest

from floatgs.airframe.params import load_airframe
from floatgs.config import ConfigError
from floatgs.control.so3 import quat_mul, quat_to_rpy, rpy_to_quat
from floatgs.link import frames, protocol
from floatgs.link import sitl_telemetry as tm
from floatgs.link.battery import battery_report
from floatgs.link.codec import mavlink, parse_url
from floatgs.link.config import load_sitl_config
from floatgs.link.failsafe import Failsafe
from floatgs.link.signing import key_from_passphrase
from floatgs.sim.vehicle import SimulatedVehicle
from floatgs.vehicle import FlightMode, VehicleState


def _rot(q, v):
    """Rotate v by unit quaternion q (w, x, y, z)."""
    w, x, y, z = q
    p = quat_mul(quat_mul(q, (0.0, *v)), (w, -x, -y, -z))
    return p[1:]


def _same_rotation(a, b, tol=1e-9):
    return abs(abs(sum(x * y for x, y in zip(a, b, strict=True))) - 1.0) < tol


def test_world_vectors():
    assert frames.enu_to_ned((1.0, 2.0, 3.0)) == (2.0, 1.0, -3.0)  # east 1, north 2, up 3
    assert frames.ned_to_enu((2.0, 1.0, -3.0)) == (1.0, 2.0, 3.0)
    assert frames.flu_to_frd((1.0, 2.0, 3.0)) == (1.0, -2.0, -3.0)
    assert frames.frd_to_flu((1.0, -2.0, -3.0)) == (1.0, 2.0, 3.0)


def test_headings_and_known_attitudes():
    # facing north in ENU (yaw 90°) is heading 0 in NED; facing east (yaw 0) is heading 90°
    assert frames.yaw_enu_to_ned(math.pi / 2) == pytest.approx(0.0)
    assert frames.yaw_enu_to_ned(0.0) == pytest.approx(math.pi / 2)
    assert frames.yaw_ned_to_enu(-math.pi / 2) == pytest.approx(math.pi)  # facing west
    assert _same_rotation(frames.quat_enu_flu_to_ned_frd(rpy_to_quat(0, 0, math.pi / 2)), (1, 0, 0, 0))
    # ENU level, facing east: the NED attitude is a 90° yaw
    assert _same_rotation(frames.quat_enu_flu_to_ned_frd((1, 0, 0, 0)), rpy_to_quat(0, 0, math.pi / 2))
    # nose down is +pitch in FLU/ENU and -pitch in FRD/NED; the body x axis points down in both
    q_enu = rpy_to_quat(0.0, 0.3, 0.0)
    nose_enu = _rot(q_enu, (1, 0, 0))
    assert nose_enu[2] < 0
    q_ned = frames.quat_enu_flu_to_ned_frd(q_enu)
    nose_ned = _rot(q_ned, (1, 0, 0))
    assert nose_ned[2] > 0 and quat_to_rpy(q_ned)[1] == pytest.approx(-0.3)
    assert frames.enu_to_ned(nose_enu) == pytest.approx(nose_ned)


def test_quaternion_maps_vectors_consistently_and_round_trips():
    rng = random.Random(3)
    for _ in range(200):
        q = frames._canonical(tuple(rng.gauss(0, 1) for _ in range(4)))
        v_body = tuple(rng.uniform(-1, 1) for _ in range(3))
        q_ned = frames.quat_enu_flu_to_ned_frd(q)
        # the same physical vector: rotate in floatgs frames, then convert == convert, then rotate in MAVLink's
        assert frames.enu_to_ned(_rot(q, v_body)) == pytest.approx(_rot(q_ned, frames.flu_to_frd(v_body)), abs=1e-12)
        assert _same_rotation(frames.quat_ned_frd_to_enu_flu(q_ned), q)
        # Euler angles map as (φ, -θ, π/2 - ψ), both ways
        rpy = quat_to_rpy(q)
        rpy_ned = frames.rpy_enu_to_ned(rpy)
        assert _same_rotation(rpy_to_quat(*rpy_ned), q_ned, 1e-9)
        back = frames.rpy_ned_to_enu(rpy_ned)
        assert [math.remainder(a - b, 2 * math.pi) for a, b in zip(back, rpy, strict=True)] == pytest.approx([0] * 3)
        p = tuple(rng.uniform(-50, 50) for _ in range(3))
        assert frames.ned_to_enu(frames.enu_to_ned(p)) == pytest.approx(p)
        assert frames.frd_to_flu(frames.flu_to_frd(p)) == pytest.approx(p)


def test_bad_quaternion_is_named():
    with pytest.raises(ValueError, match="quaternion"):
        frames.quat_enu_flu_to_ned_frd((0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="quaternion"):
        frames.quat_ned_frd_to_enu_flu((math.nan, 0.0, 0.0, 1.0))


def test_custom_mode_encoding():
    fa, ua = protocol.encode_custom_mode("fa"), protocol.encode_custom_mode(FlightMode.UNDERACTUATED)
    assert (fa, ua) == (0x460001, 0x460002) and ua < 2 ** 24  # exact as a float32 command parameter
    assert protocol.decode_custom_mode(float(ua)) == (FlightMode.UNDERACTUATED, 0)
    assert protocol.decode_custom_mode(protocol.encode_custom_mode("fa", 2)) == (FlightMode.FULLY_ACTUATED, 2)
    assert protocol.mode_name(protocol.encode_custom_mode("ua", 1)) == "ua/failsafe-hold"
    assert protocol.decode_custom_mode(2) is None  # ArduCopter's ALT_HOLD is not a FLOAT mode ...
    assert protocol.decode_custom_mode(2, strict=False) == (FlightMode.UNDERACTUATED, 0)  # ... unless typed bare
    for bad in (0x460003, 0x470001, 0x460601, -1, 2 ** 24 + 1, 1.5, math.nan):
        assert protocol.decode_custom_mode(bad) is None
    assert protocol.is_float_heartbeat(0, 3, fa) and not protocol.is_float_heartbeat(12, 3, fa)
    with pytest.raises(ValueError, match="guidance"):
        protocol.encode_custom_mode("fa", 7)
    with pytest.raises(ValueError, match="mode"):
        protocol.encode_custom_mode("acro")


def test_pwm_scaling_round_trips_and_clamps():
    assert protocol.thrust_to_pwm(6.0, 12.0) == 1500 and protocol.pwm_to_thrust(1500, 12.0) == 6.0
    assert protocol.thrust_to_pwm(20.0, 12.0) == 2000 and protocol.thrust_to_pwm(-1.0, 12.0) == 1000
    lim = math.radians(25)
    assert protocol.pwm_to_angle(protocol.angle_to_pwm(-lim / 2, lim), lim) == pytest.approx(-lim / 2, abs=2e-3)
    assert protocol.angle_to_pwm(1.0, lim) == 2000


def test_connection_strings():
    assert parse_url("udpin:0.0.0.0:14550") == ("udpin:0.0.0.0:14550", None)
    assert parse_url("tcp:127.0.0.1:5760")[1] is None
    assert parse_url("/dev/ttyUSB0,57600") == ("/dev/ttyUSB0", 57600)
    assert parse_url("/dev/ttyACM0") == ("/dev/ttyACM0", None)
    for bad, match in (("", "empty"), ("udpin:14550", "HOST:PORT"), ("udpout:host:99999", "HOST:PORT"),
                       ("bluetooth:x", "unknown"), ("/dev/ttyUSB0,fast", "baud")):
        with pytest.raises(ValueError, match=match):
            parse_url(bad)


def test_signing_key_and_config_errors(tmp_path):
    key = key_from_passphrase("float")
    assert len(key) == 32 and key != key_from_passphrase("Float")
    with pytest.raises(ValueError, match="signing_passphrase"):
        key_from_passphrase("")
    cfg = load_sitl_config()
    assert cfg.telemetry.attitude_quaternion_hz >= 50 and cfg.telemetry.local_position_ned_hz >= 30
    text = (tmp_path / "x.toml")
    good = open(load_sitl_config.__globals__["DEFAULT_PATH"]).read()
    text.write_text(good.replace("link_timeout_s = 2.0", "link_timeout_s = -2.0"))
    with pytest.raises(ConfigError, match=r"x\.toml: failsafe\.link_timeout_s"):
        load_sitl_config(text)
    text.write_text(good.replace("heartbeat_hz = 1.0", "heartbeat_hz = 1.0\nbeat_hz = 2.0"))
    with pytest.raises(ConfigError, match=r"telemetry\.beat_hz: unknown key"):
        load_sitl_config(text)


def test_failsafe_state_machine():
    fs = Failsafe(link_timeout_s=2.0, land_after_s=3.0)
    assert fs.update(10.0, 9.0, armed=True) is None and not fs.active
    assert fs.update(11.5, 9.0, armed=True) == "hold" and fs.state == protocol.GUIDANCE_HOLD
    assert fs.update(12.0, 12.0, armed=True) is None and fs.active  # the link alone does not end it
    assert fs.update(14.5, 12.0, armed=True) == "land" and fs.state == protocol.GUIDANCE_LAND
    assert fs.resume() and not fs.active
    fs.update(20.0, 0.0, armed=True)
    fs.update(21.0, 0.0, armed=False)
    assert not fs.active  # disarming resets
    with pytest.raises(ValueError, match="link_timeout_s"):
        Failsafe(0.0)


def test_battery_report_is_the_vehicles_pack():
    # a simulated hover: the SITL reports the vehicle's own pack (one battery model), I = P / V
    pack = load_airframe().power
    v = SimulatedVehicle(start_position=(0.0, 0.0, 1.0), armed=True)
    try:
        v.run_for(2.0)
        st = v.state()
    finally:
        v.close()
    b = battery_report(st, pack)
    assert b.known and b.voltage_v == st.battery_v < pack.cells * pack.cell_full_v
    assert 250.0 < st.power_w < 350.0 and b.current_a == pytest.approx(st.power_w / st.battery_v)
    assert 15.0 < b.current_a < 25.0  # a ~1 kg coaxial drone on 6-inch props
    assert b.used_mah == pytest.approx((1.0 - st.battery_soc) * pack.capacity_mah) and b.used_mah > 0.0
    assert b.energy_j == pytest.approx(st.energy_wh * 3600.0)
    assert b.cell_voltages_mv() == [round(1000 * st.battery_v / 4)] * 4 + [65535] * 6
    mav = mavlink()
    msg = _wire(tm.battery_status(mav, b))[0]
    assert msg.current_battery == round(100 * b.current_a) and msg.battery_remaining == round(100 * st.battery_soc)
    unknown = battery_report(VehicleState(), pack)  # no battery reported (NaN): MAVLink's "unknown"
    msg = _wire(tm.sys_status(mav, unknown, 0.0, 0))[0]
    assert (msg.voltage_battery, msg.current_battery, msg.battery_remaining) == (65535, -1, -1)


def _wire(*msgs, system_id=1):
    """Pack and parse back: messages as the ground station receives them (source ids set)."""
    from floatgs.link.codec import mavlink

    enc = mavlink().MAVLink(None, srcSystem=system_id, srcComponent=1)
    dec = mavlink().MAVLink(None)
    return [dec.parse_char(bytes(m.pack(enc))) for m in msgs]


def test_decoder_servo_outputs_statustext_and_targets():
    from floatgs.link.codec import mavlink
    from floatgs.link.telemetry import TelemetryDecoder

    m = mavlink()
    lim = math.radians(25)
    d = TelemetryDecoder(thrust_max_n=12.0, servo_limit_rad=lim)
    ua = protocol.encode_custom_mode("ua", protocol.GUIDANCE_HOLD)
    q_ref = frames.quat_enu_flu_to_ned_frd(rpy_to_quat(0.1, 0.0, 0.3))
    msgs = _wire(m.MAVLink_heartbeat_message(3, 0, 1 | 128, ua, 5, 3),
                 m.MAVLink_servo_output_raw_message(0, 0, 1500, 1250, 1750, 1500, 1000, 2000, 0, 0),
                 m.MAVLink_statustext_message(2, b"failsafe: link lost, holding position", 0, 0),
                 m.MAVLink_position_target_local_ned_message(0, 1, protocol.POSITION_TYPE_MASK, 1.0, 2.0, -3.0,
                                                             0, 0, 0, 0, 0, 0, 0, 0),
                 m.MAVLink_attitude_target_message(0, protocol.ATTITUDE_TYPE_MASK, q_ref, 0, 0, 0, 0))
    for msg in msgs:
        assert d.handle(msg, 0.0)
    assert d.is_float and d.armed and d.guidance == protocol.GUIDANCE_HOLD and d.mode_string() == "ua/failsafe-hold"
    st = d.vehicle_state(link_ok=True)
    assert st.mode is FlightMode.UNDERACTUATED and st.status_text.startswith("failsafe: link lost")
    assert st.actuator_commands.as_tuple() == pytest.approx((6.0, 3.0, lim / 2, 0.0, -lim, lim))
    assert st.reference_position_m == pytest.approx((2.0, 1.0, 3.0))
    assert quat_to_rpy(st.reference_quaternion_wxyz) == pytest.approx((0.1, 0.0, 0.3), abs=1e-6)
    # another system's traffic is counted and ignored
    other = _wire(m.MAVLink_heartbeat_message(3, 0, 0, 0, 3, 3), system_id=9)[0]
    assert not d.handle(other, 0.0) and d.armed


def test_decoder_survives_unusable_values():
    from floatgs.link.codec import mavlink
    from floatgs.link.telemetry import TelemetryDecoder

    m = mavlink()
    d = TelemetryDecoder()
    for msg in _wire(m.MAVLink_heartbeat_message(3, 0, 1, protocol.encode_custom_mode("fa"), 3, 3),
                     m.MAVLink_attitude_quaternion_message(0, 0.0, 0.0, 0.0, 0.0, 0, 0, 0),
                     m.MAVLink_attitude_quaternion_message(0, math.nan, 0.0, 0.0, 1.0, 0, 0, 0),
                     m.MAVLink_local_position_ned_message(0, 1.0, math.inf, 0.0, 0, 0, 0)):
        d.handle(msg, 0.0)
    st = d.vehicle_state(True)
    assert d.decode_errors == 3 and st.quaternion_wxyz == (1.0, 0.0, 0.0, 0.0) and st.position_m == (0.0, 0.0, 0.0)


def test_mode_blend_and_saturation_named_values():
    from floatgs.link.codec import mavlink
    from floatgs.link.telemetry import TelemetryDecoder

    assert protocol.encode_saturation("thrust, lateral") == 5 and protocol.decode_saturation(5) == "thrust, lateral"
    assert protocol.encode_saturation("") == 0 and protocol.decode_saturation(protocol.encode_saturation("gimbal")) \
        == "other"
    m = mavlink()
    d = TelemetryDecoder()
    for msg in _wire(m.MAVLink_heartbeat_message(3, 0, 1, protocol.encode_custom_mode("ua"), 3, 3),
                     m.MAVLink_named_value_float_message(0, b"mode_blend", 0.4),
                     m.MAVLink_named_value_int_message(0, b"saturation", 5)):
        d.handle(msg, 0.0)
    st = d.vehicle_state(True)
    assert st.mode_blend == pytest.approx(0.4) and st.saturated and st.saturation == "thrust, lateral"
