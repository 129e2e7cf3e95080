"""Notifications to one browser."""

from __future__ import annotations

from typing import Any

from floatgs.ui.text import inert


def notify(client: Any, title: str, body: str, color: str = "blue", seconds: float = 5.0) -> None:
    """A notification on `client`'s page (none when the change came from the server: no client); its
    text is shown as text (`inert`), never as HTML."""
    if client is not None:
        client.add_notification(inert(title, 200), inert(body), auto_close_seconds=seconds, color=color)
