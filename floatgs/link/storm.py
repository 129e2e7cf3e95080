"""A fake vehicle that floods a ground station, the way an attacker would: one plain UDP socket and
pymavlink's packing, nothing of floatgs's link. It sends a PX4 flight controller's HEARTBEAT at
`--heartbeat-hz` (until `--heartbeats-s`), and from `--lead-s` on, between them and as fast as it can,
PARAM_VALUEs of `--names` distinct new names and, with `--also`, another message type, until
`--count` messages or `--seconds`. For the storm tests and `floatgs bench --link`:

    python -m floatgs.link.storm PORT [--count N] [--seconds S] [--heartbeats-s S] ...

prints one JSON line of what it sent.
"""

from __future__ import annotations

import argparse
import json
import math
import socket
import sys
import time

from floatgs.link.codec import mavlink

SYSTEM, COMPONENT = 1, 1
MAV_TYPE_QUADROTOR, MAV_AUTOPILOT_PX4 = 2, 12


def flood_packets(mav: object, names: int, also: str) -> list[bytes]:
    """`names` PARAM_VALUEs of distinct names (and as many `also` messages, interleaved), packed."""
    m = mavlink()
    out = []
    for i in range(names):
        out.append(bytes(m.MAVLink_param_value_message(f"STORM{i:011d}".encode(), float(i), 9, 65534, i % 65534)
                         .pack(mav)))
        if also == "ATTITUDE":
            out.append(bytes(m.MAVLink_attitude_message(i, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0).pack(mav)))
        elif also == "STATUSTEXT":
            out.append(bytes(m.MAVLink_statustext_message(6, f"storm {i}".encode()).pack(mav)))
    return out


def run(port: int, count: int, seconds: float, heartbeats_s: float, heartbeat_hz: float, lead_s: float,
        names: int, also: str) -> dict[str, int]:
    m = mavlink()
    mav = m.MAVLink(None, srcSystem=SYSTEM, srcComponent=COMPONENT)
    packets = flood_packets(mav, names, also)
    dest = ("127.0.0.1", port)
    sent = heartbeats = 0
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        t0 = time.monotonic()
        next_hb = t0
        while (now := time.monotonic()) - t0 < seconds and sent < count:
            if now >= next_hb and now - t0 < heartbeats_s:
                hb = m.MAVLink_heartbeat_message(MAV_TYPE_QUADROTOR, MAV_AUTOPILOT_PX4, 0, 0, 4, 3)
                sock.sendto(bytes(hb.pack(mav)), dest)
                heartbeats += 1
                next_hb = now + 1.0 / heartbeat_hz
            if now - t0 < lead_s:
                time.sleep(0.01)
                continue
            start = sent % len(packets)
            for data in packets[start:start + 200]:  # a slice between two clock reads
                try:
                    sock.sendto(data, dest)
                except OSError:  # the receiver's buffer is full (ENOBUFS): the storm goes on
                    pass
                sent += 1
    return {"sent": sent, "heartbeats": heartbeats}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m floatgs.link.storm", description=__doc__.splitlines()[0])
    p.add_argument("port", type=int, help="the ground station's udpin port on 127.0.0.1")
    p.add_argument("--count", type=int, default=400_000, help="flood messages to send (default 400 000)")
    p.add_argument("--seconds", type=float, default=math.inf, help="stop after this long (default: at --count)")
    p.add_argument("--heartbeats-s", type=float, default=math.inf, help="stop heartbeats after this long")
    p.add_argument("--heartbeat-hz", type=float, default=2.0, help="heartbeat rate (default 2)")
    p.add_argument("--lead-s", type=float, default=1.0, help="heartbeats only this long first (default 1)")
    p.add_argument("--names", type=int, default=400_000, help="distinct parameter names (default 400 000)")
    p.add_argument("--also", choices=("none", "ATTITUDE", "STATUSTEXT"), default="none",
                   help="a second message type, interleaved")
    args = p.parse_args(argv)
    if not (0 < args.port < 65536 and args.count > 0 and args.names > 0 and args.heartbeat_hz > 0):
        p.error("port must be 1..65535; --count, --names, --heartbeat-hz positive")
    print(json.dumps(run(args.port, args.count, args.seconds, args.heartbeats_s, args.heartbeat_hz, args.lead_s,
                         args.names, args.also)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
