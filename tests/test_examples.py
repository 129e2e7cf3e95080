"""The scripts in examples/ run as a user runs them, each in its own process, and do what they say."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def run_example(name: str, *args: str, cwd: Path) -> str:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    done = subprocess.run([sys.executable, str(REPO / "examples" / name), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_fly_figure8_prints_a_small_tracking_error(tmp_path):
    out = run_example("fly_figure8.py", "6", cwd=tmp_path)
    assert "of the figure-8: position RMSE" in out
    rmse_mm = float(out.split("RMSE ")[1].split(" mm")[0])
    assert 0.0 < rmse_mm < 20.0


def test_custom_scene_flies_a_gap_of_its_own(tmp_path):
    out = run_example("custom_scene.py", str(tmp_path), cwd=tmp_path)
    assert (tmp_path / "my_gap.toml").is_file()
    assert "slot 15°" in out and "traversed True" in out and "penetrations 0" in out


def test_mavlink_example_arms_and_climbs_the_sitl(tmp_path):
    out = run_example("mavlink_sitl.py", cwd=tmp_path)
    assert "arm: True" in out
    start, end = (float(v.split(" m")[0]) for v in out.split("z = ")[1:3])
    assert end - start > 0.4
