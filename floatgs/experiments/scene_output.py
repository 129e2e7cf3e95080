"""What a scene run writes besides its metrics: the PNG summary its kind declares (`plot`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from floatgs.scene import SceneSpec
from floatgs.scene_kinds import scene_kind
from floatgs.scene_parts import resolve


def scene_plot(spec: SceneSpec, out_dir: str, file_name: str, *data: Any) -> str:
    """Draw the run of `spec` with its kind's plot (`plot(spec, *data, path)`) into out_dir/file_name."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return str(resolve(scene_kind(spec.kind).plot)(spec, *data, out / file_name))
