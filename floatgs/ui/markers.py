"""Marks in the 3-D view that help a pilot read it: a drop line and ground disc under the drone (its
height at a glance), and a "link lost" tag on a drone whose data stopped arriving."""

from __future__ import annotations

import math

import viser

from floatgs.vehicle import VehicleState

DISC_RADIUS_M = 0.09
LINE_RADIUS_M = 0.003
STALE_TEXT = "LINK LOST: last known position"


class HeightMarkers:
    """A thin vertical line from the drone to the floor and a disc on the floor below it."""

    def __init__(self, scene: viser.SceneApi) -> None:
        # One frame on the floor below the drone carries both: a move is one message. Opaque: a
        # see-through mark costs a sorted, blended draw.
        self.base = scene.add_frame("/world/height_marker", show_axes=False)
        self.disc = scene.add_cylinder("/world/height_marker/disc", DISC_RADIUS_M, 0.002, (90, 100, 115),
                                       radial_segments=24, cast_shadow=False, receive_shadow=False,
                                       position=(0.0, 0.0, 0.002))
        self.line = scene.add_cylinder("/world/height_marker/line", LINE_RADIUS_M, 1.0, (90, 100, 115),
                                       radial_segments=6, cast_shadow=False, receive_shadow=False,
                                       position=(0.0, 0.0, 0.5))
        self.stale = scene.add_label("/drone/stale", STALE_TEXT, position=(0.0, 0.0, 0.3), visible=False)
        self._stale = False
        self._height = 1.0

    def update(self, state: VehicleState) -> None:
        x, y, z = state.position_m
        if not all(math.isfinite(v) for v in (x, y, z)):
            return
        self.base.position = (x, y, 0.0)
        h = max(round(z, 2), 0.01)  # cm steps: a new height is two more messages, and rare
        if h != self._height:
            self._height = h
            self.line.height = h
            self.line.position = (0.0, 0.0, 0.5 * h)

    def set_stale(self, stale: bool) -> None:
        if stale != self._stale:
            self._stale = stale
            self.stale.visible = stale
