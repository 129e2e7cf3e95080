"""Scene builders: put a `SceneSpec` into a `Simulation`'s PyBullet world.

`build_scene(sim, spec, **options)` returns a `SceneWorld`: the bodies it made, `update(sim, mission,
t)` called once per control tick (hooks, pouring), per-physics-step forces registered in
`sim.physics_hooks` (cloth wake drag, water particles), and `snapshot()` — copies of the moving
things (cloth vertices/faces, water drops) for the UI. `scene_airframe` adds a scene's payload
(the watering can) to the airframe the controller is told about.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from floatgs.airframe.params import AirframeParams
from floatgs.scene import SceneSpec
from floatgs.sim.scenes.base import SceneWorld, add_static_geometry


def scene_airframe(spec: SceneSpec | None, params: AirframeParams) -> AirframeParams:
    """The airframe flying `spec`: for the watering scene, with the can and its water on board."""
    if spec is None or spec.kind != "watering":
        return params
    w = spec.params
    body = dataclasses.replace(params.body, mass_kg=params.body.mass_kg + w.can_mass_kg + w.water_kg)
    return dataclasses.replace(params, body=body)


def build_scene(sim: Any, spec: SceneSpec, **options: Any) -> SceneWorld:
    if spec.kind == "gap":
        from floatgs.sim.scenes.gap import GapWorld

        return GapWorld(sim, spec, **options)
    if spec.kind == "curtain":
        from floatgs.sim.scenes.curtain import CurtainWorld

        return CurtainWorld(sim, spec, **options)
    if spec.kind == "watering":
        from floatgs.sim.scenes.watering import WateringWorld

        return WateringWorld(sim, spec, **options)
    world = SceneWorld(sim, spec)
    add_static_geometry(sim.client, spec.geometry)
    return world


__all__ = ["SceneWorld", "build_scene", "scene_airframe"]
