"""The scene-kind registry and the `static` kind: an obstacle course is one TOML file and no code."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from floatgs.cli import main
from floatgs.config import ConfigError
from floatgs.scene import SCENES_DIR, Box, Cylinder, list_scenes, load_scene
from floatgs.scene_kinds import KINDS, scene_kind
from floatgs.scene_parts import resolve
from floatgs.sweep.targets import TARGETS, resolve_target

COURSE = """
[scene]
name = "slalom"
kind = "static"
title = "Two posts"
start_position_m = [-1.0, 0.0, 1.0]
workspace_min_m = [-1.5, -1.0, 0.0]
workspace_max_m = [1.5, 1.0, 2.0]

[criteria]
final_tolerance_m = 0.05

[[cylinder]]
name = "post_a"
center_m = [-0.3, 0.1, 0.75]
radius_m = 0.06
height_m = 1.5
color_rgb = [0.8, 0.2, 0.2]

[[box]]
name = "post_b"
center_m = [0.4, -0.1, 0.75]
size_m = [0.12, 0.12, 1.5]
rpy_deg = [0.0, 0.0, 45.0]
color_rgb = [0.2, 0.2, 0.8]

[[waypoint]]
position_m = [-1.0, 0.0, 1.0]
rpy_deg = [0.0, 0.0, 0.0]
move_s = 0.0
hold_s = 0.3

[[waypoint]]
position_m = [-0.3, -0.4, 1.0]
rpy_deg = [0.0, 0.0, 0.0]
move_s = 2.0
hold_s = 0.2
mode = "ua"

[[waypoint]]
position_m = [0.4, 0.4, 1.0]
rpy_deg = [0.0, 0.0, 0.0]
move_s = 2.0
hold_s = 0.2

[[waypoint]]
position_m = [1.0, 0.0, 1.0]
rpy_deg = [10.0, 0.0, 0.0]
move_s = 1.5
hold_s = 0.5
"""


def test_every_kind_declares_what_the_program_needs():
    assert set(KINDS) == {"gap", "curtain", "watering", "static"}
    for kind in KINDS.values():
        for path in (kind.world, kind.runner, kind.config, kind.plot, *([kind.compare] if kind.compare else [])):
            assert callable(resolve(path)), path
        assert TARGETS[f"scene.{kind.name}"] == kind.runner  # sweeps fly every kind by name
        resolve_target(f"scene.{kind.name}")
    assert {k.name for k in KINDS.values() if k.bench} == {"gap", "curtain", "watering"}
    with pytest.raises(ValueError, match="known kinds: gap, curtain, watering, static"):
        scene_kind("maze")


def test_the_obstacle_course_is_a_static_scene_of_boxes_and_a_pillar():
    from floatgs.ui.app import available_scenes

    assert "obstacles" in available_scenes()  # the UI's scene list
    spec = load_scene("obstacles")
    assert spec.kind == "static" and spec.params is None and "obstacles" in list_scenes()
    kinds = {g.name: type(g) for g in spec.geometry}
    assert kinds["pillar"] is Cylinder and sum(k is Box for k in kinds.values()) >= 3
    assert {w.mode for w in spec.waypoints} == {"fa", "ua"}  # both kinds of leg


def test_obstacles_flies_and_passes_from_the_command(capsys, tmp_path):
    assert main(["scene", "obstacles", "--json", "--out", str(tmp_path)]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["passed"] is True and result["reached"] is True
    assert result["penetrations"] == 0 and result["touched"] == ""
    assert 0.05 < result["min_clearance_m"] < 0.3  # it does thread the obstacles, not fly around them
    assert result["final_error_m"] < 0.05
    assert (tmp_path / "obstacles.png").stat().st_size > 10_000


def test_a_course_through_an_obstacle_fails(tmp_path):
    from floatgs.experiments.scene_static import StaticConfig, run_static

    text = (SCENES_DIR / "obstacles.toml").read_text()
    path = tmp_path / "blocked.toml"
    path.write_text(text.replace("center_m = [0.5, -0.1, 0.9]", "center_m = [0.5, 0.45, 0.9]"))  # pillar on the path
    result = run_static(StaticConfig(scene=str(path)))
    assert result["penetrations"] > 0 and "pillar" in result["touched"] and result["passed"] is False


def test_a_new_scene_is_one_toml_file_flown_by_path(tmp_path, capsys):
    path = tmp_path / "slalom.toml"
    path.write_text(COURSE)
    assert main(["scene", str(path), "--json"]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["scene"] == "slalom" and result["passed"] is True
    assert main(["scene", str(path), "--vehicle", "quad"]) == 2
    assert "--vehicle: a static scene flies float only" in capsys.readouterr().err


def _broken(tmp_path: Path, old: str, new: str) -> Path:
    assert old in COURSE
    path = tmp_path / "broken.toml"
    path.write_text(COURSE.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old, new, key", [
    ("final_tolerance_m = 0.05", "final_tolerance_m = -1.0", "criteria.final_tolerance_m"),
    ("final_tolerance_m = 0.05\n", "", "criteria.final_tolerance_m"),
    ("height_m = 1.5", 'height_m = "tall"', "cylinder[0].height_m"),
    ("size_m = [0.12, 0.12, 1.5]", "size_m = [0.12, 0.0, 1.5]", "box[0].size_m[1]"),
    ('name = "post_b"', 'name = "post_a"', "cylinder[0].name"),  # two parts of one name (boxes are read first)
    ('mode = "ua"', 'mode = "sideways"', "waypoint[1].mode"),
    ("[criteria]", "[static]\nwidth_m = 1.0\n\n[criteria]", "static"),  # the static kind has no table of its own
    ('rpy_deg = [0.0, 0.0, 45.0]', 'rpy_deg = [0.0, 0.0, 45.0]\nmass_kg = 2.0', "box[0].mass_kg"),
])
def test_a_broken_static_file_is_refused_naming_the_key(tmp_path, capsys, old, new, key):
    path = _broken(tmp_path, old, new)
    with pytest.raises(ConfigError) as exc:
        load_scene(path)
    assert exc.value.key == key and str(path) in str(exc.value), str(exc.value)
    assert main(["scene", str(path)]) == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err


def test_a_static_scene_is_refused_by_another_kinds_runner():
    from floatgs.experiments.scene_static import StaticConfig, run_static

    with pytest.raises(ValueError, match="'gap' is a gap scene"):
        run_static(StaticConfig(scene="gap"))
    with pytest.raises(ValueError, match="mode"):
        StaticConfig(mode="sideways")


def test_the_curtain_is_drawn_in_its_cloth_colour(tmp_path):
    import viser

    from floatgs.sim.vehicle import SimulatedVehicle
    from floatgs.ui.browser import free_port
    from floatgs.ui.scene_view import SceneView

    path = tmp_path / "green_curtain.toml"
    path.write_text((SCENES_DIR / "curtain.toml").read_text().replace(
        "cloth_color_rgb = [0.75, 0.25, 0.3]", "cloth_color_rgb = [0.1, 0.8, 0.2]"))
    vehicle = SimulatedVehicle(scene=load_scene(path))
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        view = SceneView(server.scene)
        view.update_snapshot(vehicle.scene_snapshot())
        assert tuple(view.cloth.color) == (25, 204, 51)
    finally:
        server.stop()
        vehicle.close()


def test_the_course_is_drawn_in_the_3d_view():
    import viser

    from floatgs.ui.browser import free_port
    from floatgs.ui.scene_view import SceneView

    spec = load_scene("obstacles")
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        view = SceneView(server.scene)
        view.set_scene(spec)
        names = [h.name for h in view.static]
        for g in spec.geometry:
            assert any(n.endswith(f"_{g.name}") for n in names), g.name
        beam = next(h for h in view.static if h.name.endswith("_window_beam"))
        assert beam.wxyz[1] == pytest.approx(np.sin(np.radians(7.5)), abs=1e-6)  # rolled 15° as the file says
    finally:
        server.stop()
