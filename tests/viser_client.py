"""A raw websocket client speaking viser 1.1.1's protocol, for attacking the ground station in tests.

Client → server: one msgpack map per binary frame, {"type": <message class name>, **fields}.
Server → client: [8 B inner length][8 B compressed length][zstd(msgpack {"messages": [...]})][binary
buffers]; `received_text` decompresses what arrived so a test can search it.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import msgspec.msgpack
import viser
import websockets.sync.client
import zstandard

PROTOCOL = f"viser-v{viser.__version__}"
CAMERA = {"type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0], "position": [3.0, 3.0, 3.0],
          "fov": 1.0, "near": 0.01, "far": 100.0, "image_height": 600, "image_width": 800,
          "look_at": [0.0, 0.0, 0.0], "up_direction": [0.0, 0.0, 1.0]}


def ws_url(http_url: str) -> str:
    return http_url.replace("http://", "ws://", 1)


def connect(http_url: str, origin: str | None = "same", **headers: str) -> Any:
    """A websocket to the page at `http_url` (same Origin as a browser would send, unless given)."""
    extra = dict(headers)
    if origin == "same":
        origin = http_url.split("/?")[0].rstrip("/")
    if origin is not None:
        extra["Origin"] = origin
    return websockets.sync.client.connect(ws_url(http_url), subprotocols=[PROTOCOL], additional_headers=extra,
                                          max_size=None, open_timeout=10)


class RawClient:
    """A connected, registered viser client (it sent a camera, so the UI counts it) that keeps what it
    receives."""

    def __init__(self, station: Any, http_url: str, timeout_s: float = 20.0) -> None:
        before = set(station.server.get_clients())
        self.ws = connect(http_url)
        self.frames: list[bytes] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        self.send(CAMERA)
        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end:
            new = set(station.server.get_clients()) - before
            if new:
                self.client_id = new.pop()
                break
            time.sleep(0.02)
        else:
            raise AssertionError("the raw client was never registered")
        t_end = time.monotonic() + timeout_s  # the UI's own connect callback (fields, labels) runs in a pool
        while self.client_id not in station.ownership.clients and time.monotonic() < t_end:
            time.sleep(0.02)

    def _read(self) -> None:
        try:
            for frame in self.ws:
                self.frames.append(frame)
        except Exception:
            pass

    def send(self, message: dict) -> None:
        self.ws.send(msgspec.msgpack.encode(message))

    def update(self, handle: Any, **updates: Any) -> None:
        self.send({"type": "GuiUpdateMessage", "uuid": handle._impl.uuid, "updates": updates})

    def received_text(self) -> bytes:
        out = []
        dctx = zstandard.ZstdDecompressor()
        for frame in list(self.frames):
            inner = int.from_bytes(frame[0:8], "little")
            size = int.from_bytes(frame[8:16], "little")
            out.append(dctx.decompress(frame[16:16 + size], max_output_size=inner))
        return b"".join(out)

    def close(self) -> None:
        self.ws.close()
