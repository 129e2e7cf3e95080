"""The plan editor: click the floor in the 3-D view to place waypoints, then Upload the mission to a vehicle
that keeps one (`OnboardMissions`: a MAVLink vehicle; take-off, the waypoints, land) and Start it there;
the vehicle flies it by itself (docs/mavlink.md "Missions"), a dropped link does not end it."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from floatgs.ui.notifier import notify
from floatgs.ui.text import html_text, text_block

if TYPE_CHECKING:
    from floatgs.ui.panels import Panels

WAYPOINT_RADIUS_M = 0.04


def floor_point(ray_origin: tuple[float, float, float], ray_direction: tuple[float, float, float],
                floor_z_m: float = 0.0) -> tuple[float, float] | None:
    """Where a click's ray meets the floor (x, y), None when it points away from it."""
    oz, dz = ray_origin[2], ray_direction[2]
    if dz >= 0.0 or oz <= floor_z_m:
        return None
    t = (floor_z_m - oz) / dz
    return ray_origin[0] + t * ray_direction[0], ray_origin[1] + t * ray_direction[1]


class PlanPanel:
    def __init__(self, panels: Panels, order: float) -> None:
        self.panels = panels
        self.scene = panels.station.server.scene
        gui = panels.gui
        self.waypoints: list[tuple[float, float, float]] = []
        self._marks: list[Any] = []
        with gui.add_folder("Plan (on the vehicle)", order=order, expand_by_default=False):
            self.height = gui.add_number("Waypoint height (m)", 1.0, min=0.3, max=5.0, step=0.1)
            self.place = gui.add_checkbox("Click the floor to add", False,
                                          hint="Each click in the 3-D view adds a waypoint above that spot")
            self.summary = gui.add_html(text_block("No waypoints."))
            self.edit = gui.add_button_group("Waypoints", ("Undo", "Clear"))
            self.vehicle_buttons = gui.add_button_group("Vehicle", ("Upload", "Start"))
        self.place.on_update(panels.guard(self._on_place, needs_control=False))
        self.edit.on_click(panels.guard(self._on_edit, needs_control=False))
        self.vehicle_buttons.on_click(panels.guard(self._on_vehicle))

    def _on_place(self, event: Any) -> None:
        if self.place.value:
            self.scene.on_click()(self.panels.guard(self._on_click))
        else:
            self.scene.remove_click_callback("all")

    def _on_click(self, event: Any) -> None:
        xy = floor_point(event.ray_origin, event.ray_direction)
        if xy is None:
            return
        station = self.panels.station
        point, clamped = station.workspace.clamp((xy[0], xy[1], float(self.height.value)))
        if clamped:
            notify(event.client, "Waypoint moved", "kept inside the workspace: " + ", ".join(clamped), "yellow")
        self.waypoints.append(point)
        self._marks.append(self.scene.add_icosphere(f"/world/plan/wp{len(self.waypoints)}", WAYPOINT_RADIUS_M,
                                                    (240, 160, 30), position=point, cast_shadow=False))
        self._show()

    def _on_edit(self, event: Any) -> None:
        count = 1 if event.target.value == "Undo" else len(self.waypoints)
        for _ in range(min(count, len(self.waypoints))):
            self.waypoints.pop()
            self._marks.pop().remove()
        self._show()

    def _show(self) -> None:
        if not self.waypoints:
            self.summary.content = text_block("No waypoints.")
            return
        rows = "<br>".join(html_text(f"{i + 1}: ({x:.2f}, {y:.2f}, {z:.2f}) m") for i, (x, y, z)
                           in enumerate(self.waypoints))
        self.summary.content = text_block(f"{len(self.waypoints)} waypoints<br>{rows}")

    def _on_vehicle(self, event: Any) -> None:
        vehicle = self.panels.station.caps.onboard
        if vehicle is None:
            notify(event.client, "Plan", "This vehicle keeps no mission of its own; connect a MAVLink one.", "yellow")
            return
        if event.target.value == "Upload":
            if not self.waypoints:
                notify(event.client, "Plan", "No waypoints: click the floor to add some first.", "yellow")
                return
            r = vehicle.upload_waypoints(list(self.waypoints))
            notify(event.client, "Plan uploaded" if r.accepted else "Upload failed", r.message,
                   "green" if r.accepted else "red")
            return
        state = self.panels.station.vehicle.state()
        if not state.armed:
            r = self.panels.station.vehicle.arm()
            if not r.accepted:
                notify(event.client, "Start refused", r.message, "red")
                return
        r = vehicle.start_onboard_mission()
        notify(event.client, "Mission started" if r.accepted else "Start refused", r.message,
               "green" if r.accepted else "red")
