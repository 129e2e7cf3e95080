"""The paper's experiments against the issue's thresholds (sensor noise and actuator dynamics on)."""

import math

import numpy as np
import pytest

from floatgs.control.trajectories import bimodal_figure8
from floatgs.experiments.attitude import AttitudeConfig, run_attitude
from floatgs.experiments.figure8 import Figure8Config, run_figure8
from floatgs.experiments.hover import TiltedHoverConfig, run_tilted_hover
from floatgs.experiments.tracking import fly
from floatgs.sim.simulation import SimConfig, Simulation


@pytest.mark.parametrize("mismatch", [False, True])
def test_figure8_beats_the_paper_five_times(mismatch):
    r = run_figure8(Figure8Config(mismatch=mismatch))
    assert r["rmse_m"] <= 0.02  # paper (hardware): 0.102 m
    assert r["max_tilt_fa_deg"] <= 0.5  # paper: < 2°
    assert r["rmse_fa_m"] <= 0.02 and r["rmse_ua_m"] <= 0.02
    assert r["max_speed_ref_m_s"] == pytest.approx(3.0, abs=0.01)
    # power: FA and UA laps each drain the pack; the blends between count in neither
    assert 150.0 < r["mean_power_fa_w"] < 600.0 and 150.0 < r["mean_power_ua_w"] < 600.0
    assert 0.0 < r["energy_fa_wh"] + r["energy_ua_wh"] < r["energy_wh"]
    assert r["energy_wh"] == pytest.approx(r["mean_power_w"] * r["sim_s"] / 3600.0, rel=0.01)


@pytest.mark.parametrize("mismatch", [False, True])
def test_attitude_sine_beats_the_paper(mismatch):
    r = run_attitude(AttitudeConfig(mismatch=mismatch))
    assert r["att_rmse_deg"] <= 0.5  # paper: 1.8°
    assert r["pos_rmse_m"] <= 0.02
    assert r["max_tilt_deg"] == pytest.approx(20.0, abs=0.5)


@pytest.mark.parametrize("roll,pitch,yaw", [(20, 0, 0), (0, 20, 0), (-20, 0, 30)])
@pytest.mark.parametrize("mismatch", [False, True])
def test_tilted_hover_holds_position(roll, pitch, yaw, mismatch):
    r = run_tilted_hover(TiltedHoverConfig(roll_deg=roll, pitch_deg=pitch, yaw_deg=yaw, mismatch=mismatch,
                                           seconds=10.0, settle_s=6.0))
    assert r["pos_error_max_m"] < 0.01
    assert r["att_error_max_deg"] < 0.5
    assert r["saturated_fraction"] == 0.0


@pytest.mark.parametrize("mismatch", [False, True])
def test_tilted_hover_15_degrees_along_the_diagonal(mismatch):
    # a 15° tilt about the axis between body x and y puts the lateral force on one surface pair
    tilt = math.radians(15.0)
    # ZYX roll/pitch (tan θ = sin φ) whose hover force lies on the body diagonal, where one pair carries it
    roll = math.atan(math.tan(tilt) / math.sqrt(2))
    pitch = math.asin(math.sin(tilt) / math.sqrt(2))
    r = run_tilted_hover(TiltedHoverConfig(roll_deg=math.degrees(roll), pitch_deg=math.degrees(pitch),
                                           seconds=10.0, settle_s=6.0, mismatch=mismatch))
    assert r["tilt_final_deg"] == pytest.approx(15.0, abs=0.2)
    assert r["pos_error_max_m"] < 0.01
    assert r["saturated_fraction"] < 0.01  # near the servo limit with Kcs −10 %: a rare noisy tick


def test_infeasible_diagonal_tilt_saturates_gracefully():
    """20° along a diagonal needs θ1 ≈ 26°: attitude held, height held, position drifts, reported."""
    roll = math.degrees(math.atan(math.tan(math.radians(20.0)) / math.sqrt(2)))
    pitch = math.degrees(math.asin(math.sin(math.radians(20.0)) / math.sqrt(2)))
    r = run_tilted_hover(TiltedHoverConfig(roll_deg=roll, pitch_deg=pitch, seconds=8.0, settle_s=3.0))
    assert r["finite"]
    assert r["tilt_final_deg"] == pytest.approx(20.0, abs=0.5)  # no flip: attitude kept
    assert r["att_error_max_deg"] < 1.0
    assert r["height_error_max_m"] < 0.05
    assert r["saturated_fraction"] > 0.9  # the state reports it
    assert 0.0 < r["drift_speed_m_s"] < 3.0  # drifts, slowly at first


def test_mode_switch_is_seamless():
    """No step in the actuator commands beyond normal loop-to-loop change, no position transient."""
    traj = bimodal_figure8()
    with Simulation(config=SimConfig(ground=False, mismatch=True), start_position=traj.sample(0).position) as sim:
        log = fly(sim, traj)
    du = np.abs(np.diff(log.u_cmd, axis=0))
    w = log.ua_weight
    blending = ((w > 0) & (w < 1))[1:] | ((w > 0) & (w < 1))[:-1]
    assert blending.sum() > 900  # two switches of ≈ 1 s at 500 Hz
    steady = ~blending
    steady[:500] = False  # the first second settles the integrators
    assert np.all(du[blending].max(axis=0) <= 1.2 * du[steady].max(axis=0))
    err = np.linalg.norm(log.pos_error, axis=1)
    fa_max = err[1:][steady & (w[1:] <= 0)].max()
    ua_max = err[1:][steady & (w[1:] >= 1)].max()
    assert err[1:][blending].max() <= max(fa_max, ua_max)


def test_hover_is_an_equilibrium_of_the_simulated_plant():
    """With perfect sensors the hover trim holds the drone still: wrench map, mass, gravity and the
    PyBullet body agree (forces in the right frame, no hidden damping)."""
    from floatgs.airframe.params import load_airframe
    from floatgs.control.trajectories import Hold

    params = load_airframe(overrides={"sensors": {"enabled": False}})
    with Simulation(params, SimConfig(ground=False), start_position=(0.3, -0.2, 1.5)) as sim:
        trim = sim.controller.hover_trim()
        log = fly(sim, Hold((0.3, -0.2, 1.5)), duration_s=3.0)
    assert np.abs(log.pos_error).max() < 1e-5
    assert np.allclose(log.u_cmd[-1], trim, atol=1e-6)
    assert log.tilt_deg.max() < 1e-4
