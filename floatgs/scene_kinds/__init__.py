"""The registry of scene kinds: each module here declares one `SceneKind` (its parameters and
criteria, the world builder, the mission runner, its plot, how it is benched) as `KIND`.

The scene loader (`floatgs.scene`), the simulation (`floatgs.sim.scenes.build_scene`), the `scene`
command, sweeps (`scene.<kind>`) and `floatgs bench` read `KINDS`; a new kind is a module here and
its entry below. A new scene of an existing kind (an obstacle course of the `static` kind) is only
a TOML file in `scenes/` or anywhere, by path.
"""

from __future__ import annotations

from floatgs.scene_kinds import curtain, gap, static, watering
from floatgs.scene_parts import SceneKind

KINDS: dict[str, SceneKind] = {k.name: k for k in (gap.KIND, curtain.KIND, watering.KIND, static.KIND)}


def scene_kind(name: str) -> SceneKind:
    """The kind `name`; a ValueError listing the known kinds otherwise."""
    if name not in KINDS:
        raise ValueError(f"unknown scene kind {name!r}; known kinds: {', '.join(KINDS)}")
    return KINDS[name]


__all__ = ["KINDS", "SceneKind", "scene_kind"]
