"""The ground station's view of a real (or SITL) drone: `MavlinkVehicle` implements `Vehicle`.

One I/O thread owns the connection: it reads and decodes telemetry, sends HEARTBEAT at 1 Hz,
streams the position + attitude setpoint at a fixed rate while the vehicle is armed and this ground
station is in control, declares the link lost after `link_timeout_s` without a vehicle heartbeat
(streaming stops, control is dropped) and reopens the port by itself (TCP, serial). Commands (arm,
disarm, mode) run in the caller's thread: COMMAND_LONG, then wait for the matching COMMAND_ACK,
with a timeout and retries; they may block for a few seconds.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any

from floatgs.link import frames, protocol
from floatgs.link.codec import Endpoint, mavlink, parse_url
from floatgs.link.signing import key_from_passphrase
from floatgs.link.telemetry import TelemetryDecoder
from floatgs.link.tlog import session_path
from floatgs.vehicle import CommandResult, FlightMode, Setpoint, VehicleState, checked_setpoint

GCS_SYSTEM_ID = 255
GCS_COMPONENT_ID = 190  # MAV_COMP_ID_MISSIONPLANNER


class _AckWait:
    def __init__(self, command: int) -> None:
        self.command = command
        self.event = threading.Event()
        self.result: int | None = None


class MavlinkVehicle:
    """A drone behind a MAVLink connection string (udpin:, udpout:, tcp:, serial device[,baud])."""

    def __init__(self, url: str, signing_passphrase: str | None = None, tlog_dir: str | None = None, *,
                 setpoint_rate_hz: float = 20.0, link_timeout_s: float = 2.0, command_timeout_s: float = 1.0,
                 command_retries: int = 3, system_id: int = GCS_SYSTEM_ID) -> None:
        parse_url(url)  # a bad string fails here, naming it
        if not setpoint_rate_hz > 0:
            raise ValueError(f"setpoint_rate_hz: must be positive, got {setpoint_rate_hz}")
        self.url = url
        self._key = key_from_passphrase(signing_passphrase) if signing_passphrase else None
        self.tlog_path = str(session_path(tlog_dir)) if tlog_dir else None
        self.setpoint_period_s = 1.0 / setpoint_rate_hz
        self.link_timeout_s = link_timeout_s
        self.command_timeout_s = command_timeout_s
        self.command_retries = command_retries
        self.system_id = system_id
        self.decoder = TelemetryDecoder()
        self._endpoint: Endpoint | None = None
        self._lock = threading.Lock()  # guards the fields shared with callers below
        self._cmd_lock = threading.Lock()  # one command in flight at a time
        self._ack: _AckWait | None = None
        self._state = VehicleState(link_ok=False, status_text="connecting")
        self._status: dict[str, Any] = {"connected": False, "heartbeat_age_s": math.inf, "packet_loss_pct": 0.0,
                                        "vehicle_detected": False, "autopilot": "", "message": "connecting"}
        self._setpoint: Setpoint | None = None
        self._in_control = False
        self._connected = False
        self._message = "connecting"
        self._loss_marks: list[tuple[float, int, int]] = []
        self.setpoints_sent = 0
        self.link_losses = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="mavlink-gcs", daemon=True)
        self._thread.start()

    # -- Vehicle interface ---------------------------------------------------------------------------
    def state(self) -> VehicleState:
        with self._lock:
            return self._state

    def link_status(self) -> dict[str, Any]:
        with self._lock:
            status = dict(self._status)
            status["message"], status["connected"] = self._message, self._connected
        status["heartbeat_age_s"] = time.monotonic() - self.decoder.last_heartbeat_s
        return status

    def arm(self) -> CommandResult:
        result = self._command(protocol.MAV_CMD_COMPONENT_ARM_DISARM, (1.0,), "arm",
                               lambda: self.state().armed)
        if result.accepted:
            with self._lock:  # hold where it is until the user commands a setpoint
                self._setpoint, self._in_control = None, False
        return result

    def disarm(self) -> CommandResult:
        result = self._command(protocol.MAV_CMD_COMPONENT_ARM_DISARM, (0.0,), "disarm",
                               lambda: not self.state().armed)
        if result.accepted:
            with self._lock:
                self._setpoint, self._in_control = None, False
        return result

    def set_control_mode(self, mode: FlightMode | str) -> CommandResult:
        m = FlightMode.parse(mode)
        custom = protocol.encode_custom_mode(m)
        return self._command(protocol.MAV_CMD_DO_SET_MODE,
                             (float(protocol.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(custom)), f"mode {m.value}",
                             lambda: (not self.decoder.is_float) or self.state().mode is m)

    def set_setpoint(self, setpoint: Setpoint) -> CommandResult:
        checked_setpoint(setpoint)
        with self._lock:
            if not self._connected:
                return CommandResult(False, "link lost: setpoint not sent")
            if not self.decoder.armed:
                return CommandResult(False, "disarmed: setpoints stream only while armed")
            self._setpoint, self._in_control = setpoint, True
        self._send_setpoint(setpoint)  # now, for latency; the I/O loop repeats it at the stream rate
        return CommandResult(True, "setpoint")

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=3.0)
        if self._endpoint is not None:
            self._endpoint.close()
            self._endpoint = None

    def __enter__(self) -> MavlinkVehicle:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # -- commands ------------------------------------------------------------------------------------
    def _command(self, command: int, params: tuple[float, ...], label: str, done: Any) -> CommandResult:
        with self._cmd_lock:
            ep = self._endpoint
            if ep is None or self.decoder.target is None:
                return CommandResult(False, f"{label}: no vehicle detected")
            if not self._connected:
                return CommandResult(False, f"{label}: link lost")
            p = list(params) + [0.0] * (7 - len(params))
            wait = _AckWait(command)
            self._ack = wait
            try:
                result = None
                for attempt in range(max(1, self.command_retries)):
                    sysid, compid = self.decoder.target
                    ep.send(mavlink().MAVLink_command_long_message(sysid, compid, command, attempt, *p))
                    deadline = time.monotonic() + self.command_timeout_s
                    while time.monotonic() < deadline:
                        if wait.event.wait(max(0.0, deadline - time.monotonic())):
                            result = wait.result
                            if result == mavlink().MAV_RESULT_IN_PROGRESS:
                                wait.event.clear()
                                deadline = time.monotonic() + self.command_timeout_s
                                continue
                            break
                    if result is not None:
                        break
            finally:
                self._ack = None
            if result is None:
                return CommandResult(False, f"{label}: no COMMAND_ACK after {max(1, self.command_retries)} tries")
            if result != mavlink().MAV_RESULT_ACCEPTED:
                name = mavlink().enums["MAV_RESULT"][result].name if result in mavlink().enums["MAV_RESULT"] \
                    else str(result)
                return CommandResult(False, f"{label}: {name.removeprefix('MAV_RESULT_')}")
            deadline = time.monotonic() + 1.5  # the vehicle reports the change in its next heartbeat
            while not done() and time.monotonic() < deadline:
                time.sleep(0.01)
            return CommandResult(True, f"{label}: accepted" + ("" if done() else " (not yet reported)"))

    def _send_setpoint(self, sp: Setpoint) -> None:
        ep, target = self._endpoint, self.decoder.target
        if ep is None or target is None:
            return
        mav = mavlink()
        t_ms = int(time.monotonic() * 1000) & 0xFFFFFFFF
        n, e, d = frames.enu_to_ned(sp.position_m)
        yaw = frames.yaw_enu_to_ned(sp.attitude_rpy_rad[2])
        from floatgs.vehicle import rpy_to_quat

        q = frames.quat_enu_flu_to_ned_frd(rpy_to_quat(*sp.attitude_rpy_rad))
        ep.send(mav.MAVLink_set_position_target_local_ned_message(
            t_ms, target[0], target[1], protocol.MAV_FRAME_LOCAL_NED, protocol.POSITION_TYPE_MASK,
            n, e, d, 0, 0, 0, 0, 0, 0, yaw, 0))
        ep.send(mav.MAVLink_set_attitude_target_message(t_ms, target[0], target[1], protocol.ATTITUDE_TYPE_MASK,
                                                        q, 0, 0, 0, 0))
        self.setpoints_sent += 1

    # -- the I/O loop --------------------------------------------------------------------------------
    def _open(self) -> bool:
        try:
            self._endpoint = Endpoint(self.url, self.system_id, GCS_COMPONENT_ID, self._key, self.tlog_path)
            if self.decoder.target is None:
                self._set_message(f"opened {self.url}; waiting for a vehicle heartbeat")
            return True
        except (OSError, ValueError) as exc:
            lost = "link lost; " if self.link_losses and not self._connected else ""
            self._set_message(f"{lost}cannot open {self.url}: {exc}; retrying")
            return False

    def _reopen(self) -> None:
        if self._endpoint is not None:
            self._endpoint.close()
            self._endpoint = None
        if not self._connected:
            self.decoder.target = None  # lock onto whichever vehicle answers on the new connection

    def _run(self) -> None:
        next_hb = next_sp = next_status = 0.0
        last_reopen = time.monotonic()
        reopenable = not self.url.startswith(("udpin:", "udpout:", "udp:", "udpbcast:"))
        while not self._stop.is_set():
            if self._endpoint is None and not self._open():
                now = time.monotonic()
                self._watch_link(now)
                self._publish(now)
                self._stop.wait(1.0)
                continue
            ep = self._endpoint
            now = time.monotonic()
            try:
                ep.wait(max(0.0, min(next_hb, next_sp, next_status) - now))
                for msg in ep.receive():
                    if self._handle(msg):
                        next_status = 0.0  # a heartbeat: publish arming / mode changes at once
                        if self.decoder.heartbeats == 1:
                            next_hb = 0.0  # introduce ourselves at once (a udpin port learns its peer now)
                now = time.monotonic()
                if now >= next_hb:
                    next_hb = now + 1.0
                    ep.send(mavlink().MAVLink_heartbeat_message(
                        protocol.MAV_TYPE_GCS, protocol.MAV_AUTOPILOT_INVALID, 0, 0, mavlink().MAV_STATE_ACTIVE, 3))
                self._watch_link(now)
                if now >= next_sp:
                    next_sp = now + self.setpoint_period_s
                    with self._lock:
                        sp = self._setpoint if (self._in_control and self._connected and self.decoder.armed) else None
                    if sp is not None:
                        self._send_setpoint(sp)
                if now >= next_status:
                    next_status = now + 0.05
                    self._publish(now)
                if reopenable and not self._connected and now - last_reopen > 3.0:
                    last_reopen = now
                    self._reopen()
            except Exception as exc:  # noqa: BLE001 - a dead port (TCP reset, unplugged serial) is reopened
                self._set_message(f"link error: {exc}; reopening")
                self._reopen()
                self._stop.wait(1.0)
        self._publish(time.monotonic())

    def _handle(self, msg: Any) -> bool:
        """Decode one message; True if it was the vehicle's heartbeat."""
        if not self.decoder.handle(msg):
            return False
        mtype = msg.get_type()
        if mtype == "COMMAND_ACK":
            wait = self._ack
            if wait is not None and msg.command == wait.command:
                wait.result = msg.result
                wait.event.set()
        return mtype == "HEARTBEAT"

    def _watch_link(self, now: float) -> None:
        age = now - self.decoder.last_heartbeat_s
        alive = age < self.link_timeout_s
        if alive and not self._connected:
            with self._lock:
                self._connected = True
            self._set_message("connected" if self.link_losses == 0 else
                              "link restored; send a setpoint to take control again")
        elif not alive and self._connected:
            with self._lock:
                self._connected, self._in_control = False, False
            self.link_losses += 1
            self._set_message(f"link lost: no heartbeat for {age:.1f} s; setpoints stopped, reconnecting")

    def _set_message(self, text: str) -> None:
        with self._lock:
            self._message = text

    def _packet_loss(self, now: float) -> float:
        conn = self._endpoint.conn if self._endpoint is not None else None
        if conn is None:
            return 0.0
        self._loss_marks.append((now, conn.mav_loss, conn.mav_count))
        while len(self._loss_marks) > 2 and now - self._loss_marks[0][0] > 5.0:
            self._loss_marks.pop(0)
        _, loss0, count0 = self._loss_marks[0]
        lost, got = conn.mav_loss - loss0, conn.mav_count - count0
        return 100.0 * lost / (lost + got) if lost + got > 0 else 0.0

    def _publish(self, now: float) -> None:
        d = self.decoder
        loss = self._packet_loss(now)
        with self._lock:
            connected, message = self._connected, self._message
        override = "" if connected or d.target is None else "link lost"
        state = d.vehicle_state(link_ok=connected, status_override=override)
        status = {"connected": connected, "heartbeat_age_s": now - d.last_heartbeat_s, "packet_loss_pct": loss,
                  "vehicle_detected": d.target is not None, "autopilot": d.autopilot_name(), "message": message}
        with self._lock:
            self._state, self._status = state, status
