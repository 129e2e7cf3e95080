"""A viser websocket client without a browser: what `floatgs bench --soak` watches and flies with.

It speaks viser 1.1.1's wire protocol (read from its installed `viser.infra`): the subprotocol
`viser-v<version>`; server → client frames are `[8 B msgpack size][8 B compressed size][zstd msgpack]`
followed by the raw binary buffers of numpy arrays, the msgpack holding `{"messages": [...]}`; client →
server messages are plain msgpack dicts with a `type` (e.g. `GuiUpdateMessage` with `uuid` and
`updates`). Every frame is decoded as a browser would (so the server's cost is measured, not the
browser's), and the GUI is mirrored: widgets by label, markdown and HTML texts, notifications, modals.
"""

from __future__ import annotations

import collections
import html
import re
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import msgspec
import zstandard

NOTIFICATIONS_KEPT = 50
_CONTAINERS = ("Folder", "Form", "Panel", "TabGroup", "Markdown", "Html")
_TAG = re.compile(r"<[^>]*>")


@dataclass
class Widget:
    uuid: str
    kind: str  # the message type without "Gui" / "Message": Button, ButtonGroup, Markdown, Slider, ...
    label: str
    container: str
    props: dict[str, Any] = field(default_factory=dict)
    value: Any = None
    received_s: float = 0.0  # monotonic time the frame that last created or updated it arrived


def decode_frame(frame: bytes) -> list[dict[str, Any]]:
    """The messages of one server → client websocket frame."""
    size = int.from_bytes(frame[0:8], "little")
    csize = int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(frame[16:16 + csize], max_output_size=size)
    return list(msgspec.msgpack.decode(inner).get("messages", ()))


class ViserClient:
    """One websocket connection to a viser server, decoded in a background thread (thread-safe reads)."""

    def __init__(self, url: str, token: str | None = None, origin: str | None = None,
                 timeout_s: float = 30.0) -> None:
        from urllib.parse import urlencode, urlsplit, urlunsplit

        import viser
        from websockets.sync.client import connect
        from websockets.typing import Subprotocol

        parts = urlsplit(url)
        query = parts.query
        if token:
            query = "&".join(q for q in (query, urlencode({"token": token})) if q)
        ws_url = urlunsplit(("wss" if parts.scheme == "https" else "ws", parts.netloc, parts.path or "/", query, ""))
        # A browser sends its page's origin; so does this client unless told another.
        headers = {"Origin": origin or f"{'https' if parts.scheme == 'https' else 'http'}://{parts.netloc}"}
        self._ws = connect(ws_url, subprotocols=[Subprotocol(f"viser-v{viser.__version__}")],
                           additional_headers=headers, open_timeout=timeout_s, max_size=None,
                           compression=None)
        self._lock = threading.Lock()
        self.widgets: dict[str, Widget] = {}
        self.modals: dict[str, str] = {}  # uuid → title
        self.notifications: collections.deque[tuple[str, str, str]] = collections.deque(maxlen=NOTIFICATIONS_KEPT)
        self.notification_counts: collections.Counter[str] = collections.Counter()  # by title, since connecting
        self.frames = 0
        self.bytes = 0
        self.messages = 0
        self.closed = threading.Event()
        self.error: str = ""
        self._thread = threading.Thread(target=self._run, name="viser-client", daemon=True)
        self._thread.start()
        # viser counts a client as connected (runs on_client_connect) at its first camera message.
        self.send({"type": "ViewerCameraMessage", "wxyz": (1.0, 0.0, 0.0, 0.0), "position": (3.0, -3.0, 2.0),
                   "fov": 1.0, "near": 0.01, "far": 100.0, "image_height": 800, "image_width": 1280,
                   "look_at": (0.0, 0.0, 0.8), "up_direction": (0.0, 0.0, 1.0)})

    # -- receiving ---------------------------------------------------------------------------------
    def _run(self) -> None:
        try:
            for frame in self._ws:
                if isinstance(frame, str):
                    continue
                received_s = time.monotonic()
                messages = decode_frame(frame)
                with self._lock:
                    self.frames += 1
                    self.bytes += len(frame)
                    self.messages += len(messages)
                    for m in messages:
                        self._apply(m, received_s)
        except Exception as exc:  # the connection closed or broke: the reader says so
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            self.closed.set()

    def _apply(self, m: dict[str, Any], received_s: float) -> None:
        kind = m.get("type", "")
        if kind == "GuiUpdateMessage":
            w = self.widgets.get(m["uuid"])
            if w is not None:
                w.received_s = received_s
                for k, v in m["updates"].items():
                    if k == "value":
                        w.value = v
                    else:
                        w.props[k] = v
        elif kind == "GuiRemoveMessage":
            self.widgets.pop(m["uuid"], None)
        elif kind == "GuiModalMessage":
            self.modals[m["uuid"]] = m["title"]
        elif kind == "GuiCloseModalMessage":
            self.modals.pop(m["uuid"], None)
        elif kind in ("NotificationShowMessage", "NotificationUpdateMessage"):
            p = m["props"]
            self.notifications.append((p["title"], p["body"], str(p.get("color"))))
            if kind == "NotificationShowMessage":
                self.notification_counts[p["title"]] += 1
        elif kind.startswith("Gui") and kind.endswith("Message") and isinstance(m.get("props"), dict) \
                and "uuid" in m:
            props = dict(m["props"])
            self.widgets[m["uuid"]] = Widget(m["uuid"], kind[3:-7], str(props.get("label") or ""),
                                             str(m.get("container_uuid", "")), props, m.get("value"),
                                             received_s)

    # -- reading the mirrored GUI --------------------------------------------------------------------
    def find(self, label: str, kind: str | None = None) -> Widget | None:
        """The widget labelled `label` (of `kind`; without one, an input: not a folder of that name)."""
        with self._lock:
            for w in self.widgets.values():
                if w.label == label and (w.kind == kind if kind else w.kind not in _CONTAINERS):
                    return w
        return None

    def wait_for(self, label: str, kind: str | None = None, timeout_s: float = 30.0) -> Widget:
        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end:
            w = self.find(label, kind)
            if w is not None:
                return w
            if self.closed.is_set():
                raise ConnectionError(f"viser client: the connection closed ({self.error})")
            time.sleep(0.02)
        raise TimeoutError(f"viser client: no widget {label!r} after {timeout_s:.0f} s")

    def markdowns(self) -> list[str]:
        """The markdown widgets' sources."""
        with self._lock:
            return [str(w.props.get("_markdown", "")) for w in self.widgets.values() if w.kind == "Markdown"]

    def _texts_received(self) -> list[tuple[str, float]]:
        """The text of every markdown and HTML widget (tags dropped, entities resolved: as the page
        shows HTML; markdown as written), with when it last arrived."""
        with self._lock:
            return [(str(w.props.get("_markdown", "")) if w.kind == "Markdown"
                     else html.unescape(_TAG.sub("", str(w.props.get("content", "")))), w.received_s)
                    for w in self.widgets.values() if w.kind in ("Markdown", "Html")]

    def text_containing(self, text: str) -> str | None:
        """The first markdown or HTML widget whose text contains `text`; returned as shown."""
        found = self.text_received_containing(text)
        return found[0] if found else None

    def text_received_containing(self, text: str) -> tuple[str, float] | None:
        """`text_containing` with the monotonic time its last update arrived: when the server sent
        what it shows, to within the link's latency."""
        return next(((m, t) for m, t in self._texts_received() if text in m), None)

    def notified(self, title: str) -> list[tuple[str, str, str]]:
        with self._lock:
            return [n for n in self.notifications if n[0] == title]

    # -- sending -------------------------------------------------------------------------------------
    def send(self, message: dict[str, Any]) -> None:
        self._ws.send(msgspec.msgpack.encode(message))

    def set_value(self, label: str, value: Any, kind: str | None = None) -> None:
        """What a browser sends when the user changes the widget `label` (a button group: `value` is
        the option pressed; a button: True)."""
        w = self.wait_for(label, kind)
        with self._lock:
            w.value = value  # the browser's widget shows what its user picked (viser echoes it to the others)
        self.send({"type": "GuiUpdateMessage", "uuid": w.uuid, "updates": {"value": value}})

    def click(self, label: str) -> None:
        self.set_value(label, True, "Button")

    def close(self) -> None:
        try:
            self._ws.close()
        finally:
            self._thread.join(timeout=5.0)
