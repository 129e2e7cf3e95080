"""Notifications to one browser."""

from __future__ import annotations

from typing import Any


def notify(client: Any, title: str, body: str, color: str = "blue", seconds: float = 5.0) -> None:
    """A notification on `client`'s page (none when the change came from the server: no client)."""
    if client is not None:
        client.add_notification(title, body, auto_close_seconds=seconds, color=color)
