"""Fly a scene of your own: a copy of the gap scene with the slot inclined 15° instead of 20°,
written to a TOML file and flown by path (the same as `floatgs scene my_gap.toml`).

    python examples/custom_scene.py [OUT_DIR]
"""

import sys
import tempfile
from pathlib import Path

from floatgs.experiments.scene_gap import GapConfig, run_gap
from floatgs.resources import data_dir


def main(out_dir: str | None = None) -> dict:
    text = (data_dir("scenes") / "gap.toml").read_text()
    assert "slot_angle_deg = 20.0" in text, "the packaged gap scene changed"
    mine = text.replace("slot_angle_deg = 20.0", "slot_angle_deg = 15.0")
    mine = mine.replace("[20.0, 0.0, 0.0]", "[15.0, 0.0, 0.0]")  # the mission rolls to the new angle
    path = Path(out_dir or tempfile.mkdtemp()) / "my_gap.toml"
    path.write_text(mine)
    result = run_gap(GapConfig(scene=str(path)))
    print(f"{path.name}: slot {result['slot_angle_deg']:.0f}°, rolled {result['roll_at_wall_deg']:.1f}° at the wall, "
          f"traversed {result['traversed']}, penetrations {result['penetrations']}")
    return result


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
