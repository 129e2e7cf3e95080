"""The curtain scene (placeholder: static geometry only until its physics lands)."""

from __future__ import annotations

from typing import Any

from floatgs.scene import SceneSpec
from floatgs.sim.scenes.base import SceneWorld, add_static_geometry


class CurtainWorld(SceneWorld):
    def __init__(self, sim: Any, spec: SceneSpec, **options: Any) -> None:
        super().__init__(sim, spec)
        self.bodies = add_static_geometry(sim.client, spec.geometry)
