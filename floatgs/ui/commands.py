"""`floatgs serve`: the web UI flying the simulated drone, paced to real time."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from floatgs.ui.security import Access, is_loopback, token_from_file


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="web UI: fly the simulated drone (or a MAVLink one) from the browser")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default 127.0.0.1: only this machine can reach the UI)")
    p.add_argument("--port", type=int, default=8080, help="TCP port (default 8080)")
    p.add_argument("--scene", default=None, help="scene to start in (default: gap, or an empty world)")
    p.add_argument("--recordings", default="recordings",
                   help="directory the Record button writes its CSV files to (default recordings)")
    auth = p.add_mutually_exclusive_group()
    auth.add_argument("--token", default=None,
                      help="the access token (default: a new random one each start, printed in the URL)")
    auth.add_argument("--token-file", type=Path, default=None,
                      help="read the token from this file (created with a random one, mode 0600, if missing)")
    auth.add_argument("--no-auth", action="store_true",
                      help="DANGEROUS: no token; any web page this browser opens could fly the drone")
    p.set_defaults(func=run)


def access_from(args: argparse.Namespace) -> Access:
    if args.no_auth:
        return Access.create(auth=False)
    if args.token_file is not None:
        return Access.create(token_from_file(args.token_file))
    return Access.create(args.token)


def warnings_for(args: argparse.Namespace) -> list[str]:
    out = []
    if not is_loopback(args.host):
        out.append(f"--host {args.host}: the UI is reachable from other machines, over plain HTTP (the token "
                   "can be read on the network). Prefer 127.0.0.1 and an SSH tunnel.")
    if args.no_auth:
        out.append("--no-auth: NO ACCESS TOKEN. Every web page open in any browser on this machine"
                   + ("" if is_loopback(args.host) else ", and everyone on the network,")
                   + " can arm and fly the drone.")
    return out


def run(args: argparse.Namespace) -> int:
    from floatgs.ui.app import GroundStation, available_scenes

    if not 0 < args.port < 65536:
        raise ValueError(f"--port: must be 1-65535, got {args.port}")
    if args.scene is not None and args.scene not in available_scenes():
        raise ValueError(f"--scene: unknown scene {args.scene!r}; known: {', '.join(available_scenes())}")
    access = access_from(args)
    for warning in warnings_for(args):
        print(f"floatgs: WARNING: {warning}", file=sys.stderr, flush=True)
    station = GroundStation(host=args.host, port=args.port, scene=args.scene, access=access,
                            recordings_dir=args.recordings)
    station.start()
    print(f"floatgs ground station: {station.url}  (the pilot link; scene {station.scene_name}; Ctrl-C to stop)\n"
          f"  watch-only link:      {station.watch_url}", flush=True)
    try:
        while True:
            time.sleep(1.0)
    finally:
        station.stop()
