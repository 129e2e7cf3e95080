"""QGroundControl `.plan` files (JSON, QGC's "Plan File Format"): mission items (SimpleItem), geofence
polygons and circles (inclusion), rally points, read and written as the plan items the mission
protocol carries (`floatgs.link.mission_items`).

A SimpleItem's `frame`, `command`, `params` (7: param1-4, latitude, longitude, altitude) and
`autoContinue` map one to one onto MISSION_ITEM_INT (latitude / longitude in degrees ↔ degE7). A
ComplexItem (survey, corridor scan) is refused by name: it is QGC's own, not MAVLink. Geofence
polygons are `{"inclusion": true, "polygon": [[lat, lon], ...]}`, circles `{"inclusion": true, "circle":
{"center": [lat, lon], "radius": m}}`; rally points `[lat, lon, alt]`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from floatgs.link import mission_items as mi

Plan = dict[int, list[mi.PlanItem]]  # MAV_MISSION_TYPE → items


def _e7(deg: Any, what: str) -> int:
    value = float(deg)
    if not math.isfinite(value):
        raise ValueError(f"{what}: expected a finite number of degrees, got {deg!r}")
    return round(value * 1e7)


def read_plan(path: str | Path) -> Plan:
    """The plan in QGC `.plan` file `path`; ValueError naming the file and the part that is wrong."""
    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"plan {path}: cannot read it as JSON: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise ValueError(f"plan {path}: not a QGC plan (fileType must be \"Plan\")")
    try:
        return _parse(doc)
    except (KeyError, TypeError, IndexError) as exc:
        raise ValueError(f"plan {path}: malformed ({type(exc).__name__}: {exc})") from exc


def _parse(doc: dict[str, Any]) -> Plan:
    mission: list[mi.PlanItem] = []
    for n, item in enumerate(doc.get("mission", {}).get("items", [])):
        if item.get("type") != "SimpleItem":
            raise ValueError(f"mission item {n}: only SimpleItem is supported, got {item.get('type')!r}")
        p = [float("nan") if v is None else float(v) for v in item["params"]]
        if len(p) != 7:
            raise ValueError(f"mission item {n}: params must have 7 values, got {len(p)}")
        positional = int(item["frame"]) in mi.POSITION_FRAMES
        x = _e7(p[4], f"mission item {n} latitude") if positional else round(p[4] if math.isfinite(p[4]) else 0)
        y = _e7(p[5], f"mission item {n} longitude") if positional else round(p[5] if math.isfinite(p[5]) else 0)
        frame = mi.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT if positional else int(item["frame"])
        mission.append(mi.PlanItem(int(item["command"]), frame, (p[0], p[1], p[2], p[3]), x, y,
                                   0.0 if math.isnan(p[6]) else p[6], bool(item.get("autoContinue", True)),
                                   {"doJumpId": item.get("doJumpId", n + 1)}))
    fence: list[mi.PlanItem] = []
    geo = doc.get("geoFence", {})
    for poly in geo.get("polygons", []):
        if not poly.get("inclusion", True):
            raise ValueError("geoFence: exclusion polygons are not supported")
        vertices = poly["polygon"]
        for lat, lon in vertices:
            fence.append(mi.PlanItem(mi.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, params=(len(vertices), 0, 0, 0),
                                     x=_e7(lat, "geoFence vertex"), y=_e7(lon, "geoFence vertex")))
    for circ in geo.get("circles", []):
        if not circ.get("inclusion", True):
            raise ValueError("geoFence: exclusion circles are not supported")
        c = circ["circle"]
        fence.append(mi.PlanItem(mi.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, params=(float(c["radius"]), 0, 0, 0),
                                 x=_e7(c["center"][0], "geoFence circle"), y=_e7(c["center"][1], "geoFence circle")))
    rally = [mi.PlanItem(mi.MAV_CMD_NAV_RALLY_POINT, x=_e7(p[0], "rally point"), y=_e7(p[1], "rally point"),
                         z=float(p[2])) for p in doc.get("rallyPoints", {}).get("points", [])]
    return {mi.MAV_MISSION_TYPE_MISSION: mission, mi.MAV_MISSION_TYPE_FENCE: fence, mi.MAV_MISSION_TYPE_RALLY: rally}


def plan_document(plan: Plan, firmware_type: int = 0) -> dict[str, Any]:
    """The `.plan` JSON of `plan` (`firmware_type`: MAV_AUTOPILOT, as QGC writes it)."""
    items = []
    for n, it in enumerate(plan.get(mi.MAV_MISSION_TYPE_MISSION, [])):
        positional = it.frame in mi.POSITION_FRAMES
        x, y = (it.x * 1e-7, it.y * 1e-7) if positional else (float(it.x), float(it.y))
        frame = 3 if positional else it.frame  # QGC writes MAV_FRAME_GLOBAL_RELATIVE_ALT (its _INT twin on the wire)
        items.append({"type": "SimpleItem", "command": it.command, "frame": frame, "autoContinue": it.autocontinue,
                      "doJumpId": n + 1, "params": [*(None if math.isnan(v) else v for v in it.params), x, y, it.z]})
    polygons, circles, vertices = [], [], []
    for it in plan.get(mi.MAV_MISSION_TYPE_FENCE, []):
        if it.command == mi.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION:
            circles.append({"inclusion": True, "version": 1,
                            "circle": {"center": [it.x * 1e-7, it.y * 1e-7], "radius": it.params[0]}})
        elif it.command == mi.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION:
            vertices.append([it.x * 1e-7, it.y * 1e-7])
            if len(vertices) >= int(it.params[0]):
                polygons.append({"inclusion": True, "version": 1, "polygon": vertices})
                vertices = []
    rally = [[it.x * 1e-7, it.y * 1e-7, it.z] for it in plan.get(mi.MAV_MISSION_TYPE_RALLY, [])]
    return {"fileType": "Plan", "version": 1, "groundStation": "floatgs",
            "mission": {"version": 2, "firmwareType": firmware_type, "vehicleType": 2, "cruiseSpeed": 1,
                        "hoverSpeed": 1, "plannedHomePosition": [mi.HOME_LAT_DEG, mi.HOME_LON_DEG, 0],
                        "items": items},
            "geoFence": {"version": 2, "polygons": polygons, "circles": circles},
            "rallyPoints": {"version": 2, "points": rally}}


def write_plan(path: str | Path, plan: Plan, firmware_type: int = 0) -> None:
    Path(path).write_text(json.dumps(plan_document(plan, firmware_type), indent=2) + "\n")
