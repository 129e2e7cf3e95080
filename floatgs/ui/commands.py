"""`floatgs serve`: the web UI flying the simulated drone, paced to real time."""

from __future__ import annotations

import argparse
import time


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="web UI: fly the simulated drone (or a MAVLink one) from the browser")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default 127.0.0.1: only this machine can arm the drone)")
    p.add_argument("--port", type=int, default=8080, help="TCP port (default 8080)")
    p.add_argument("--scene", default=None, help="scene to start in (default: gap, or an empty world)")
    p.add_argument("--recordings", default="recordings",
                   help="directory the Record button writes its CSV files to (default recordings)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from floatgs.ui.app import GroundStation, available_scenes

    if not 0 < args.port < 65536:
        raise ValueError(f"--port: must be 1-65535, got {args.port}")
    if args.scene is not None and args.scene not in available_scenes():
        raise ValueError(f"--scene: unknown scene {args.scene!r}; known: {', '.join(available_scenes())}")
    station = GroundStation(host=args.host, port=args.port, scene=args.scene, recordings_dir=args.recordings)
    station.start()
    print(f"floatgs ground station: {station.url}  (scene {station.scene_name}; Ctrl-C to stop)", flush=True)
    try:
        while True:
            time.sleep(1.0)
    finally:
        station.stop()
