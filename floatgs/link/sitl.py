"""`SitlServer`: a `SimulatedVehicle` behind a MAVLink endpoint, speaking docs/mavlink.md.

It only uses the vehicle's public interface (state, arm, disarm, set_control_mode, set_setpoint), the way
firmware would drive its controller. One thread: send the telemetry that is due, wait for input
until the next message is due, decode and act on what arrived, run the link-loss failsafe.
A malformed or unexpected packet is counted and dropped, never acted on.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import Any

from floatgs.link import frames, protocol
from floatgs.link import sitl_telemetry as tm
from floatgs.link.battery import Battery
from floatgs.link.codec import Endpoint, mavlink
from floatgs.link.config import SitlConfig, load_sitl_config
from floatgs.link.failsafe import Failsafe
from floatgs.link.signing import key_from_passphrase
from floatgs.vehicle import FlightMode, Setpoint, VehicleState, quat_to_rpy

GROUND_CLEARANCE_M = 0.146
_CONTROLLERS = {protocol.MAV_TYPE_GCS, 18}  # heartbeats that keep the link alive: GCS, onboard controller
_POS_LIMIT_M = 1000.0


class SitlServer:
    """Serve `vehicle` on `url` (default: send to a ground station listening on UDP 14550)."""

    def __init__(self, vehicle: Any, url: str = "udpout:127.0.0.1:14550", signing_passphrase: str | None = None,
                 config: SitlConfig | None = None, failsafe_land_s: float | None = None,
                 system_id: int = 1, component_id: int = 1, tlog_path: str | None = None) -> None:
        self.vehicle = vehicle
        self.config = config or load_sitl_config()
        fs = self.config.failsafe
        self.failsafe = Failsafe(fs.link_timeout_s, fs.land_after_s if failsafe_land_s is None else failsafe_land_s)
        self.system_id, self.component_id = system_id, component_id
        key = key_from_passphrase(signing_passphrase) if signing_passphrase else None
        self.endpoint = Endpoint(url, system_id, component_id, key, tlog_path)
        self.mav = mavlink()
        params = getattr(getattr(vehicle, "sim", None), "params", None)
        if params is None:
            from floatgs.airframe.params import load_airframe

            params = load_airframe()
        self.thrust_max_n = params.rotors.thrust_max_n
        self.servo_limit_rad = math.radians(params.surfaces.servo_limit_deg)
        self.battery = Battery(self.config.battery, params.rotors.radius_m, params.rotors.air_density_kg_m3)
        self.last_gcs_heartbeat_s = -math.inf
        self.gcs_heartbeats = 0
        self.setpoints_received = 0
        self.setpoints_ignored = 0
        self.commands: list[tuple[int, int]] = []  # (command, MAV_RESULT) in order
        self.setpoint_listeners: list[Callable[[Setpoint, float], None]] = []  # f(setpoint, perf_counter time)
        self._sp_pos: tuple[float, float, float] | None = None
        self._sp_yaw: float | None = None
        self._sp_rpy: tuple[float, float, float] | None = None
        self._sp_rpy_s = -math.inf
        self._last_text = ""
        self._hb_soon: float | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        r = self.config.telemetry
        self._streams: list[list[Any]] = [  # [period_s, next_due_s, send(state)]
            [1.0 / r.heartbeat_hz, 0.0, lambda st: tm.heartbeat(self.mav, st, self.failsafe.state)],
            [1.0 / r.attitude_quaternion_hz, 0.0, lambda st: tm.attitude_quaternion(self.mav, st)],
            [1.0 / r.attitude_hz, 0.0, lambda st: tm.attitude(self.mav, st)],
            [1.0 / r.local_position_ned_hz, 0.0, lambda st: tm.local_position_ned(self.mav, st)],
            [1.0 / r.position_target_local_ned_hz, 0.0, lambda st: tm.position_target_local_ned(self.mav, st)],
            [1.0 / r.attitude_target_hz, 0.0, lambda st: tm.attitude_target(self.mav, st)],
            [1.0 / r.actuator_output_status_hz, 0.0, lambda st: tm.actuator_output_status(self.mav, st)],
            [1.0 / r.servo_output_raw_hz, 0.0,
             lambda st: tm.servo_output_raw(self.mav, st, self.thrust_max_n, self.servo_limit_rad)],
            [1.0 / r.named_values_hz, 0.0, lambda st: tm.mode_blend(self.mav, st)],
            [1.0 / r.named_values_hz, 0.0, lambda st: tm.saturation(self.mav, st)],
            [1.0 / r.battery_status_hz, 0.0, lambda st: tm.battery_status(self.mav, self.battery)],
            [1.0 / r.sys_status_hz, 0.0, lambda st: tm.sys_status(self.mav, self.battery,
                                                                    self.endpoint.packet_loss_pct(),
                                                                    self.endpoint.bad_packets)],
        ]

    # -- lifecycle -----------------------------------------------------------------------------------
    def start(self) -> None:
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self.run, name="sitl-link", daemon=True)
            self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=3.0)
            self._thread = None

    def close(self) -> None:
        self.stop()
        self.endpoint.close()

    @property
    def gcs_connected(self) -> bool:
        return self.failsafe.link_ok(time.monotonic(), self.last_gcs_heartbeat_s)

    def run(self) -> None:
        """The server loop (returns when stopped)."""
        last = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            st = self.vehicle.state()
            self.battery.step(now - last, (st.actuators.f1_n, st.actuators.f2_n), st.armed)
            last = now
            self._failsafe_step(now, st)
            self._send_due(now, st)
            next_due = min(s[1] for s in self._streams)
            if self._hb_soon is not None:
                next_due = min(next_due, self._hb_soon)
            self.endpoint.wait(min(0.02, max(0.0, next_due - time.monotonic())))
            try:
                messages = self.endpoint.receive()
            except OSError:
                messages = []
            for msg in messages:
                try:
                    self._handle(msg, time.monotonic())
                except Exception:  # noqa: BLE001 - a message we cannot act on is dropped, never fatal
                    self.endpoint.bad_packets += 1

    # -- output --------------------------------------------------------------------------------------
    def _send(self, msg: Any) -> None:
        self.endpoint.send(msg)

    def _send_due(self, now: float, st: VehicleState) -> None:
        if self._hb_soon is not None and now >= self._hb_soon:
            self._hb_soon = None
            self._streams[0][1] = now  # heartbeat now, then 1 Hz again
        for stream in self._streams:
            period, due, make = stream
            if now >= due:  # keep the rate through scheduling jitter; after a long stall, restart the grid
                stream[1] = due + period if now - due < 3.0 * period else now + period
                self._send(make(st))
        if st.status_text and st.status_text != self._last_text:
            self._last_text = st.status_text
            severity = self.mav.MAV_SEVERITY_CRITICAL if "failsafe" in st.status_text.lower() \
                else self.mav.MAV_SEVERITY_INFO
            self._send(tm.statustext(self.mav, st.status_text, severity))

    def _status(self, text: str) -> None:
        if hasattr(self.vehicle, "status_text"):
            self.vehicle.status_text = text  # shown in the vehicle's next snapshot and sent as STATUSTEXT

    # -- failsafe ------------------------------------------------------------------------------------
    def _failsafe_step(self, now: float, st: VehicleState) -> None:
        event = self.failsafe.update(now, self.last_gcs_heartbeat_s, st.armed)
        x, y, z = st.position_m
        yaw = st.rpy_rad[2]
        if event == "hold":
            self.vehicle.set_setpoint(Setpoint((x, y, z), (0.0, 0.0, yaw)))
            self._status("failsafe: link lost, holding position")
            self._hb_soon = now
        elif event == "land":
            self.vehicle.set_setpoint(Setpoint((x, y, GROUND_CLEARANCE_M - 0.05), (0.0, 0.0, yaw)))
            self._status("failsafe: landing")
            self._hb_soon = now
        elif self.failsafe.state == protocol.GUIDANCE_LAND and st.armed:
            fs = self.config.failsafe
            if z < GROUND_CLEARANCE_M + fs.landed_height_m and math.hypot(*st.velocity_m_s) < fs.landed_speed_m_s:
                self.vehicle.disarm()
                self._status("failsafe: landed, disarmed")
                self._hb_soon = now + 0.05

    # -- input ---------------------------------------------------------------------------------------
    def _for_us(self, msg: Any) -> bool:
        return msg.target_system in (0, self.system_id) and msg.target_component in (0, self.component_id)

    def _handle(self, msg: Any, now: float) -> None:
        mtype = msg.get_type()
        if msg.get_srcSystem() == self.system_id:
            return  # our own packets echoed back, or a peer misconfigured with our id
        if mtype == "HEARTBEAT":
            if msg.type in _CONTROLLERS:
                self.last_gcs_heartbeat_s = now
                self.gcs_heartbeats += 1
        elif mtype in ("COMMAND_LONG", "COMMAND_INT"):
            if self._for_us(msg):
                self.last_gcs_heartbeat_s = now  # a command proves the link as well as a heartbeat
                self._command(msg)
        elif mtype == "SET_MODE":
            if msg.target_system == self.system_id:
                self._set_mode(float(msg.base_mode), float(msg.custom_mode))
        elif mtype == "SET_POSITION_TARGET_LOCAL_NED":
            if self._for_us(msg):
                self._position_target(msg, now)
        elif mtype == "SET_ATTITUDE_TARGET":
            if self._for_us(msg):
                self._attitude_target(msg, now)

    def _command(self, msg: Any) -> None:
        mav = self.mav
        cmd = msg.command
        if cmd == protocol.MAV_CMD_COMPONENT_ARM_DISARM:
            result = self._arm_disarm(msg.param1)
        elif cmd == protocol.MAV_CMD_DO_SET_MODE:
            result = self._set_mode(msg.param1, msg.param2)
        else:
            result = mav.MAV_RESULT_UNSUPPORTED
        self.commands.append((cmd, result))
        del self.commands[:-100]
        self._send(mav.MAVLink_command_ack_message(cmd, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))

    def _arm_disarm(self, param1: float) -> int:
        mav = self.mav
        if param1 == 1.0:
            self.vehicle.arm()
            self.failsafe.resume()
        elif param1 == 0.0:
            self.vehicle.disarm()
        else:
            return mav.MAV_RESULT_DENIED
        self._hb_soon = time.monotonic() + 0.03
        return mav.MAV_RESULT_ACCEPTED

    def _set_mode(self, base_mode: float, custom_mode: float) -> int:
        mav = self.mav
        if not math.isfinite(base_mode) or not int(base_mode) & protocol.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return mav.MAV_RESULT_DENIED
        decoded = protocol.decode_custom_mode(custom_mode, strict=False)
        if decoded is None:
            return mav.MAV_RESULT_DENIED
        mode: FlightMode = decoded[0]
        self.vehicle.set_control_mode(mode)
        self._hb_soon = time.monotonic() + 0.03
        return mav.MAV_RESULT_ACCEPTED

    def _position_target(self, msg: Any, now: float) -> None:
        mask = msg.type_mask
        values = (msg.x, msg.y, msg.z, msg.yaw)
        if (msg.coordinate_frame != protocol.MAV_FRAME_LOCAL_NED or mask & 7
                or not all(math.isfinite(v) and abs(v) < _POS_LIMIT_M for v in values)):
            self.setpoints_ignored += 1
            return
        self._sp_pos = frames.ned_to_enu((msg.x, msg.y, msg.z))
        self._sp_yaw = None if mask & protocol.POS_IGNORE_YAW else frames.yaw_ned_to_enu(msg.yaw)
        self._apply_setpoint(now)

    def _attitude_target(self, msg: Any, now: float) -> None:
        q = tuple(msg.q)
        norm = math.sqrt(sum(c * c for c in q)) if all(math.isfinite(c) for c in q) else math.nan
        if msg.type_mask & protocol.ATT_IGNORE_ATTITUDE or not 0.9 < norm < 1.1:
            self.setpoints_ignored += 1
            return
        self._sp_rpy = quat_to_rpy(frames.quat_ned_frd_to_enu_flu(q))
        self._sp_rpy_s = now
        self._apply_setpoint(now)

    def _apply_setpoint(self, now: float) -> None:
        st = self.vehicle.state()
        if not st.armed:
            self.setpoints_ignored += 1
            return
        if self.failsafe.active:
            if not self.failsafe.link_ok(now, self.last_gcs_heartbeat_s):
                self.setpoints_ignored += 1
                return
            self.failsafe.resume()
            self._status("failsafe cleared: following setpoints")
            self._hb_soon = now
        pos = self._sp_pos if self._sp_pos is not None else st.position_m
        if self._sp_rpy is not None and now - self._sp_rpy_s < 1.0:
            rpy = self._sp_rpy
        else:
            rpy = (0.0, 0.0, self._sp_yaw if self._sp_yaw is not None else st.rpy_rad[2])
        sp = Setpoint(pos, rpy)
        self.vehicle.set_setpoint(sp)
        self.setpoints_received += 1
        t = time.perf_counter()
        for listener in self.setpoint_listeners:
            listener(sp, t)
