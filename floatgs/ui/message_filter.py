"""What a client may change: every message a browser sends passes `MessageFilter` first.

viser applies a client's GUI update to the shared widget and broadcasts it to every other browser
before any of our callbacks run, and it sets whatever attribute the update names. So the filter sits
in front of viser's handlers (an instance-level wrap of `_handle_incoming_message` on the server and
on each client connection; viser's files are untouched) and drops, before anything is applied:
- every message type the UI does not use (share tunnel, scene clicks, renders…), and a command
  (keyboard shortcut) that is not registered;
- every update that changes anything but `value`, or a value outside the widget's options or range,
  of the wrong type, or for a widget that is hidden or disabled;
- every update of a shared widget from a client that does not hold control (a watch-only client
  never does), except the widgets open to every pilot (Take control). Client-scoped widgets can
  only be reached by their own client and pass the same value checks;
- an upload that does not go to a visible, enabled upload button, is larger than
  `MAX_UPLOAD_BYTES`, comes from a client without control, or (for its parts) was not started by
  the same client.
A refused client gets the true value back (its widget snaps back) and, at most every few seconds, a
notification saying why.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from typing import Any

from viser import _messages

from floatgs.ui.ownership import ControlOwnership
from floatgs.ui.security import HandshakeGate, Role
from floatgs.ui.text import inert

log = logging.getLogger("floatgs.ui")

MAX_TEXT_CHARS = 500
MAX_UPLOAD_BYTES = 256 * 1024 * 1024
UPLOAD_PART_BYTES = 512 * 1024  # viser's client sends uploads in parts of this size
NOTIFY_EVERY_S = 2.0
SERVER_MESSAGES = (_messages.GuiUpdateMessage, _messages.FileTransferStartUpload, _messages.FileTransferPart,
                   _messages.CommandTriggerMessage)
CLIENT_MESSAGES = (_messages.GuiUpdateMessage, _messages.ViewerCameraMessage)
WATCH_ONLY = "This is a watch-only link: it cannot command the vehicle."


def _number_problem(value: Any, lo: float | None, hi: float | None) -> str | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return f"{value!r} is not a finite number"
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        return f"{value!r} is outside {lo}…{hi}"
    return None


def value_problem(impl: Any, updates: dict) -> str | None:
    """Why this update of a widget (viser handle state `impl`) must be dropped, or None if it may pass."""
    if set(updates) != {"value"}:
        return f"only 'value' may change, not {sorted(map(str, updates))}"
    value, props = updates["value"], impl.props
    if not props.visible or props.disabled:
        return "the widget is hidden or disabled"
    if isinstance(props, _messages.GuiButtonProps):
        return None if value is True else f"a button sends true, not {value!r}"
    if isinstance(props, (_messages.GuiSliderProps, _messages.GuiNumberProps)):
        return _number_problem(value, props.min, props.max)
    if isinstance(props, (_messages.GuiDropdownProps, _messages.GuiButtonGroupProps)):
        return None if isinstance(value, str) and value in props.options else f"{value!r} is not an option"
    if isinstance(props, _messages.GuiCheckboxProps):
        return None if isinstance(value, bool) else f"{value!r} is not true or false"
    if isinstance(props, _messages.GuiTextProps):
        if not isinstance(value, str) or len(value) > MAX_TEXT_CHARS:
            return f"text must be a string of at most {MAX_TEXT_CHARS} characters"
        return None
    return f"{type(props).__name__} widgets take no input here"


def upload_problem(handle: Any, message: Any) -> str | None:
    """Why an upload (`FileTransferStartUpload`) to the widget `handle` must be dropped, or None."""
    if handle is None or not isinstance(handle._impl.props, _messages.GuiUploadButtonProps):
        return "uploads go to an upload button only"
    if not handle._impl.props.visible or handle._impl.props.disabled:
        return "the upload button is hidden or disabled"
    size, parts = message.size_bytes, message.part_count
    if not 0 <= size <= MAX_UPLOAD_BYTES:
        return f"an upload may hold at most {MAX_UPLOAD_BYTES // 2**20} MiB"
    if parts != -(-size // UPLOAD_PART_BYTES):
        return f"{parts} parts do not make {size} bytes"
    return None


class MessageFilter:
    """Installed on one `viser.ViserServer` right after it starts (before any client can send)."""

    def __init__(self, server: Any, gate: HandshakeGate, ownership: ControlOwnership) -> None:
        self.server = server
        self.gate = gate
        self.ownership = ownership
        self.open_uuids: set[str] = set()  # shared widgets any pilot may use without control
        self._roles: dict[int, Role] = {}
        self._last_notice: dict[int, float] = {}
        self._uploads: dict[str, int] = {}  # transfer uuid -> the client that started it
        self._lock = threading.Lock()
        self.dropped: list[tuple[int, str, str]] = []  # (client id, message type, why), newest last

    def install(self) -> None:
        ws = self.server._websock_server
        ws._handle_incoming_message = self._wrap(ws._handle_incoming_message, None)
        ws._client_connect_cb.insert(0, self._connected)
        ws.on_client_disconnect(self._disconnected)

    def open_to_pilots(self, handle: Any) -> None:
        self.open_uuids.add(handle._impl.uuid)

    def role(self, client_id: int) -> Role | None:
        with self._lock:
            return self._roles.get(client_id)

    # -- wiring ----------------------------------------------------------------------------------
    async def _connected(self, conn: Any) -> None:
        raw = self.server._websock_server._live_connections.get(conn.client_id)
        role = self.gate.role(raw) if raw is not None else None
        if role is None:  # cannot pass the handshake gate; closed to be sure
            log.error("client %s has no role; closing it", conn.client_id)
            if raw is not None:
                await raw.close(1008, "not authorised")
            return
        with self._lock:
            self._roles[conn.client_id] = role
        conn._handle_incoming_message = self._wrap(conn._handle_incoming_message, conn)

    async def _disconnected(self, conn: Any) -> None:
        with self._lock:
            self._roles.pop(conn.client_id, None)
            self._last_notice.pop(conn.client_id, None)
            for transfer in [t for t, c in self._uploads.items() if c == conn.client_id]:
                del self._uploads[transfer]

    def _wrap(self, inner: Callable, conn: Any) -> Callable:
        async def handle(client_id: int, message: Any) -> None:
            why = self.problem(client_id, message, conn)
            if why is None:
                await inner(client_id, message)
                return
            self._refused(client_id, message, why)
        return handle

    # -- the rules -------------------------------------------------------------------------------
    def problem(self, client_id: int, message: Any, conn: Any) -> str | None:
        """Why `message` from `client_id` must be dropped in this scope (conn None: the shared
        widgets; else that client's own), or None."""
        role = self.role(client_id)
        if role is None:
            return "unknown client"
        if not isinstance(message, CLIENT_MESSAGES if conn is not None else SERVER_MESSAGES):
            return f"{type(message).__name__} is not accepted"
        if isinstance(message, _messages.FileTransferPart):
            with self._lock:
                owner = self._uploads.get(message.transfer_uuid)
            return None if owner == client_id else "a part of an upload this client did not start"
        if isinstance(message, _messages.FileTransferStartUpload):
            handle = self._handle(client_id, message.source_component_uuid, conn)
            why = upload_problem(handle, message)
            if why is None:
                why = self._control_problem(client_id, role, message.source_component_uuid)
            if why is None:
                with self._lock:
                    self._uploads[message.transfer_uuid] = client_id
            return why
        if isinstance(message, _messages.CommandTriggerMessage):  # a keyboard shortcut / command palette entry
            command = self.server.gui._command_handle_from_uuid.get(message.uuid)
            if command is None or command._impl.props.disabled:
                return "no such command"
            return None  # its callback checks control like any other command (a camera view needs none)
        if not isinstance(message, _messages.GuiUpdateMessage):
            return None
        handle = self._handle(client_id, message.uuid, conn)
        if handle is None:
            return "no such widget here"  # the other scope's handler sees it
        why = value_problem(handle._impl, message.updates)
        if why is not None or conn is not None:
            return why
        return self._control_problem(client_id, role, message.uuid)

    def _control_problem(self, client_id: int, role: Role, uuid: str) -> str | None:
        """Why `client_id` may not use the shared widget `uuid` now, or None."""
        if role is Role.WATCH:
            return WATCH_ONLY
        if uuid in self.open_uuids:
            return None
        verdict = self.ownership.check(client_id)
        return None if verdict.accepted else verdict.message

    def _handle(self, client_id: int, uuid: str, conn: Any) -> Any:
        if conn is None:
            return self.server.gui._gui_input_handle_from_uuid.get(uuid)
        client = self.server.get_clients().get(client_id)
        return client.gui._gui_input_handle_from_uuid.get(uuid) if client is not None else None

    def _refused(self, client_id: int, message: Any, why: str) -> None:
        if why == "no such widget here":
            return
        with self._lock:
            self.dropped.append((client_id, type(message).__name__, why))
            del self.dropped[:-100]
        log.info("dropped %s from client %s: %s", type(message).__name__, client_id, why)
        client = self.server.get_clients().get(client_id)
        if client is None or not isinstance(message, _messages.GuiUpdateMessage):
            return
        handle = self.server.gui._gui_input_handle_from_uuid.get(message.uuid)
        if handle is not None and not handle._impl.is_button:  # the browser already shows its value
            client._websock_connection.queue_message(
                _messages.GuiUpdateMessage(message.uuid, {"value": handle._impl.value}))
        now = time.monotonic()
        with self._lock:
            if now - self._last_notice.get(client_id, -math.inf) < NOTIFY_EVERY_S:
                return
            self._last_notice[client_id] = now
        client.add_notification("Command refused", inert(why), auto_close_seconds=5.0, color="yellow")
