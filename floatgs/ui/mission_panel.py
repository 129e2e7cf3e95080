"""Control-panel folders for missions (start / stop / pause / reset), the scene selector, recording
a run to CSV (downloaded from the page) and view options (trails, wake)."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

from floatgs.ui.missions import MISSIONS, SCENE_MISSION, build_mission
from floatgs.ui.text import plain

if TYPE_CHECKING:
    from floatgs.ui.panels import Panels


class MissionPanel:
    def __init__(self, panels: Panels) -> None:
        from floatgs.ui.app import available_scenes
        from floatgs.ui.panels import notify

        self.panels = panels
        self.station = panels.station
        self.notify = notify
        gui = panels.gui
        guard = panels.guard
        with gui.add_folder("Missions", order=5):
            self.mission = gui.add_dropdown("Mission", MISSIONS, initial_value=MISSIONS[0])
            self.buttons = gui.add_button_group("Run", ("Start", "Stop", "Pause", "Reset"),
                                                hint="Start flies to the mission's start point first. "
                                                     "Pause freezes the simulation; Reset puts the drone back "
                                                     "at the scene's start, disarmed.")
            self.progress = gui.add_markdown("No mission running.")
        with gui.add_folder("Scene", order=6):
            names = available_scenes()
            self.scene = gui.add_dropdown("Scene", names, initial_value=names[0],
                                          hint="Switching builds a new simulated drone in that scene.")
            self.scene_info = gui.add_markdown("")
        with gui.add_folder("Recording", order=7):
            self.record = gui.add_button_group("Record", ("Start recording", "Stop", "Download CSV"))
            self.record_info = gui.add_markdown("Not recording.")
        with gui.add_folder("View", order=8, expand_by_default=False):
            self.trails = gui.add_checkbox("Trails (reference green, flown blue)", True)
            self.wake = gui.add_checkbox("Wake (rotor jet)", False)
            self.shadows = gui.add_checkbox("High-quality lighting", False,
                                            hint="Shadows and an environment map. Off by default: software "
                                                 "WebGL (no GPU) renders several times slower with them.")
        self.buttons.on_click(guard(self._on_mission_button))
        self.scene.on_update(guard(self._on_scene, revert=self._revert_scene))
        self.record.on_click(guard(self._on_record, needs_control=False))
        self.trails.on_update(guard(self._on_view, needs_control=False))
        self.wake.on_update(guard(self._on_view, needs_control=False))
        self.shadows.on_update(guard(self._on_shadows, needs_control=False))
        self.paused = False

    def _on_mission_button(self, event: Any) -> None:
        st, vehicle, which = self.station, self.station.vehicle, self.buttons.value
        client = event.client
        if which == "Start":
            if not vehicle.state().armed:
                self.notify(client, "Disarmed", "Arm the drone before starting a mission.", "yellow")
                return
            name = self.mission.value
            traj = build_mission(name, st.workspace, vehicle, st.scene_spec)
            result = st.missions.start(vehicle, traj, name)
            st.reset_rmse()
            self.notify(client, "Mission", f"{name}: {result.message} ({traj.duration_s:.0f} s)",
                        "green" if result.accepted else "red")
        elif which == "Stop":
            st.missions.stop(vehicle)
            self.panels.sync_sliders_to_vehicle(hold=False)
            self.notify(client, "Mission", "Stopped: holding here.", "blue", 3)
        elif which == "Pause":
            self.paused = not self.paused
            result = st.missions.set_paused(vehicle, self.paused)
            self.notify(client, "Simulation" if st.missions.simulated(vehicle) else "Mission",
                        result.message + (" — press Pause again to resume" if self.paused else ""), "blue", 4)
        elif which == "Reset":
            st.missions.stop(vehicle)
            if self.paused:
                self.paused = False
                st.missions.set_paused(vehicle, False)
            if not hasattr(vehicle, "reset"):
                self.notify(client, "Reset", "Only the simulated drone can be reset.", "yellow")
                return
            spec = st.scene_spec
            start = tuple(spec.start_position_m) if spec is not None else None
            vehicle.reset(start)
            st.clear_views()
            time.sleep(0.05)  # let the loop apply it before the sliders read the pose
            self.panels.sync_sliders_to_vehicle(hold=False)
            self.notify(client, "Reset", "The drone is back at the start.", "blue", 3)

    def _on_scene(self, event: Any) -> None:
        name = self.scene.value
        if name == self.station.scene_name:
            return
        handle = event.client.add_notification("Loading scene", name, loading=True, with_close_button=False)
        try:
            self.station.switch_scene(name)
        finally:
            handle.remove()
        self.notify(event.client, "Scene", f"{name}: a new simulated drone is ready (disarmed).", "green")

    def _revert_scene(self) -> None:
        self.scene.value = self.station.scene_name

    def _on_record(self, event: Any) -> None:
        rec, which = self.station.recorder, self.record.value
        if which == "Start recording":
            path = rec.start(self.station.scene_name)
            self.notify(event.client, "Recording", f"Writing {plain(path)} on the server.", "blue", 4)
        elif which == "Stop":
            rec.stop()
        else:
            if len(rec) == 0 or rec.path is None:
                self.notify(event.client, "Recording", "Nothing recorded yet: press Start recording.", "yellow")
                return
            event.client.send_file_download(rec.path.name, rec.csv_bytes(), save_immediately=True)

    def _on_view(self, _event: Any) -> None:
        self.station.show_trails = self.trails.value
        self.station.drone_view.show_wake = self.wake.value
        for trail in (self.station.scene_view.ref_trail, self.station.scene_view.flown_trail):
            trail.visible = self.trails.value

    def _on_shadows(self, _event: Any) -> None:
        self.station.set_lighting(high_quality=self.shadows.value)

    def scene_changed(self) -> None:
        st = self.station
        if self.scene.value != st.scene_name and st.scene_name in self.scene.options:
            self.scene.value = st.scene_name
        spec = st.scene_spec
        lo, hi = st.workspace.min_m, st.workspace.max_m
        title = getattr(spec, "title", "") if spec is not None else "Empty world with a floor"
        self.scene_info.content = (f"{title}  \nWorkspace x {lo[0]:.1f}…{hi[0]:.1f}, y {lo[1]:.1f}…{hi[1]:.1f}, "
                                   f"z {lo[2]:.2f}…{hi[2]:.1f} m")
        self.mission.options = MISSIONS if spec is not None else tuple(m for m in MISSIONS if m != SCENE_MISSION)

    def refresh(self, state: Any) -> None:
        st = self.station
        vehicle = st.vehicle
        if st.missions.running(vehicle):
            text = f"Running: **{getattr(vehicle, 'mission_name', self.mission.value)}** — {state.status_text}"
        else:
            text = "No mission running."
        if self.paused:
            text += " **Paused.**"
        if text != self.progress.content:
            self.progress.content = text
        rec = st.recorder
        rtext = (f"{'**Recording**' if rec.recording else 'Stopped'}: {len(rec)} samples, {rec.duration_s:.1f} s"
                 f" in {plain(rec.path.name if rec.path else '')}" if len(rec) or rec.recording else "Not recording.")
        if rec.error:
            rtext += f"  \n**{plain(rec.error)}**"
        if rtext != self.record_info.content:
            self.record_info.content = rtext
