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
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import viser

from floatgs.control.so3 import quat_to_rpy
from floatgs.scene import EMPTY_SCENE
from floatgs.ui.actions_panel import ActionsPanel
from floatgs.ui.client_fields import ClientFields
from floatgs.ui.confirm import armed_switch_text, ask
from floatgs.ui.handover import HandoverUI
from floatgs.ui.help_panel import HelpPanel
from floatgs.ui.limits import TiltLimiter, parse_vector
from floatgs.ui.link_panel import LinkPanel
from floatgs.ui.mission_panel import MissionPanel
from floatgs.ui.notifier import notify
from floatgs.ui.params_panel import ParamsPanel
from floatgs.ui.plots import LivePlots
from floatgs.ui.replay import REPLAY, ReplayPanel
from floatgs.ui.security import Role
from floatgs.ui.text import inert, plain
from floatgs.ui.viser_shim import set_value
from floatgs.ui.workspace_fit import detour, detour_path, straight_path_problem
from floatgs.vehicle import ControlModes, FlightMode, Setpoint

if TYPE_CHECKING:
    from floatgs.airframe.params import AirframeParams
    from floatgs.ui.app import GroundStation

log = logging.getLogger("floatgs.ui")

FA_LABEL, UA_LABEL = "Fully-actuated", "Underactuated"
SOURCES = ("Simulation", "MAVLink")  # the Source dropdown's choices; "Replay: FILE" joins them while a log plays
ACTIVE = "✓ "  # marks the active option of a button group (Arm / Disarm, FA / UA)
MAIN_PANEL_PX, PLOT_PANEL_PX = 340, 400
NO_FLOAT_HINT = "FA / UA: no FLOAT controller reports on this link (it is a FLOAT command, not an autopilot mode)."
UA_HINT = "Underactuated: roll and pitch follow from the thrust direction, so their sliders are off."


def link_status_text(status: dict) -> str:
    if not status:
        return ""
    ok = "connected" if status.get("connected") else "not connected"
    return (f"Link: **{ok}**, heartbeat {status.get('heartbeat_age_s', float('nan')):.1f} s ago, "
            f"loss {status.get('packet_loss_pct', float('nan')):.0f} %, "
            f"{plain(status.get('autopilot', '') or 'no autopilot')} {plain(status.get('message', ''))}")


def tilt_note(tilt: TiltLimiter, airframe: AirframeParams) -> str:
    """The setpoint panel's note: the tilt `tilt` lets the servos hold, and why it is less than the
    airframe's when the vehicle's servo range is cut (a realism profile's vane stall)."""
    lim = math.degrees(tilt.max_tilt_rad(0.0))
    diag = math.degrees(tilt.max_tilt_rad(math.pi / 4))
    servo, full = tilt.params.surfaces.servo_limit_deg, airframe.surfaces.servo_limit_deg
    why = (f"servo range held to {servo:.0f}° of the airframe's {full:.0f}°, below the vanes' stall"
           if servo < full - 1e-9 else "the airframe's allocation")
    return (f"Tilt the servos can hold: {lim:.1f}° in roll or pitch, {diag:.1f}° along a diagonal "
            f"(this vehicle: {why}; 20 % reserve). Beyond that the value is clamped.")


class Panels:
    """Builds the GUI of one `GroundStation` (server-scoped, shared by all browsers)."""

    def __init__(self, station: GroundStation) -> None:
        self.station = station
        self.last_setpoint: Setpoint | None = None
        gui = station.server.gui
        self.gui = gui
        self.control_labels: dict[int, Any] = {}
        self.setpoint_lock = threading.Lock()
        # Commands and a client's leaving are serialised: a command that was allowed has finished (and
        # a leaving holder's mission is then stopped) or it is refused because the holder has left.
        self.command_lock = threading.RLock()
        self.label_lock = threading.Lock()
        gui.main_panel.dock_left()
        gui.main_panel.set_width(MAIN_PANEL_PX)

        self.status = gui.add_markdown("starting…", order=0)
        self.control_folder = gui.add_folder("Control", order=1)
        with self.control_folder:
            self.take_control = gui.add_button("Take control", icon=viser.Icon.HAND_STOP, order=1.1)
        self.actions = ActionsPanel(self, order=1.5)
        vehicle_folder = gui.add_folder("Vehicle", order=2)
        with vehicle_folder:  # the connection and signing-key fields are per client (ClientFields)
            self.source = gui.add_dropdown("Source", SOURCES, initial_value="Simulation",
                                           hint="What the view shows: the simulated drone, a MAVLink vehicle or a log")
            self.connect = gui.add_button_group("Link", ("Connect", "Disconnect"), visible=False)
            self.link = gui.add_markdown("", visible=False)
            self.arm = gui.add_button_group("Arming", ("Arm", ACTIVE + "Disarmed"),
                                            hint="✓ marks the current state. Both ask for confirmation.")
        with gui.add_folder("Mode", order=3):
            self.mode = gui.add_button_group("Flight mode", (ACTIVE + FA_LABEL, UA_LABEL),
                                             hint="Switchable in flight; the switch is blended over ~1 s.")
            self.mode_hint = gui.add_markdown("", visible=False)
            self.mode_hint.content = UA_HINT
        setpoint_folder = gui.add_folder("Setpoint", order=4)
        with setpoint_folder:
            lo, hi = station.workspace.min_m, station.workspace.max_m
            self.pos = [gui.add_slider(f"{a} (m)", lo[i], hi[i], 0.01, min(max(0.0, lo[i]), hi[i]))
                        for i, a in enumerate("xyz")]
            lim = math.degrees(station.tilt.max_tilt_rad(0.0))
            self.att = [gui.add_slider(f"{a} (deg)", -r, r, 0.5, 0.0)
                        for a, r in (("roll", round(lim + 5)), ("pitch", round(lim + 5)), ("yaw", 180))]
            self.tilt_note = gui.add_markdown(tilt_note(station.tilt, station.params))
            self.setpoint_buttons = gui.add_button_group("Setpoint", ("Go", "Hold here"))
        self.fields = ClientFields(vehicle_folder, self.source.order + 0.3,
                                   setpoint_folder, self.setpoint_buttons.order - 0.5)
        self.mission_panel = MissionPanel(self)
        self.replay_panel = ReplayPanel(self)
        self.link_panel = LinkPanel(self, order=2.5)
        self.params_panel = ParamsPanel(self, order=7)
        self.plot_panel = gui.add_panel()
        with self.plot_panel.add_tab("Live plots", viser.Icon.CHART_LINE):
            self.plots = LivePlots(gui, station.params, station.history.window_s)
        self.help = HelpPanel(self, self.plot_panel.add_tab("Help", viser.Icon.HELP))
        self.plot_panel.dock_right()
        self.plot_panel.set_width(PLOT_PANEL_PX)
        self.plot_panel.minimize()  # a drawer: the 3-D view gets the window until the pilot opens it

        self.handover = HandoverUI(self)
        station.filter.open_to_pilots(self.take_control)
        self.take_control.on_click(self.guard(self.handover.on_take_control, needs_control=False))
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
                    notify(client, "Error", f"{type(exc).__name__}: {exc}", "red", 8.0)
                    if revert is not None:
                        revert()
                except Exception:  # the client left meanwhile: the log has it
                    log.exception("telling the client about the failure failed")
        return callback

    def client_connected(self, client: Any) -> None:
        pilot = self.station.filter.role(client.client_id) is Role.PILOT
        got = self.station.ownership.client_joined(client.client_id, may_fly=pilot)
        self.fields.add(client)
        self._add_control_label(client)
        self.station.pilot.client_connected(client, self.control_folder)
        if got:
            notify(client, "You have control", "You can arm and fly. Other browsers will watch.", "green")
        self.refresh_control_labels()

    def _add_control_label(self, client: Any) -> None:
        with self.label_lock, self.control_folder:  # clients connecting at once: one `with` at a time
            self.control_labels[client.client_id] = client.gui.add_markdown("", order=1.0)

    def client_disconnected(self, client: Any) -> None:
        self.control_labels.pop(client.client_id, None)
        self.station.pilot.client_disconnected(client)
        self.fields.remove(client.client_id)
        self.handover.client_left(client.client_id)
        # Control is released at once, so a command of this client still running sees it and is
        # cancelled (an arm is undone); the rest waits for that command to finish.
        was_holder = self.station.ownership.client_left(client.client_id)
        with self.command_lock:
            if was_holder:
                # The holder left (maybe mid-command): hold the last safe setpoint and free the control.
                # Stopped even if it does not look running yet: its start may still be queued in the loop.
                self.station.missions.stop(self.station.caps)
                self.refresh_control_labels()

    def refresh_control_labels(self) -> None:
        own = self.station.ownership
        holder = own.holder
        for cid, label in list(self.control_labels.items()):
            if holder == cid:
                text = "**You have control.** Your commands fly the vehicle."
            elif not own.may_fly(cid):
                text = "**Watch-only link**: you see everything; it cannot command the vehicle."
            elif holder is None:
                text = "Nobody has control. Press **Take control** to fly."
            else:
                text = f"**Watching**: client #{holder} has control; your commands are refused."
            client = self.station.server.get_clients().get(cid)
            try:
                label.content = text
                if client is not None:
                    self.handover.show_button(client, holder == cid)
            except Exception:  # the client may be going away
                self.control_labels.pop(cid, None)

    # -- callbacks -------------------------------------------------------------------------------
    def show_source(self) -> None:
        """The Source dropdown says what is shown: "Replay: FILE" (an option only while replaying),
        else the station's source; a MAVLink address being typed in is left alone."""
        st = self.station
        options: tuple[str, ...]
        if st.source in SOURCES:
            options, value = SOURCES, st.source
            if st.source == "Simulation" and self.source.value == "MAVLink":
                value = "MAVLink"  # the connection fields are open: the user is about to connect
        else:
            value = f"{st.source}: {inert(Path(st.address).name, 60)}" if st.address else st.source
            options = (*SOURCES, value)
        if self.source.options != options:
            self.source.options = options
        set_value(self.source, value)
        self._show_link_widgets(value == "MAVLink")

    def _show_link_widgets(self, visible: bool) -> None:
        """The connection and signing-key fields, Connect and the Link folder: shown for MAVLink."""
        self.fields.show_link(visible)
        for w in (self.connect, self.link):
            w.visible = visible

    def _on_source(self, event: Any) -> None:
        mav = self.source.value == "MAVLink"
        self._show_link_widgets(mav)
        if self.source.value == "Simulation" and self.station.source == REPLAY:
            self.replay_panel.close()
            notify(event.client, "Replay closed", "Back to the simulated drone.", "blue")
        elif not mav and self.station.source == "MAVLink":
            self._disconnect(event.client)

    def _on_connect(self, event: Any) -> None:
        if self.connect.value == "Disconnect":
            self._disconnect(event.client)
            return
        state = self.station.vehicle.state()
        if state.armed and self.station.source != REPLAY:  # a log's "armed" flies nothing
            ask(event.client, "Connect while armed?",
                armed_switch_text("Connecting to the MAVLink vehicle", state.position_m[2] > 0.2),
                "Connect anyway", self._connect, guard=self.guard)
            return
        self._connect(event)

    def _connect(self, event: Any) -> None:
        fields = self.fields.of(event.client_id)
        url = fields.connection.value.strip()
        handle = event.client.add_notification("Connecting", inert(url), loading=True, with_close_button=False)
        try:
            vehicle = self.station.sources.mavlink(url, fields.passphrase.value or None)
        finally:
            handle.remove()
        if not self.station.ownership.check(event.client_id).accepted:  # left or lost control meanwhile
            vehicle.close()
            return
        self.station.use_vehicle(vehicle, "MAVLink", url)
        self.station.switch_scene(EMPTY_SCENE)  # its scene is unknown here: draw the floor, not a guess
        # "Connected" comes with the vehicle's first heartbeat (PilotView), not before.
        notify(event.client, "Connecting", f"Listening on {url}: waiting for the vehicle's heartbeat.", "blue", 4.0)

    def _disconnect(self, client: Any) -> None:
        if self.station.source == "Simulation":
            return
        state = self.station.vehicle.state()
        if state.armed and state.link_ok:
            ask(client, "Disconnect while armed?", armed_switch_text("Disconnecting", state.position_m[2] > 0.2),
                "Disconnect anyway", lambda ev: self._do_disconnect(ev.client),
                on_cancel=lambda: setattr(self.source, "value", "MAVLink"), guard=self.guard)
            return
        self._do_disconnect(client)

    def _do_disconnect(self, client: Any) -> None:
        self.station.source = "Simulation"
        set_value(self.source, "Simulation")
        self.station.switch_scene(self.station.scene_name)
        notify(client, "Disconnected", "Back to the simulated drone.", "blue")

    def _on_arm(self, event: Any) -> None:
        client = event.client
        if self.arm.value.startswith(ACTIVE):
            notify(client, "Arming", f"Already {self.arm.value.removeprefix(ACTIVE).lower()}.", "blue", 3)
            return
        arming = self.arm.value == "Arm"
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
            self.station.pilot.watch.expect_armed(arming, time.monotonic())
            result = vehicle.arm() if arming else vehicle.disarm()
            if arming and result.accepted and not self.station.ownership.check(ev.client_id).accepted:
                vehicle.disarm()  # whoever asked left (or lost control) while the arm was under way
                log.warning("arm by client %s cancelled: it no longer holds control", ev.client_id)
                return
            if arming and result.accepted:
                self.sync_sliders_to_vehicle(hold=True)
            title = ("Armed" if arming else "Disarmed") if result.accepted else \
                ("Arm refused" if arming else "Disarm refused")
            notify(ev.client, title, result.message, "green" if result.accepted else "red")

        confirm.on_click(self.guard(do_confirm))
        cancel.on_click(lambda _ev: modal.close())

    def _on_mode(self, event: Any) -> None:
        if self.mode.value.startswith(ACTIVE):
            notify(event.client, "Mode", f"Already {self.mode.value.removeprefix(ACTIVE)}.", "blue", 3)
            return
        mode = FlightMode.UNDERACTUATED if self.mode.value.endswith(UA_LABEL) else FlightMode.FULLY_ACTUATED
        vehicle = self.station.vehicle
        if not (isinstance(vehicle, ControlModes) and vehicle.state().float_component):
            notify(event.client, "Mode", "FA / UA needs a FLOAT controller; none reports on this link.", "red", 5)
            return
        self.station.pilot.watch.expect_mode(mode, time.monotonic())
        result = vehicle.set_control_mode(mode)
        self.show_mode(mode)
        if mode == FlightMode.FULLY_ACTUATED:  # start level: the roll and pitch kept in the sliders were not flown
            for s in self.att[:2]:
                set_value(s, 0.0)
            if vehicle.state().armed and result.accepted:
                sp = self.last_setpoint
                if sp is not None and self.station.missions.running(self.station.caps) is None:
                    self.command_setpoint(event.client, sp.position_m,
                                          (0.0, 0.0, math.degrees(sp.attitude_rpy_rad[2])), None)
        notify(event.client, "Mode", f"{self.mode.value}: {result.message}", "blue" if result.accepted else "red", 3)

    def show_active(self, state: Any) -> None:
        """Mark the active option of the Arm / Disarm and FA / UA groups (✓)."""
        arm = (ACTIVE + "Armed", "Disarm") if state.armed else ("Arm", ACTIVE + "Disarmed")
        if tuple(self.arm.options) != arm:
            self.arm.options = arm
        ua = state.mode == FlightMode.UNDERACTUATED
        mode = (FA_LABEL, ACTIVE + UA_LABEL) if ua else (ACTIVE + FA_LABEL, UA_LABEL)
        if tuple(self.mode.options) != mode:
            self.mode.options = mode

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
        xyz = parse_vector(self.fields.of(event.client_id).goto.value, 3, "Go to")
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
        here = st.vehicle.state().position_m
        blocked = straight_path_problem(st.scene_spec, here, pos)
        if blocked is not None:  # it would fly into the scene: Go plans around it, a slider is refused
            self.go_around(client, here, sp, blocked, planned=arrival is None)
            return
        if st.missions.running(st.caps) is not None:
            st.missions.stop(st.caps)
        if arrival is not None:
            st.last_slider = (arrival, sp)
            if st.slider_probe is not None:  # `floatgs bench --ui` times arrival → applied in the loop
                st.slider_probe(arrival, sp.position_m)
        result = st.vehicle.set_setpoint(sp)
        if result is not None and not result.accepted:  # e.g. a MAVLink vehicle whose link is down
            notify(client, "Setpoint not sent", result.message, "red", 3.0)
        elif result is not None and arrival is None and result.message != "setpoint":  # e.g. PX4 not in OFFBOARD
            notify(client, "Setpoint", result.message, "blue", 6.0)
        self.last_setpoint = sp
        if messages or arrival is None:  # echoing every slider value back would fight a moving slider
            self.sync_sliders()
        if messages:
            notify(client, "Setpoint clamped", "; ".join(messages), "yellow")

    def go_around(self, client: Any, here: tuple, sp: Setpoint, blocked: str, planned: bool) -> None:
        """A move whose straight path is blocked: with `planned` (Go), fly round by the free side or
        over (`detour`) when there is a way inside the workspace; else refuse it, saying why."""
        st = self.station
        via = detour(st.scene_spec, st.workspace, here, sp.position_m) if planned else None
        if via is None:
            how = ("no way round it inside the workspace either; go in steps, or fly the scene mission to "
                   "cross it" if planned else "press Go (Setpoint folder) to plan a way around it")
            notify(client, "Setpoint refused", f"Not sent: {blocked}; {how}.", "red", 6.0)
            self.sync_sliders()
            return
        mode = "ua" if st.vehicle.state().mode == FlightMode.UNDERACTUATED else "fa"
        rpy_deg = tuple(math.degrees(a) for a in sp.attitude_rpy_rad)
        result = st.missions.start(st.caps, detour_path(here, via, sp.position_m, rpy_deg, mode), "go around")
        self.last_setpoint = sp
        self.sync_sliders()
        notify(client, "Going around" if result.accepted else "Go around refused",
               f"{blocked}: flying via ({via[0]:.2f}, {via[1]:.2f}, {via[2]:.2f}) instead." if result.accepted
               else result.message, "blue" if result.accepted else "red", 6.0)

    # -- keeping the shared widgets in step --------------------------------------------------------
    def set_sliders(self, sp: Setpoint) -> None:
        self.last_setpoint = sp
        self.sync_sliders()

    def sync_sliders(self) -> None:
        sp = self.last_setpoint
        if sp is None:
            return
        for s, v in zip(self.pos, sp.position_m, strict=True):
            set_value(s, min(max(round(v, 2), s.min), s.max))
        for s, v in zip(self.att, sp.attitude_rpy_rad, strict=True):
            set_value(s, min(max(round(math.degrees(v) * 2) / 2, s.min), s.max))

    def sync_sliders_to_vehicle(self, hold: bool) -> None:
        """Sliders (and with `hold` the vehicle's setpoint) to where the drone is now, level, same yaw."""
        st = self.station.vehicle.state()
        sp = Setpoint(self.station.workspace.clamp(st.position_m)[0], (0.0, 0.0, st.rpy_rad[2]))
        if hold:
            if self.station.missions.running(self.station.caps) is not None:
                self.station.missions.stop(self.station.caps)
            else:
                self.station.vehicle.set_setpoint(sp)
        self.set_sliders(sp)

    def tilt_changed(self) -> None:
        """The vehicle changed: its tilt limit in the note and the roll / pitch sliders' range."""
        st = self.station
        self.tilt_note.content = tilt_note(st.tilt, st.params)
        r = round(math.degrees(st.tilt.max_tilt_rad(0.0)) + 5)
        for s in self.att[:2]:
            s.min, s.max = -r, r
            set_value(s, min(max(s.value, -r), r))

    def scene_changed(self) -> None:
        ws = self.station.workspace
        for i, s in enumerate(self.pos):
            s.min, s.max = ws.min_m[i], ws.max_m[i]
        self.sync_sliders_to_vehicle(hold=False)
        self.mission_panel.scene_changed()

    def refresh(self, state: Any) -> None:
        """State bar, mode widgets, link status (called by the render thread at a few Hz)."""
        st = self.station
        self.handover.tick()
        self.show_mode(state.mode)
        st.pilot.refresh(state)
        self.show_active(state)
        # The vehicle's own words under the bar's chips: its clock and status text.
        mode = plain(state.autopilot_mode) or "–"
        if state.float_component:
            mode += " · " + ("UA" if state.mode == FlightMode.UNDERACTUATED else "FA")
        # (armed / disarmed and the RTF are chips of the state bar; the status text often says "armed" too)
        text = (f"**{st.source}** · mode **{mode}** · t = {state.time_s:.1f} s · "
                f"{plain(state.status_text) or '–'}")
        if text != self.status.content:
            self.status.content = text
        if st.missions.running(st.caps) is not None and state.armed:  # the sliders follow the mission's reference
            ref_rpy = quat_to_rpy(state.reference_quaternion_wxyz)
            self.last_setpoint = Setpoint(st.workspace.clamp(state.reference_position_m)[0], ref_rpy)
            self.sync_sliders()
        if st.caps.link is not None:
            self.link.content = link_status_text(st.caps.link.link_status())
        if self.mode.visible != state.float_component:  # FA / UA only with a FLOAT controller on the vehicle
            self.mode.visible = state.float_component
            self.mode_hint.content = "" if state.float_component else NO_FLOAT_HINT
            self.mode_hint.visible = not state.float_component
        self.link_panel.refresh(state)
        self.mission_panel.refresh(state)
        self.replay_panel.refresh(state)
