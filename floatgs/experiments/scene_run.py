"""A scene's mission flown live (by the simulated vehicle for the ground station), logged tick by tick
and judged at its end by the scene kind's own metrics function: the figures and the pass / fail that
`floatgs scene NAME --json` prints for the same mission flown headless.

The log has `floatgs.experiments.tracking.fly`'s columns (`pack_tick`); the scene world's counters
are reset when the mission leaves its start point, as a headless run starts from a fresh world.
"""

from __future__ import annotations

import math
from typing import Any

from floatgs.control.waypoints import WaypointPath
from floatgs.experiments.tracking import log_of, log_rows, pack_tick
from floatgs.scene import SceneSpec
from floatgs.scene_kinds import scene_kind
from floatgs.scene_parts import resolve
from floatgs.vehicle import FlightMode


def is_scene_mission(trajectory: Any, spec: SceneSpec | None) -> bool:
    """Whether `trajectory` is `spec`'s own mission (its waypoints' path) and the kind can judge it."""
    return (spec is not None and bool(scene_kind(spec.kind).metrics) and isinstance(trajectory, WaypointPath)
            and trajectory.segments == WaypointPath(spec.waypoints).segments)


class SceneRun:
    """One live flight of `spec`'s mission: `tick` after every control step, `result` at the end."""

    def __init__(self, spec: SceneSpec, trajectory: Any, control_dt: float) -> None:
        self.spec = spec
        self.rows = log_rows(trajectory.duration_s + control_dt, control_dt)
        self.n = 0
        self.mode = "fa"

    def begin(self, sim: Any, world: Any) -> None:
        """The mission leaves its start point: a fresh count of contacts, the flight mode noted."""
        world.reset()
        self.mode = "ua" if sim.controller.modes.mode == FlightMode.UNDERACTUATED else "fa"

    def tick(self, sim: Any, t_mission: float, ref: Any, out: Any) -> None:
        if self.n < self.rows.rows:
            pack_tick(self.rows, self.n, t_mission, sim, ref, out)
            self.n += 1

    def result(self, sim: Any, world: Any) -> dict[str, Any]:
        """The kind's metrics of the flight (with `scene`, `mode`, `sim_s` as the headless command
        prints them), `passed` first."""
        metrics = resolve(scene_kind(self.spec.kind).metrics)
        log = log_of(self.rows, self.n)
        out = metrics(self.spec, log, world, sim.plant, self.mode)
        sim_s = float(log.t[-1]) if self.n else math.nan
        return {"passed": out.pop("passed"), "scene": self.spec.name, "mode": self.mode, "sim_s": sim_s, **out}
