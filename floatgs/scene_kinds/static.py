"""A static obstacle course: the scene file's boxes and cylinders collide, and a mission of waypoints
(each leg fully actuated or underactuated) threads them. A new course is one TOML file, no code."""

from __future__ import annotations

from dataclasses import dataclass

from floatgs.config import require_within
from floatgs.scene_parts import MAX_SIZE_M, SceneKind


@dataclass(frozen=True)
class StaticCriteria:
    """Passed: at most `max_penetrations` contact points with an obstacle at distance < 0 during the
    whole run, and the drone ends within `final_tolerance_m` of the last waypoint."""

    final_tolerance_m: float
    max_penetrations: int = 0

    def validate(self) -> None:
        require_within(1e-3, MAX_SIZE_M, final_tolerance_m=self.final_tolerance_m)
        require_within(0, 1_000_000, max_penetrations=self.max_penetrations)


KIND = SceneKind(
    name="static", params=None, criteria=StaticCriteria,
    world="floatgs.sim.scenes.static:StaticWorld",
    runner="floatgs.experiments.scene_static:run_static",
    config="floatgs.experiments.scene_static:StaticConfig",
    plot="floatgs.experiments.scene_plots:plot_static",
    metrics="floatgs.sim.scenes.static:static_metrics",
)
