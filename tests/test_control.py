"""Control laws, trajectories, flatness, estimator and mode manager as pure pieces."""

import math

import numpy as np
import pytest

from floatgs.airframe.params import load_airframe
from floatgs.control.attitude import attitude_error, rate_command
from floatgs.control.estimator import StateEstimator
from floatgs.control.flatness import flat_attitude
from floatgs.control.modes import ModeManager
from floatgs.control.so3 import mat_T_mul, quat_exp, quat_mul, quat_normalize, quat_rotate, quat_to_mat, rpy_to_mat
from floatgs.control.trajectories import AttitudeSine, Figure8, SetpointFilter, bimodal_figure8
from floatgs.vehicle import FlightMode


def _samples(traj, dt=0.002):
    t = np.arange(0.0, traj.duration_s, dt)
    return t, [traj.sample(x) for x in t]


def test_figure8_derivatives_are_consistent():
    traj = bimodal_figure8()
    t, refs = _samples(traj)
    dt = t[1] - t[0]
    for lo, hi in (("position", "velocity"), ("velocity", "acceleration"), ("acceleration", "jerk")):
        x = np.array([getattr(r, lo) for r in refs])
        dx = np.array([getattr(r, hi) for r in refs])
        num = np.gradient(x, dt, axis=0)
        assert np.abs(num - dx)[3:-3].max() < 2e-3 * max(1.0, np.abs(dx).max())
    # snap is piecewise continuous (jumps at leg boundaries): check it away from them
    j = np.array([r.jerk for r in refs])
    s = np.array([r.snap for r in refs])
    num = np.gradient(j, dt, axis=0)
    starts = np.array(traj.schedule.starts)
    away = np.min(np.abs(t[:, None] - starts[None, :]), axis=1) > 0.02
    assert np.abs(num - s)[away][3:-3].max() < 5e-3 * np.abs(s).max()


def test_bimodal_figure8_respects_each_modes_limits_and_ends_at_rest():
    traj = bimodal_figure8()
    _, refs = _samples(traj, 0.01)
    v = np.array([np.linalg.norm(r.velocity) for r in refs])
    a = np.array([np.linalg.norm(r.acceleration) for r in refs])
    ua = np.array([r.mode is FlightMode.UNDERACTUATED for r in refs])
    assert v[~ua].max() <= 1.5 + 1e-6 and a[~ua].max() <= 0.7 + 1e-6
    assert v[ua].max() <= 3.0 + 1e-6 and a[ua].max() <= 3.0 + 1e-6
    assert v[ua].max() > 2.9 and a[ua].max() > 2.9  # UA really flies at its limits
    assert ua.any() and not ua[0] and not ua[-1]
    switches = np.flatnonzero(np.diff(ua.astype(int)))
    assert len(switches) == 2
    for k in switches:  # the switch happens where the reference acceleration is small
        assert a[k] < 0.1
    assert v[-1] < 1e-6 and np.allclose(refs[-1].position, (0, 0, 1), atol=1e-6)


def test_constant_figure8_scales_to_vmax_amax():
    traj = Figure8.constant(1.5, 0.7, laps=1)
    _, refs = _samples(traj, 0.01)
    assert max(np.linalg.norm(r.velocity) for r in refs) == pytest.approx(1.5, rel=2e-3)
    assert max(np.linalg.norm(r.acceleration) for r in refs) <= 0.7 + 1e-6


def test_attitude_sine_holds_peaks_then_runs_continuously():
    traj = AttitudeSine()
    t, refs = _samples(traj, 0.005)
    roll = np.degrees([r.rpy[0] for r in refs])
    pitch = np.degrees([r.rpy[1] for r in refs])
    assert roll.max() == pytest.approx(20.0, abs=1e-6) and pitch.min() == pytest.approx(-20.0, abs=1e-6)
    assert np.all(np.abs(roll) * np.abs(pitch) < 1e-9)  # one axis at a time
    at_peak = np.abs(np.abs(roll) - 20.0) < 1e-9
    # first half: plateaus of π/2 s at the peaks, four per cycle pair; second half: none
    edges = np.flatnonzero(np.diff(np.concatenate([[0], at_peak.astype(int), [0]])))
    plateaus = (edges[1::2] - edges[::2]) * 0.005
    assert len(plateaus) == 4 and np.allclose(plateaus, math.pi / 2, atol=0.01)
    assert t[edges[-1]] < traj.duration_s / 2 + 2.0
    rate = np.array([r.rpy_rate[0] for r in refs])
    assert np.abs(rate).max() == pytest.approx(20 * math.pi / 180 * 1.5, rel=1e-3)


def test_attitude_law_sign_converges_from_large_errors():
    """ω_d = −K_R R_e drives the error to zero; the paper's printed +K_R would drive it to 180°."""
    R_r = rpy_to_mat(0.3, -0.2, 1.0)
    for start in ((2.8, 0.0, 0.0), (0.0, 1.5, -2.0), (1.0, 1.0, 1.0)):
        q = quat_exp(*start)
        q = quat_mul(q, (1.0, 0.0, 0.0, 0.0))
        for _ in range(5000):
            R = quat_to_mat(*q)
            wd, _, _ = rate_command(R, R_r, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (8.0, 8.0, 8.0))
            q = quat_mul(q, quat_exp(wd[0] * 0.002, wd[1] * 0.002, wd[2] * 0.002))
        e = attitude_error(quat_to_mat(*q), R_r)
        assert np.linalg.norm(e) < 1e-6


def test_flatness_thrust_direction_and_rates_match_numeric_derivative():
    traj = Figure8.constant(3.0, 3.0, laps=1)
    m, dt, t = 1.0, 1e-4, 6.0

    def flat(tt):
        r = traj.sample(tt)
        f = (m * r.acceleration[0], m * r.acceleration[1], m * (r.acceleration[2] + 9.81))
        return flat_attitude(f, tuple(m * x for x in r.jerk), tuple(m * x for x in r.snap), 0.3)

    R0, w0, a0 = flat(t)
    R1, w1, _ = flat(t + dt)
    f = traj.sample(t).acceleration
    z = np.array([f[0], f[1], f[2] + 9.81])
    assert np.allclose([R0[2], R0[5], R0[8]], z / np.linalg.norm(z))
    assert math.atan2(R0[3], R0[0]) == pytest.approx(0.3, abs=0.05)
    dR = np.array(mat_T_mul(R0, R1)).reshape(3, 3)
    w_num = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]]) / (2 * dt)
    assert np.allclose(w0, w_num, atol=2e-3)
    assert np.allclose(a0[:2], (np.array(w1[:2]) - np.array(w0[:2])) / dt, atol=5e-3)


def test_estimator_latency_window_matches_brute_force():
    params = load_airframe()
    est = StateEstimator(params, 0.002)
    est.reset((0.0, 0.0, 1.0), (1.0, 0.0, 0.0, 0.0))
    rng = np.random.default_rng(0)
    inputs = []
    k, dt = est.latency_ticks, est.dt
    assert k == 4
    for i in range(600):
        gyro = tuple(rng.normal(0, 0.3, 3))
        p, v, q = est.update(gyro, ((0.0, 0.0, 1.0), (1.0, 0.0, 0.0, 0.0)) if i % 2 == 0 else None)
        # brute force: carry the delayed state through the inputs of the last k ticks
        pp, vv, qq = list(est.p), list(est.v), est.q
        for acc, g in inputs[-k:] if len(inputs) >= k else []:
            for j in range(3):
                a = acc[j] + est.b[j]
                pp[j] += vv[j] * dt + 0.5 * a * dt * dt
                vv[j] += a * dt
            qq = quat_mul(qq, quat_exp(g[0] * dt, g[1] * dt, g[2] * dt))
        if len(inputs) >= k:
            assert np.allclose(p, pp, atol=1e-12) and np.allclose(v, vv, atol=1e-10)
            assert np.allclose(q, qq, atol=1e-9) or np.allclose(q, -np.array(qq), atol=1e-9)
        acc = tuple(rng.normal(0, 1.0, 3))
        est.record_input(acc)
        inputs.append((acc, gyro))


def test_estimator_tracks_a_constant_acceleration_bias():
    params = load_airframe()
    est = StateEstimator(params, 0.002)
    est.reset((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))
    # the body really accelerates at +0.5 m/s² in x while the commanded input says 0
    for i in range(5000):
        t = i * 0.002
        truth_delayed = 0.25 * max(t - 0.008, 0.0) ** 2
        meas = ((truth_delayed, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)) if i % 2 == 0 else None
        p, v, q = est.update((0.0, 0.0, 0.0), meas)
        est.record_input((0.0, 0.0, 0.0))
    t = 5000 * 0.002
    assert est.b[0] == pytest.approx(0.5, abs=0.01)
    assert v[0] == pytest.approx(0.5 * t, rel=1e-2)
    assert p[0] == pytest.approx(0.25 * t * t, rel=1e-3)


def test_mode_manager_blends_monotonically_over_blend_time():
    mm = ModeManager(FlightMode.FULLY_ACTUATED, blend_s=1.0)
    mm.request(FlightMode.UNDERACTUATED)
    w = [mm.step(0.01) for _ in range(150)]
    assert w[0] > 0 and w[-1] == 1.0 and all(b >= a for a, b in zip(w, w[1:], strict=False))
    assert w[98] < 1.0 and w[100] == 1.0
    assert max(np.diff(w)) < 0.016  # smoothstep: ≤ 1.5 × the linear rate


def test_mode_manager_weight_rates_are_the_derivatives_of_the_weight():
    dt = 0.001
    for target in (FlightMode.UNDERACTUATED, FlightMode.FULLY_ACTUATED):
        mm = ModeManager(FlightMode.UNDERACTUATED if target is FlightMode.FULLY_ACTUATED else FlightMode.FULLY_ACTUATED,
                         blend_s=0.8)
        mm.request(target)
        w, rates = [], []
        for _ in range(900):
            w.append(mm.step(dt))
            rates.append(mm.weight_rates())
        ds, dds = np.array(rates).T
        inside = slice(5, 790)  # the blend lasts 800 steps; away from its ends
        assert np.allclose(ds[inside], np.gradient(w, dt)[inside], atol=2e-3)
        assert np.allclose(dds[inside], np.gradient(ds, dt)[inside], atol=0.02)
        assert abs(ds).max() == pytest.approx(1.5 / 0.8, rel=1e-3)  # smoothstep peaks at 1.5 × the linear rate
        assert ds[-1] == dds[-1] == 0.0  # after the switch


def test_quat_rotate_is_the_matrix_product():
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = quat_normalize(tuple(rng.standard_normal(4)))
        v = tuple(rng.standard_normal(3))
        assert np.allclose(quat_rotate(q, v), np.array(quat_to_mat(*q)).reshape(3, 3) @ v, atol=1e-12)


def test_setpoint_filter_is_smooth_and_reaches_target():
    f = SetpointFilter((0.0, 0.0, 1.0), vmax_m_s=1.0, amax_m_s2=1.5)
    f.set_target((2.0, -1.0, 1.5), (0.2, 0.0, 3.0))
    refs = [f.step(0.002) for _ in range(5000)]
    v = np.array([r.velocity for r in refs])
    assert np.abs(v).max() <= 1.0 + 1e-9
    assert np.allclose(refs[-1].position, (2.0, -1.0, 1.5), atol=1e-3)
    assert refs[-1].rpy[0] == pytest.approx(0.2) and refs[-1].rpy[2] == pytest.approx(3.0)


def test_attitude_error_is_the_vee_of_the_skew_part():
    rng = np.random.default_rng(5)
    for _ in range(50):
        R = np.array(rpy_to_mat(*rng.uniform(-3, 3, 3))).reshape(3, 3)
        Rr = np.array(rpy_to_mat(*rng.uniform(-3, 3, 3))).reshape(3, 3)
        M = Rr.T @ R - R.T @ Rr
        e = attitude_error(tuple(R.ravel()), tuple(Rr.ravel()))
        assert np.allclose(e, 0.5 * np.array([M[2, 1], M[0, 2], M[1, 0]]), atol=1e-12)
