"""Keyboard shortcuts (viser's command palette hotkeys) and the Help tab that lists them with what
the colours, markers and figures in the view mean.

One table, `shortcuts(panels)`, both registers the hotkeys and writes the help: what is listed is
what is bound. viser's own camera keys (W A S D Q E and the arrows, while the 3-D view has focus)
are left alone; a hotkey is ignored while typing in a text box.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from floatgs.ui.viser_shim import HotkeyKey, KeyModifier

if TYPE_CHECKING:
    from floatgs.ui.panels import Panels


@dataclass(frozen=True)
class Shortcut:
    key: HotkeyKey  # "space", "T", "1", ...
    modifier: KeyModifier | None
    label: str
    description: str
    action: Callable[[Any], None]  # called with the command event (event.client, event.client_id)
    needs_control: bool = True  # a command to the vehicle (the camera is each browser's own)
    stop: bool = False  # a stop command: on the stop lane (`floatgs.ui.lanes`)


KEY_NAMES = {"space": "Space"}


def key_name(s: Shortcut) -> str:
    key = KEY_NAMES.get(s.key, s.key)
    return f"{s.modifier.capitalize()}+{key}" if s.modifier else key


def shortcuts(panels: Panels) -> list[Shortcut]:
    pilot, actions, missions = panels.station.pilot, panels.actions, panels.mission_panel
    def show(view: str) -> Callable[[Any], None]:
        return lambda event: pilot.set_view(event.client, view)

    keys: tuple[HotkeyKey, ...] = ("1", "2", "3", "4")
    views = [Shortcut(key, None, f"Camera: {v}", f"{v} view", show(v), needs_control=False)
             for key, v in zip(keys, ("Follow", "Top", "Side", "Free"), strict=True)]
    return [
        Shortcut("space", None, "Hold", "Stop any mission and hold the current position.",
                 lambda ev: actions.hold(ev.client), stop=True),
        Shortcut("T", None, "Take off", "Take off to the height in the Flight folder (asks first if disarmed).",
                 actions.ask_takeoff),
        Shortcut("L", None, "Land", "Descend where it is; it disarms on the floor.",
                 lambda ev: actions.land(ev.client), stop=True),
        Shortcut("P", None, "Pause / Resume", "Freeze or resume the simulation (or a streamed mission).",
                 lambda ev: missions.set_paused(ev.client, not missions.paused)),
        Shortcut("K", "shift", "Emergency stop", "Asks, then cuts the motors: the drone falls.",
                 actions.ask_emergency_stop, stop=True),
        *views,
    ]


COLOURS_MD = """**In the 3-D view**
- Grey see-through hull: the drone; orange-red vanes θ1 (upper) and θ2 (lower), blue vanes δ1, δ2.
- Orange arrow: total rotor thrust; magenta arrow: the lateral force the vanes make.
- Green ball with axes: the reference (where the drone should be, and its attitude).
- Green trail: the reference's path; blue trail: the path flown (last 8 s).
- Grey line and disc under the drone: its height above the floor and the point below it.
- Thin grey box: the workspace (setpoints and missions stay inside it).
- "LINK LOST" tag on the drone: nothing new arrives; it is drawn where it was last heard from.

**In the state bar** (hover a chip for its meaning): green fine, blue information, orange attention,
red act now, grey no data or no longer live.
- RTF: real-time factor, simulated seconds per wall second (1.00 = real time).
- RMSE: root-mean-square distance from the reference since the mission started or the drone armed.

**Plots** (in the Live plots drawer, right edge): hover a chart to read the values under the cursor
in its legend; reference dashed; grey dashed lines are actuator limits.
"""


class HelpPanel:
    """Registers the hotkeys for every browser and fills the Help tab."""

    def __init__(self, panels: Panels, tab_container: Any) -> None:
        gui = panels.gui
        self.items = shortcuts(panels)
        self.commands: dict[str, Any] = {}  # by label: what a browser's key press triggers
        for s in self.items:
            cmd = gui.add_command(s.label, description=s.description, hotkey=s.key, modifier=s.modifier)
            self.commands[s.label] = cmd
            cmd.on_trigger(panels.guard(s.action, needs_control=s.needs_control, stop=s.stop))
        rows = "\n".join(f"| **{key_name(s)}** | {s.label} | {s.description} |" for s in self.items)
        with tab_container:
            gui.add_markdown("**Keyboard shortcuts** (not while typing in a box; Ctrl+K lists them too)\n\n"
                             "| Key | Does | |\n|---|---|---|\n" + rows +
                             "\n| W A S D Q E, arrows | Move the camera | viser's own (3-D view focused) |"
                             "\n| Mouse wheel | Zoom | towards the point under the cursor |")
            gui.add_markdown(COLOURS_MD)
