"""Scene builders: put a `SceneSpec` into a `Simulation`'s PyBullet world.

`build_scene(sim, spec, **options)` returns a `SceneWorld` of the class the scene's kind names in the
registry (`floatgs.scene_kinds`): the bodies it made, `update(sim, mission, t)` called once per
control tick (contacts, hooks, pouring), per-physics-step forces registered in `sim.physics_hooks`,
called before each physics step (cloth wake drag and the cloth's pull), and `snapshot()` — copies of
the moving things (cloth vertices/faces, water drops) for the UI. `scene_airframe` adds a scene's
payload (the watering can) to the airframe the controller is told about.
"""

from __future__ import annotations

from typing import Any

from floatgs.airframe.params import AirframeParams
from floatgs.scene import SceneSpec
from floatgs.scene_kinds import scene_kind
from floatgs.scene_parts import resolve
from floatgs.sim.scenes.base import SceneWorld


def scene_airframe(spec: SceneSpec | None, params: AirframeParams) -> AirframeParams:
    """The airframe flying `spec`: with what the scene's kind puts on board (the watering can)."""
    if spec is None:
        return params
    payload = scene_kind(spec.kind).payload
    return params if payload is None else payload(spec.params, params)


def build_scene(sim: Any, spec: SceneSpec, **options: Any) -> SceneWorld:
    """The world of `spec`'s kind built into `sim` (options: the world class's keyword arguments)."""
    return resolve(scene_kind(spec.kind).world)(sim, spec, **options)


__all__ = ["SceneWorld", "build_scene", "scene_airframe"]
