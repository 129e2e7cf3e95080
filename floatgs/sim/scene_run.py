"""A scene's mission flown live (by the simulated vehicle for the ground station), logged tick by tick
and judged at its end by the scene kind's own metrics function: the figures and the pass / fail that
`floatgs scene NAME --json` prints for the same mission flown headless.

The log has the headless flight's columns (`floatgs.sim.flight_log`, the world's `log_value` in its
`extra` column); the scene world's state is reset when the mission leaves its start point, as a
headless run starts from a fresh world. The metrics function is the one the kind names in the
registry (`floatgs.scene_kinds`), resolved when the mission is judged.
"""

from __future__ import annotations

import math
from typing import Any

from floatgs.control.waypoints import WaypointPath
from floatgs.scene import SceneSpec
from floatgs.scene_kinds import scene_kind
from floatgs.scene_parts import resolve
from floatgs.sim.flight_log import log_of, log_rows, pack_tick
from floatgs.sim.scenes.base import SceneWorld
from floatgs.vehicle import FlightMode


def is_scene_mission(trajectory: Any, spec: SceneSpec | None) -> bool:
    """Whether `trajectory` is `spec`'s own mission (its waypoints' path) and the kind can judge it."""
    return (spec is not None and bool(scene_kind(spec.kind).metrics) and isinstance(trajectory, WaypointPath)
            and trajectory.segments == WaypointPath(spec.waypoints).segments)


class SceneRun:
    """One live flight of `spec`'s mission in `world`: `begin` when it leaves its start, `tick` after
    every control step, `result` at the end."""

    def __init__(self, spec: SceneSpec, world: SceneWorld, trajectory: Any, control_dt: float) -> None:
        self.spec = spec
        self.world = world
        self.rows = log_rows(trajectory.duration_s + control_dt, control_dt)
        self.n = 0
        self.mode = "fa"

    def begin(self, sim: Any) -> None:
        """The mission leaves its start point: a fresh world (contacts, water, hooks), the mode noted."""
        self.world.reset()
        self.mode = "ua" if sim.controller.modes.mode == FlightMode.UNDERACTUATED else "fa"

    def tick(self, sim: Any, t_mission: float, ref: Any, out: Any) -> None:
        if self.n < self.rows.rows:
            pack_tick(self.rows, self.n, t_mission, sim, ref, out, self.world.log_value())
            self.n += 1

    def result(self, sim: Any) -> dict[str, Any]:
        """The kind's metrics of the flight (with `scene`, `mode`, `sim_s` as the headless command
        prints them), `passed` first."""
        metrics = resolve(scene_kind(self.spec.kind).metrics)
        log = log_of(self.rows, self.n)
        out = metrics(self.spec, log, self.world, sim.plant, self.mode)
        sim_s = float(log.t[-1]) if self.n else math.nan
        return {"passed": out.pop("passed"), "scene": self.spec.name, "mode": self.mode, "sim_s": sim_s, **out}
