"""`floatgs mission`: upload a QGC `.plan` (mission, geofence, rally points) to a MAVLink vehicle, start
it, download what the vehicle holds into a `.plan`, or clear it, through `MavlinkVehicle.missions`."""

from __future__ import annotations

import argparse
import time
from typing import Any

from floatgs.link import mission_items as mi
from floatgs.link.mission_plans import download_plan, upload_plan


def register(sub: argparse._SubParsersAction) -> None:
    m = sub.add_parser("mission", help="upload, start, download or clear a vehicle's mission, fence and rally points")
    m.add_argument("url", help="connection string (udpin:127.0.0.1:14550, tcp:HOST:PORT, /dev/ttyUSB0,57600 ...)")
    what = m.add_mutually_exclusive_group(required=True)
    what.add_argument("--upload", default=None, metavar="PLAN", help="upload this QGC .plan file")
    what.add_argument("--download", default=None, metavar="FILE", help="write what the vehicle holds to a .plan")
    what.add_argument("--clear", action="store_true", help="clear the vehicle's mission, fence and rally points")
    m.add_argument("--start", action="store_true", help="after --upload: arm and fly it (MAV_CMD_MISSION_START)")
    m.add_argument("--signing-passphrase", default=None, help="sign with SHA-256(passphrase), accept only signed")
    m.add_argument("--vehicle", type=int, default=None, help="system id of the vehicle when several speak")
    m.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    m.set_defaults(func=run_mission)


def run_mission(args: argparse.Namespace) -> int:
    from floatgs.cli import print_result
    from floatgs.link.fly_commands import connect_vehicle
    from floatgs.link.plan_file import read_plan, write_plan

    if args.start and args.upload is None:
        raise ValueError("--start: only with --upload PLAN")
    plan = read_plan(args.upload) if args.upload is not None else None
    with connect_vehicle(args) as v:
        if not v.link_status()["connected"]:
            print_result({"url": args.url, "ok": False, "steps": [], "message": "no vehicle detected"}, args.json)
            return 1
        steps: list[dict[str, Any]] = []
        if plan is not None:
            steps = upload_plan(v, plan)
            if args.start and all(s["ok"] for s in steps):
                if not v.state().armed:
                    r = v.arm()
                    steps.append({"step": "arm", "ok": r.accepted, "message": r.message})
                if all(s["ok"] for s in steps):
                    r = v.start_onboard_mission()
                    steps.append({"step": "start", "ok": r.accepted, "message": r.message})
                    time.sleep(0.2)  # the ACK is in; let the vehicle's next heartbeat show the mode
        elif args.download is not None:
            got, steps = download_plan(v)
            if all(s["ok"] for s in steps):
                kind = v.decoder.autopilot_kind
                write_plan(args.download, got, kind.autopilot_id if kind is not None else 0)
                steps.append({"step": "write", "ok": True, "message": f"wrote {args.download}"})
        else:
            for name, mission_type in mi.MISSION_TYPES.items():
                r = v.missions.clear(mission_type)
                steps.append({"step": f"clear {name}", "ok": r.ok, "message": r.message})
        result = {"url": args.url, "ok": all(s["ok"] for s in steps), "steps": steps,
                  "autopilot": v.decoder.autopilot_name(), "autopilot_mode": v.state().autopilot_mode}
    if not args.json:
        for s in steps:
            print(f"{s['step']:18s} {'ok ' if s['ok'] else 'FAIL'} {s['message']}")
    print_result(result, args.json)
    return 0 if result["ok"] else 1
