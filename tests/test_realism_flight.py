"""The realism profile in flight: switched off it is today's plant bit for bit; on, it is seeded and
the controller survives it (short flights; the calibrated figures are in test_paper_controller)."""

import dataclasses

import numpy as np
import pytest

from floatgs.airframe.realism import load_realism
from floatgs.control.trajectories import bimodal_figure8
from floatgs.experiments.tracking import fly
from floatgs.sim.simulation import SimConfig, Simulation

TRAJ = bimodal_figure8()
HW = load_realism("hardware")


def _fly(config: SimConfig, seconds: float = 1.5):
    with Simulation(config=config, start_position=TRAJ.sample(0.0).position) as sim:
        return fly(sim, TRAJ, duration_s=seconds)


def _same(a, b) -> bool:
    arrays = [f.name for f in dataclasses.fields(a) if isinstance(getattr(a, f.name), np.ndarray)]
    assert len(arrays) >= 12
    return all(np.array_equal(getattr(a, n), getattr(b, n), equal_nan=True) for n in arrays)


@pytest.mark.parametrize("profile", [load_realism("ideal"), HW.all_off()])
def test_switches_off_is_the_ideal_plant_bit_for_bit(profile):
    base = SimConfig(ground=False, seed=4, mismatch=True)
    assert _same(_fly(base), _fly(dataclasses.replace(base, realism=profile)))


def test_hardware_profile_is_seeded_and_reproducible():
    config = SimConfig(ground=False, seed=2, realism=HW)
    a, b = _fly(config), _fly(config)
    c = _fly(dataclasses.replace(config, seed=3))
    assert _same(a, b)
    assert not np.array_equal(a.p, c.p)
    assert not _same(a, _fly(SimConfig(ground=False, seed=2)))
