"""Scene files: loading, validation naming file and key, the gap wall's geometry, waypoint missions."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from floatgs.config import ConfigError
from floatgs.control.waypoints import WaypointPath
from floatgs.scene import SCENES_DIR, Box, Cylinder, list_scenes, load_scene


def test_list_and_load_all_scenes():
    assert list_scenes() == ["curtain", "gap", "obstacles", "watering"]
    for name in list_scenes():
        spec = load_scene(name)
        assert spec.name == name and spec.kind == ("static" if name == "obstacles" else name)
        assert spec.source.endswith(f"{name}.toml")
        assert spec.waypoints and spec.geometry
        assert all(isinstance(g, Box | Cylinder) for g in spec.geometry)
        lo, hi = np.array(spec.workspace_min_m), np.array(spec.workspace_max_m)
        assert np.all(lo < hi)


def test_unknown_scene_lists_known_ones():
    with pytest.raises(ValueError) as exc:
        load_scene("moon")
    msg = str(exc.value)
    assert "moon" in msg and "curtain" in msg and "gap" in msg and "watering" in msg


def _write_modified(tmp_path: Path, name: str, old: str, new: str) -> Path:
    text = (SCENES_DIR / f"{name}.toml").read_text()
    assert old in text
    path = tmp_path / f"bad_{name}.toml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize("name, old, new, key", [
    ("gap", "slot_width_m = 0.25\n", "", "gap.slot_width_m"),                        # missing key
    ("gap", "slot_angle_deg = 20.0", 'slot_angle_deg = "steep"', "gap.slot_angle_deg"),  # wrong type
    ("gap", "slot_angle_deg = 20.0", "slot_angle_deg = nan", "gap.slot_angle_deg"),   # NaN
    ("curtain", "nodes_y = 20", "nodes_y = 20.5", "curtain.nodes_y"),
    ("curtain", "nodes_z = 20", "nodes_z = 10", "curtain.nodes_y"),  # too coarse a cloth
    ("watering", "water_kg = 0.12", "water_kg = inf", "watering.water_kg"),
    ("watering", "min_in_pot_fraction = 0.8\n", "", "criteria.min_in_pot_fraction"),
    ("gap", 'kind = "gap"', 'kind = "maze"', "scene.kind"),
    ("gap", "hold_s = 0.5\n", "hold_s = -1.0\n", "waypoint[0].hold_s"),
    ("gap", "move_s = 2.5", "move_s = nan", "waypoint[1].move_s"),
    ("gap", 'color_rgb = [0.62, 0.55, 0.48]', 'color_rgb = [0.62, 0.55]', "gap.color_rgb"),
])
def test_malformed_scene_names_file_and_key(tmp_path, name, old, new, key):
    path = _write_modified(tmp_path, name, old, new)
    with pytest.raises(ConfigError) as exc:
        load_scene(str(path))
    assert exc.value.source == str(path)
    assert exc.value.key == key
    assert str(path) in str(exc.value) and key in str(exc.value)


def test_missing_table_and_unknown_table(tmp_path):
    path = _write_modified(tmp_path, "gap", "[criteria]", "[criterion]")
    with pytest.raises(ConfigError) as exc:
        load_scene(str(path))
    assert exc.value.key == "criteria" and str(path) in str(exc.value)
    path = _write_modified(tmp_path, "watering", "[[cylinder]]", "[[cone]]")
    with pytest.raises(ConfigError) as exc:
        load_scene(str(path))
    assert exc.value.key == "cone"


def test_gap_wall_leaves_an_inclined_slot_of_the_given_width():
    spec = load_scene("gap")
    g = spec.params
    walls = {b.name: b for b in spec.geometry if b.name.startswith("wall_")}
    assert set(walls) == {"wall_left", "wall_right", "wall_top", "wall_bottom"}
    a = math.radians(g.slot_angle_deg)
    u = np.array([0.0, math.cos(a), math.sin(a)])  # across the slot
    c = np.array(g.slot_center_m)
    inner = [np.dot(np.array(walls[n].center_m) - c, u) for n in ("wall_left", "wall_right")]
    half = [0.5 * walls[n].size_m[1] for n in ("wall_left", "wall_right")]
    gap_width = (inner[1] - half[1]) - (inner[0] + half[0])
    assert gap_width == pytest.approx(g.slot_width_m, abs=1e-9)
    assert all(b.rpy_rad[0] == pytest.approx(a) for b in walls.values())
    # an upright hull is 268 mm across the slot, rolled to its angle 180 mm: only the tilted one fits
    upright = 0.180 * math.cos(a) + 0.290 * math.sin(a)
    assert upright > g.slot_width_m > 0.180


def test_waypoint_path_hits_waypoints_and_is_smooth():
    spec = load_scene("gap")
    path = WaypointPath(spec.waypoints)
    t = 0.0
    for w in spec.waypoints:
        t += w.move_s
        ref = path.sample(t + 1e-9)
        assert np.allclose(ref.position, w.position_m, atol=1e-6)
        assert np.allclose(ref.rpy, w.rpy_rad, atol=1e-6)
        t += w.hold_s
    assert path.duration_s == pytest.approx(t)
    ts = np.arange(0.0, path.duration_s, 0.002)
    P = np.array([path.sample(x).position for x in ts])
    V = np.array([path.sample(x).velocity for x in ts])
    assert np.max(np.abs(np.diff(P, axis=0))) < 0.002  # no jumps
    assert np.allclose(np.diff(P, axis=0) / 0.002, 0.5 * (V[1:] + V[:-1]), atol=2e-3)  # v is dp/dt
    assert path.sample(0.1).mode.value == "fa"
    assert WaypointPath(spec.waypoints, mode="ua").sample(5.0).mode.value == "ua"


def test_waypoint_events():
    spec = load_scene("curtain")
    path = WaypointPath(spec.waypoints)
    t_on, t_off = path.event_time("engage"), path.event_time("release")
    assert 0 < t_on < t_off < path.duration_s
    assert not path.active(t_on - 0.01, "engage", "release")
    assert path.active(0.5 * (t_on + t_off), "engage", "release")
    assert not path.active(t_off + 0.01, "engage", "release")


@pytest.mark.parametrize("name, old, new, key", [
    ("curtain", "nodes_y = 20", "nodes_y = 10000", "curtain.nodes_y"),  # a 10⁴ × 20 cloth hangs the loop
    ("curtain", "position_m = [0.345, 0.0, 1.0]", "position_m = [1e6, 0.0, 1.0]", "waypoint[1].position_m[0]"),
    ("curtain", "position_m = [0.345, 0.0, 1.0]", "position_m = [0.9, 0.0, 1.0]", "waypoint[1].position_m[0]"),
    ("curtain", "move_s = 3.0", "move_s = 0.0", "waypoint[1].move_s"),  # reached in no time: was an IndexError
    ("curtain", "move_s = 3.0", "move_s = 0.01", "waypoint[1].move_s"),  # 30 m/s
    ("curtain", "move_s = 3.0", "move_s = 1e9", "waypoint[1].move_s"),
    ("curtain", "cloth_rate_hz = 250.0", "cloth_rate_hz = 1e7", "curtain.cloth_rate_hz"),
    ("gap", "start_position_m = [-1.2, 0.0, 1.1]", "start_position_m = [-9.0, 0.0, 1.1]", "scene.start_position_m[0]"),
    ("gap", "workspace_max_m = [1.6, 1.0, 2.0]", "workspace_max_m = [1.6, 1.0, 2e6]", "scene.workspace_max_m[2]"),
    ("watering", "drops_per_s = 400.0", "drops_per_s = 1e9", "watering.drops_per_s"),
])
def test_scene_values_have_bounds_that_keep_the_simulation_finite(tmp_path, name, old, new, key):
    path = _write_modified(tmp_path, name, old, new)
    with pytest.raises(ConfigError) as exc:
        load_scene(path)
    assert exc.value.key == key, str(exc.value)


def test_a_scene_path_that_is_not_a_parameter_file_is_an_error_naming_it(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * 2_000_000)
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    for path, problem in (("/dev/zero", "not a regular file"), (tmp_path, "not a regular file"),
                          (big, "larger than"), (binary, "not UTF-8")):
        with pytest.raises(ConfigError, match=problem):
            load_scene(path)


def test_the_scene_command_reports_bad_values_without_a_traceback(tmp_path, capsys):
    from floatgs.cli import main

    path = _write_modified(tmp_path, "curtain", "move_s = 3.0", "move_s = 0.0")
    assert main(["scene", str(path)]) == 2
    err = capsys.readouterr().err
    assert "waypoint[1].move_s: must be positive" in err and "Traceback" not in err
