"""Asking before an action that cannot be taken back: a modal on one browser, Confirm or Cancel."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

ARMED_SWITCH_TEXT = ("The drone is **ARMED**{flying}. {what} closes this vehicle: a simulated drone is "
                     "discarded wherever it is; over MAVLink the vehicle keeps flying on its own, with nobody "
                     "here commanding it. Land it first if you can.")


def ask(client: Any, title: str, text_md: str, confirm_label: str, on_confirm: Callable[[Any], None],
        on_cancel: Callable[[], None] | None = None, color: str = "red",
        guard: Callable[[Callable[[Any], None]], Callable[[Any], None]] | None = None) -> None:
    """Show `title` / `text_md` on `client`; `on_confirm(event)` runs on Confirm (through `guard`, the
    panels' ownership and error wrapper, when given), `on_cancel()` on Cancel."""
    with client.gui.add_modal(title) as modal:
        client.gui.add_markdown(text_md)
        confirm = client.gui.add_button(confirm_label, color=color)
        cancel = client.gui.add_button("Cancel")

    def do_confirm(event: Any) -> None:
        modal.close()
        on_confirm(event)

    def do_cancel(_event: Any) -> None:
        modal.close()
        if on_cancel is not None:
            on_cancel()

    confirm.on_click(guard(do_confirm) if guard is not None else do_confirm)
    cancel.on_click(do_cancel)


def armed_switch_text(what: str, airborne: bool) -> str:
    return ARMED_SWITCH_TEXT.format(what=what, flying=" and flying" if airborne else "")


def switch_after_asking(event: Any, armed: bool, airborne: bool, title: str, what: str | None,
                        switch: Callable[[Any], None], revert: Callable[[], None],
                        guard: Callable[[Callable[[Any], None]], Callable[[Any], None]]) -> None:
    """`switch(event)` now, or, with the drone armed and `what` (the switch's sentence) given, once the
    pilot confirms in a modal titled `title` (Cancel: `revert()`)."""
    if armed and what is not None:
        ask(event.client, title, armed_switch_text(what, airborne), "Switch anyway", switch, on_cancel=revert,
            guard=guard)
        return
    switch(event)
