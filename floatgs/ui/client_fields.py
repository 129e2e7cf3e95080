"""The free-text fields each browser types into for itself: connection string, signing key, go-to.

They are client-scoped widgets placed in the shared folders: what one browser types is never shown
in (or changed by) another, and the signing passphrase never leaves the browser that typed it and
the server. A press of a shared button (Connect, Go) reads the fields of the client that pressed it.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

DEFAULT_CONNECTION = "udpin:127.0.0.1:14550"
DEFAULT_GOTO = "0, 0, 1"


@dataclass(frozen=True)
class Fields:
    connection: Any
    passphrase: Any
    goto: Any


class ClientFields:
    """One `Fields` per connected client, created in the given folders at the given orders."""

    def __init__(self, vehicle_folder: Any, link_order: float, setpoint_folder: Any, goto_order: float) -> None:
        self.vehicle_folder, self.link_order = vehicle_folder, link_order
        self.setpoint_folder, self.goto_order = setpoint_folder, goto_order
        self.link_visible = False
        self._fields: dict[int, Fields] = {}
        self._lock = threading.Lock()

    def add(self, client: Any) -> Fields:
        gui = client.gui
        # Under the lock: a source switch meanwhile either finds these fields or is found by them (a
        # client joining as the pilot picks MAVLink would otherwise get fields hidden for good).
        with self._lock:
            with self.vehicle_folder:
                connection = gui.add_text("Connection", DEFAULT_CONNECTION, visible=self.link_visible,
                                          order=self.link_order,
                                          hint="pymavlink connection string of the drone (or of `floatgs sitl`)")
                passphrase = gui.add_text("Signing key", "", visible=self.link_visible,
                                          order=self.link_order + 0.01,
                                          hint="MAVLink 2 signing passphrase; empty: unsigned. Only this browser "
                                               "sees what you type.")
            with self.setpoint_folder:
                goto = gui.add_text("Go to x, y, z (m)", DEFAULT_GOTO, order=self.goto_order,
                                    hint="Type a position and press Go")
            fields = Fields(connection, passphrase, goto)
            self._fields[client.client_id] = fields
        return fields

    def remove(self, client_id: int) -> None:
        with self._lock:
            self._fields.pop(client_id, None)

    def of(self, client_id: int) -> Fields:
        """The fields of `client_id`; a KeyError naming it if that client is not connected."""
        with self._lock:
            fields = self._fields.get(client_id)
        if fields is None:
            raise KeyError(f"client #{client_id} has no fields (not connected)")
        return fields

    def show_link(self, visible: bool) -> None:
        """Show or hide every client's connection and signing-key fields (the source changed)."""
        with self._lock:
            self.link_visible = visible
            for f in self._fields.values():
                try:
                    f.connection.visible = f.passphrase.visible = visible
                except Exception:  # the client may be going away
                    pass
