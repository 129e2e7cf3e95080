"""A whole plan (mission, fence, rally points) to and from a `MavlinkVehicle`, type by type, with
ArduPilot's home item 0 added on upload and dropped on download (as QGC does); a waypoint list as a
mission."""

from __future__ import annotations

from typing import Any

from floatgs.link import mission_items as mi


def waypoint_mission(waypoints_m: list[tuple[float, float, float]], home_z_m: float) -> list[mi.PlanItem]:
    """Take off to the first waypoint's height, fly the waypoints (world ENU m; heights above home), land."""
    if not waypoints_m:
        return []
    up = [z - home_z_m for _, _, z in waypoints_m]
    return [mi.at(mi.MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, up[0]),
            *(mi.at(mi.MAV_CMD_NAV_WAYPOINT, x, y, h) for (x, y, _), h in zip(waypoints_m, up, strict=True)),
            mi.plain(mi.MAV_CMD_NAV_LAND)]


def upload_plan(v: Any, plan: dict[int, list[mi.PlanItem]]) -> list[dict[str, Any]]:
    """Upload each type of `plan` (an empty one clears that type); one step per type."""
    kind = v.decoder.autopilot_kind
    steps = []
    for name, mission_type in mi.MISSION_TYPES.items():
        items = list(plan.get(mission_type, []))
        if mission_type == mi.MAV_MISSION_TYPE_MISSION and kind is not None and kind.mission_home_item:
            items.insert(0, mi.at(mi.MAV_CMD_NAV_WAYPOINT, 0.0, 0.0, 0.0))  # ArduPilot's item 0: home
        r = v.missions.upload(items, mission_type)
        steps.append({"step": f"upload {name}", "ok": r.ok, "message": r.message, "items": len(items),
                      "seconds": round(r.duration_s, 4), "resent": r.resent})
        if not r.ok:
            break
    return steps


def download_plan(v: Any) -> tuple[dict[int, list[mi.PlanItem]], list[dict[str, Any]]]:
    kind = v.decoder.autopilot_kind
    plan: dict[int, list[mi.PlanItem]] = {}
    steps = []
    for name, mission_type in mi.MISSION_TYPES.items():
        r = v.missions.download(mission_type)
        items = r.items
        if mission_type == mi.MAV_MISSION_TYPE_MISSION and kind is not None and kind.mission_home_item:
            items = items[1:]
        plan[mission_type] = items
        steps.append({"step": f"download {name}", "ok": r.ok, "message": r.message, "items": len(items),
                      "seconds": round(r.duration_s, 4)})
        if not r.ok:
            break
    return plan, steps
