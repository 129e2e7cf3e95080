"""The control panel: status, control ownership, vehicle source, arming, mode and setpoint sliders.

Every callback goes through `guard`: a programmatic change (no client) is ignored, a client that
does not hold control is refused with a notification (and shared widgets snap back), and an
exception becomes a red notification while the loop goes on. Callbacks only call `Vehicle`
methods (which enqueue). Missions, scenes, recording and view options: `floatgs.ui.mission_panel`.
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import viser

from floatgs.ui.limits import parse_vector
from floatgs.ui.mission_panel import MissionPanel
from floatgs.ui.plots import LivePlots
from floatgs.ui.replay import ReplayPanel
from floatgs.ui.text import plain
from floatgs.vehicle import ControlModes, FlightMode, Setpoint, quat_to_rpy

if TYPE_CHECKING:
    from floatgs.ui.app import GroundStation

log = logging.getLogger("floatgs.ui")

FA_LABEL, UA_LABEL = "Fully-actuated", "Underactuated"
UA_HINT = "Underactuated: roll and pitch follow from the thrust direction, so their sliders are off."


def notify(client: Any, title: str, body: str, color: str = "blue", seconds: float = 5.0) -> None:
    if client is not None:
        client.add_notification(title, body, auto_close_seconds=seconds, color=color)


def link_status_text(status: dict) -> str:
    if not status:
        return ""
    ok = "connected" if status.get("connected") else "not connected"
    return (f"Link: **{ok}**, heartbeat {status.get('heartbeat_age_s', float('nan')):.1f} s ago, "
            f"loss {status.get('packet_loss_pct', float('nan')):.0f} %, "
            f"{status.get('autopilot', '') or 'no autopilot'} {status.get('message', '')}")


class Panels:
    """Builds the GUI of one `GroundStation` (server-scoped, shared by all browsers)."""

    def __init__(self, station: GroundStation) -> None:
        self.station = station
        gui = station.server.gui
        self.gui = gui
        self.control_labels: dict[int, Any] = {}
        self.setpoint_lock = threading.Lock()
        # Commands and a client's leaving are serialised: a command that was allowed has finished (and
        # a leaving holder's mission is then stopped) or it is refused because the holder has left.
        self.command_lock = threading.RLock()
        self.label_lock = threading.Lock()
        gui.main_panel.dock_left()
        gui.main_panel.set_width(390)

        self.status = gui.add_markdown("**floatgs** starting…", order=0)
        self.control_folder = gui.add_folder("Control", order=1)
        with self.control_folder:
            self.take_control = gui.add_button("Take control", icon=viser.Icon.HAND_STOP, order=1.1)
        with gui.add_folder("Vehicle", order=2):
            self.source = gui.add_dropdown("Source", ("Simulation", "MAVLink"), initial_value="Simulation")
            self.url = gui.add_text("Connection", "udpin:127.0.0.1:14550", visible=False,
                                    hint="pymavlink connection string of the drone (or of `floatgs sitl`)")
            self.passphrase = gui.add_text("Signing key", "", visible=False,
                                           hint="MAVLink 2 signing passphrase; empty: unsigned")
            self.connect = gui.add_button_group("Link", ("Connect", "Disconnect"), visible=False)
            self.link = gui.add_markdown("", visible=False)
            self.arm = gui.add_button_group("Arming", ("Arm", "Disarm"))
        with gui.add_folder("Mode", order=3):
            self.mode = gui.add_button_group("Flight mode", (FA_LABEL, UA_LABEL),
                                             hint="Switchable in flight; the switch is blended over ~1 s.")
            self.mode_hint = gui.add_markdown("", visible=False)
        with gui.add_folder("Setpoint", order=4):
            lo, hi = station.workspace.min_m, station.workspace.max_m
            self.pos = [gui.add_slider(f"{a} (m)", lo[i], hi[i], 0.01, min(max(0.0, lo[i]), hi[i]))
                        for i, a in enumerate("xyz")]
            lim = math.degrees(station.tilt.max_tilt_rad(0.0))
            self.att = [gui.add_slider(f"{a} (deg)", -r, r, 0.5, 0.0)
                        for a, r in (("roll", round(lim + 5)), ("pitch", round(lim + 5)), ("yaw", 180))]
            diag = math.degrees(station.tilt.max_tilt_rad(math.pi / 4))
            self.tilt_note = gui.add_markdown(
                f"Tilt the servos can hold: {lim:.1f}° in roll or pitch, {diag:.1f}° along a diagonal "
                "(from the airframe's allocation, 20 % reserve). Beyond that the value is clamped.")
            self.goto = gui.add_text("Go to x, y, z (m)", "0, 0, 1", hint="Type a position and press Go")
            self.setpoint_buttons = gui.add_button_group("Setpoint", ("Go", "Hold here"))
        self.mission_panel = MissionPanel(self)
        self.replay_panel = ReplayPanel(self)
        self.plot_panel = gui.add_panel()
        with self.plot_panel.add_tab("Live plots", viser.Icon.CHART_LINE):
            self.plots = LivePlots(gui, station.params)
        self.plot_panel.dock_right()
        self.plot_panel.set_width(470)

        self.take_control.on_click(self.guard(self._on_take_control, needs_control=False))
        self.source.on_update(self.guard(self._on_source))
        self.connect.on_click(self.guard(self._on_connect))
        self.arm.on_click(self.guard(self._on_arm))
        self.mode.on_click(self.guard(self._on_mode))
        for s in (*self.pos, *self.att):
            s.on_update(self.guard(self._on_slider, revert=self.sync_sliders))
        self.setpoint_buttons.on_click(self.guard(self._on_setpoint_button))
        self.shown_mode: FlightMode | None = None

    # -- plumbing --------------------------------------------------------------------------------
    def guard(self, fn: Callable[[Any], None], needs_control: bool = True,
              revert: Callable[[], None] | None = None) -> Callable[[Any], None]:
        def callback(event: Any) -> None:
            client = event.client
            if client is None:  # a value set by the server itself (slider sync)
                return
            try:
                with self.command_lock:
                    if needs_control:
                        verdict = self.station.ownership.check(event.client_id)
                        if not verdict.accepted:
                            notify(client, "Command refused", verdict.message, "yellow")
                            if revert is not None:
                                revert()
                            return
                    fn(event)
            except Exception as exc:
                log.exception("UI callback failed")
                try:
                    notify(client, "Error", plain(f"{type(exc).__name__}: {exc}"), "red", 8.0)
                    if revert is not None:
                        revert()
                except Exception:  # the client left meanwhile: the log has it
                    log.exception("telling the client about the failure failed")
        return callback

    def client_connected(self, client: Any) -> None:
        got = self.station.ownership.client_joined(client.client_id)
        self._add_control_label(client)
        if got:
            notify(client, "You have control", "You can arm and fly. Other browsers will watch.", "green")
        self.refresh_control_labels()

    def _add_control_label(self, client: Any) -> None:
        with self.label_lock, self.control_folder:  # clients connecting at once: one `with` at a time
            self.control_labels[client.client_id] = client.gui.add_markdown("", order=1.0)

    def client_disconnected(self, client: Any) -> None:
        self.control_labels.pop(client.client_id, None)
        with self.command_lock:  # after any command of this client that is running
            if self.station.ownership.client_left(client.client_id):
                # The holder left (maybe mid-command): hold the last safe setpoint and free the control.
                # Stopped even if it does not look running yet: its start may still be queued in the loop.
                self.station.missions.stop(self.station.vehicle)
                self.refresh_control_labels()

    def refresh_control_labels(self) -> None:
        holder = self.station.ownership.holder
        for cid, label in list(self.control_labels.items()):
            if holder == cid:
                text = "**You have control.** Your commands fly the vehicle."
            elif holder is None:
                text = "Nobody has control. Press **Take control** to fly."
            else:
                text = f"**Watching**: client #{holder} has control; your commands are refused."
            try:
                label.content = text
            except Exception:  # the client may be going away
                self.control_labels.pop(cid, None)

    # -- callbacks -------------------------------------------------------------------------------
    def _on_take_control(self, event: Any) -> None:
        previous = self.station.ownership.take(event.client_id)
        notify(event.client, "You have control", "Your commands now fly the vehicle.", "green")
        if previous is not None:
            for client in self.station.server.get_clients().values():
                if client.client_id == previous:
                    notify(client, "Control taken", f"Client #{event.client_id} took control; you are watching.",
                           "yellow")
        self.refresh_control_labels()

    def _on_source(self, event: Any) -> None:
        mav = self.source.value == "MAVLink"
        for w in (self.url, self.passphrase, self.connect, self.link):
            w.visible = mav
        if not mav and self.station.source != "Simulation":
            self._disconnect(event.client)

    def _on_connect(self, event: Any) -> None:
        if self.connect.value == "Disconnect":
            self._disconnect(event.client)
            return
        try:
            from floatgs.link.vehicle import MavlinkVehicle
        except ImportError:
            notify(event.client, "MAVLink unavailable", "floatgs.link.vehicle is not installed yet.", "red")
            return
        handle = event.client.add_notification("Connecting", self.url.value, loading=True, with_close_button=False)
        try:
            vehicle = MavlinkVehicle(self.url.value.strip(), signing_passphrase=self.passphrase.value or None,
                                     tlog_dir="tlogs")  # each MAVLink session recorded as tlogs/floatgs-*.tlog
        finally:
            handle.remove()
        self.station.use_vehicle(vehicle, "MAVLink")
        notify(event.client, "Connected", f"Flying the MAVLink vehicle at {self.url.value}", "green")

    def _disconnect(self, client: Any) -> None:
        if self.station.source == "Simulation":
            return
        self.station.source = "Simulation"
        self.station.switch_scene(self.station.scene_name)
        notify(client, "Disconnected", "Back to the simulated drone.", "blue")

    def _on_arm(self, event: Any) -> None:
        arming = self.arm.value == "Arm"
        client = event.client
        with client.gui.add_modal("Arm the drone?" if arming else "Disarm the drone?") as modal:
            client.gui.add_markdown(
                "The rotors spin up and the drone holds its current position. Move the **z** slider to take off."
                if arming else "The rotors stop. **In flight the drone falls.**")
            confirm = client.gui.add_button("Confirm arm" if arming else "Confirm disarm",
                                            color="red" if not arming else "green")
            cancel = client.gui.add_button("Cancel")

        def do_confirm(ev: Any) -> None:
            modal.close()
            vehicle = self.station.vehicle
            result = vehicle.arm() if arming else vehicle.disarm()
            if arming and result.accepted:
                self.sync_sliders_to_vehicle(hold=True)
            notify(ev.client, "Armed" if arming else "Disarmed", result.message,
                   "green" if result.accepted else "red")

        confirm.on_click(self.guard(do_confirm))
        cancel.on_click(lambda _ev: modal.close())

    def _on_mode(self, event: Any) -> None:
        mode = FlightMode.UNDERACTUATED if self.mode.value == UA_LABEL else FlightMode.FULLY_ACTUATED
        vehicle = self.station.vehicle
        if not (isinstance(vehicle, ControlModes) and vehicle.state().float_component):
            notify(event.client, "Mode", "FA / UA needs a FLOAT controller; none reports on this link.", "red", 5)
            return
        result = vehicle.set_control_mode(mode)
        self.show_mode(mode)
        notify(event.client, "Mode", f"{self.mode.value}: {result.message}", "blue" if result.accepted else "red", 3)

    def show_mode(self, mode: FlightMode) -> None:
        if mode == self.shown_mode:
            return
        self.shown_mode = mode
        ua = mode == FlightMode.UNDERACTUATED
        for s in self.att[:2]:
            s.disabled = ua
            s.hint = UA_HINT if ua else None
        self.mode_hint.content = UA_HINT
        self.mode_hint.visible = ua

    def _on_slider(self, event: Any) -> None:
        with self.setpoint_lock:  # callbacks run in a thread pool: the last one to run reads the newest values
            self.command_setpoint(event.client, tuple(s.value for s in self.pos),
                                  tuple(s.value for s in self.att), event.target.update_timestamp)

    def _on_setpoint_button(self, event: Any) -> None:
        if self.setpoint_buttons.value == "Hold here":
            self.sync_sliders_to_vehicle(hold=True)
            notify(event.client, "Holding", "Holding the current position and yaw.", "blue", 3)
            return
        xyz = parse_vector(self.goto.value, 3, "Go to")
        self.command_setpoint(event.client, xyz, tuple(s.value for s in self.att), None)

    def command_setpoint(self, client: Any, position_m: tuple, rpy_deg: tuple, arrival: float | None) -> None:
        """Clamp to the workspace and the feasible tilt, tell the user what changed, send, sync sliders."""
        st = self.station
        if not st.vehicle.state().armed:
            notify(client, "Disarmed", "Arm the drone first; the setpoint was not sent.", "yellow")
            self.sync_sliders()
            return
        pos, axes = st.workspace.clamp(position_m)
        roll, pitch, yaw = (math.radians(float(a)) for a in rpy_deg)
        messages = [f"{', '.join(axes)} clamped to the workspace"] if axes else []
        if st.vehicle.state().mode != FlightMode.UNDERACTUATED:
            r2, p2, clamped = st.tilt.clamp(roll, pitch)
            if clamped:
                messages.append(f"tilt {math.degrees(math.hypot(roll, pitch)):.1f}° is more than the servos can "
                                f"hold: clamped to roll {math.degrees(r2):.1f}°, pitch {math.degrees(p2):.1f}°")
                roll, pitch = r2, p2
        else:
            roll = pitch = 0.0
        sp = Setpoint(pos, (roll, pitch, math.remainder(yaw, 2 * math.pi)))
        if st.missions.running(st.vehicle):
            st.missions.stop(st.vehicle)
        if arrival is not None:
            st.last_slider = (arrival, sp)
            if st.slider_probe is not None:  # `floatgs bench --ui` times arrival → applied in the loop
                st.slider_probe(arrival, sp.position_m)
        result = st.vehicle.set_setpoint(sp)
        if result is not None and not result.accepted:  # e.g. a MAVLink vehicle whose link is down
            notify(client, "Setpoint not sent", result.message, "red", 3.0)
        self.last_setpoint = sp
        if messages or arrival is None:  # echoing every slider value back would fight a moving slider
            self.sync_sliders()
        if messages:
            notify(client, "Setpoint clamped", "; ".join(messages), "yellow")

    # -- keeping the shared widgets in step --------------------------------------------------------
    def set_sliders(self, sp: Setpoint) -> None:
        self.last_setpoint = sp
        self.sync_sliders()

    def sync_sliders(self) -> None:
        sp = getattr(self, "last_setpoint", None)
        if sp is None:
            return
        for s, v in zip(self.pos, sp.position_m, strict=True):
            s.value = min(max(round(v, 2), s.min), s.max)
        for s, v in zip(self.att, sp.attitude_rpy_rad, strict=True):
            s.value = min(max(round(math.degrees(v) * 2) / 2, s.min), s.max)

    def sync_sliders_to_vehicle(self, hold: bool) -> None:
        """Sliders (and with `hold` the vehicle's setpoint) to where the drone is now, level, same yaw."""
        st = self.station.vehicle.state()
        sp = Setpoint(self.station.workspace.clamp(st.position_m)[0], (0.0, 0.0, st.rpy_rad[2]))
        if hold:
            if self.station.missions.running(self.station.vehicle):
                self.station.missions.stop(self.station.vehicle)
            else:
                self.station.vehicle.set_setpoint(sp)
        self.set_sliders(sp)

    def scene_changed(self) -> None:
        ws = self.station.workspace
        for i, s in enumerate(self.pos):
            s.min, s.max = ws.min_m[i], ws.max_m[i]
        self.sync_sliders_to_vehicle(hold=False)
        self.mission_panel.scene_changed()

    def refresh(self, state: Any) -> None:
        """Status line, mode widgets, link status (called by the render thread at a few Hz)."""
        st = self.station
        self.show_mode(state.mode)
        rtf = "–" if not math.isfinite(state.real_time_factor) else f"{state.real_time_factor:.2f}"
        rmse = "–" if not math.isfinite(st.rmse_m) else f"{1000 * st.rmse_m:.1f} mm"
        health = "link OK" if state.link_ok else "**link LOST**"
        if state.saturated:
            health += f", saturated ({state.saturation})"
        mode = plain(state.autopilot_mode) or "–"
        if state.float_component:
            mode += " · " + ("UA" if state.mode == FlightMode.UNDERACTUATED else "FA")
            if 0.0 < state.mode_blend < 1.0:
                mode += f" (blending {state.mode_blend:.0%})"
        text = (f"**{st.source}** · scene **{st.scene_name}** · mode **{mode}** · "
                f"{'**ARMED**' if state.armed else 'disarmed'} · RTF {rtf} · {health} · RMSE {rmse}  \n"
                f"t = {state.time_s:.1f} s · {state.status_text}")
        if text != self.status.content:
            self.status.content = text
        if st.missions.running(st.vehicle) and state.armed:  # the sliders follow the mission's reference
            ref_rpy = quat_to_rpy(state.reference_quaternion_wxyz)
            self.last_setpoint = Setpoint(st.workspace.clamp(state.reference_position_m)[0], ref_rpy)
            self.sync_sliders()
        if st.source != "Simulation" and hasattr(st.vehicle, "link_status"):
            self.link.content = link_status_text(st.vehicle.link_status())
        self.mission_panel.refresh(state)
        self.replay_panel.refresh(state)
