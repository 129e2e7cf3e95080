"""A vehicle's geofence from its FENCE plan: inclusion polygons and circles (local ENU metres) and a
maximum altitude; `breach` says what is broken, '' when nothing is.

The plan's items are MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION (param1 = the polygon's vertex count,
consecutive vertices make one polygon) and MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION (param1 = radius, m), as
PX4 and ArduPilot take them. Several inclusion areas: the vehicle must be inside at least one of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from floatgs.link import mission_items as mi


@dataclass(frozen=True)
class Geofence:
    polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    circles: tuple[tuple[float, float, float], ...] = ()  # (east, north, radius) m

    @classmethod
    def from_plan(cls, items: list[mi.PlanItem]) -> Geofence:
        polygons: list[tuple[tuple[float, float], ...]] = []
        circles: list[tuple[float, float, float]] = []
        vertices: list[tuple[float, float]] = []
        for item in items:
            e, n, _ = item.local_m
            if item.command == mi.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION:
                circles.append((e, n, item.params[0]))
            elif item.command == mi.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION:
                vertices.append((e, n))
                if len(vertices) >= max(3, int(item.params[0])):
                    polygons.append(tuple(vertices))
                    vertices = []
        return cls(tuple(polygons), tuple(circles))

    @property
    def has_area(self) -> bool:
        return bool(self.polygons or self.circles)

    def inside(self, east_m: float, north_m: float) -> bool:
        if not self.has_area:
            return True
        return (any(math.hypot(east_m - e, north_m - n) <= r for e, n, r in self.circles)
                or any(_in_polygon(east_m, north_m, p) for p in self.polygons))

    def breach(self, position_m: tuple[float, float, float], alt_max_m: float | None, home_z_m: float,
               use_area: bool = True) -> str:
        """What `position_m` breaks: 'altitude' (above home by more than `alt_max_m`), 'area', or ''."""
        e, n, z = position_m
        if alt_max_m is not None and z - home_z_m > alt_max_m:
            return "altitude"
        if use_area and not self.inside(e, n):
            return "area"
        return ""


def _in_polygon(x: float, y: float, poly: tuple[tuple[float, float], ...]) -> bool:
    """Even-odd rule: a ray to +x crosses the boundary an odd number of times."""
    inside = False
    j = len(poly) - 1
    for i, (xi, yi) in enumerate(poly):
        xj, yj = poly[j]
        if (yi > y) != (yj > y) and x < (xj - xi) * (y - yi) / (yj - yi) + xi:
            inside = not inside
        j = i
    return inside
