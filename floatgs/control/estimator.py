"""State estimator of the flight controller: fuses delayed motion-capture poses with the gyro and the
commanded acceleration, and predicts across the mocap latency.

Position, per axis: a steady-state Kalman filter on (p, v, b) — b an acceleration bias that absorbs an
unknown mass or surface gain — runs on the delayed timeline (t − d) where the mocap samples belong,
then is propagated to now with the inputs of the last d seconds. Attitude: the delayed quaternion is
propagated with the gyro and pulled towards each mocap sample (complementary filter), then carried to
now with the last d seconds of gyro.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import scipy.linalg

from floatgs.airframe.params import AirframeParams
from floatgs.control.so3 import Quat, Vec3, quat_exp, quat_log, quat_mul, quat_normalize


def kalman_gains(period_s: float, accel_noise: float, bias_noise: float, pos_noise: float) -> Vec3:
    """Steady-state gain of x = (p, v, b), x⁺ = F x + G a, measured p every `period_s`."""
    T = period_s
    F = np.array([[1.0, T, 0.5 * T * T], [0.0, 1.0, T], [0.0, 0.0, 1.0]])
    G = np.array([[0.5 * T * T], [T], [0.0]])
    Q = accel_noise**2 * (G @ G.T) + np.diag([0.0, 0.0, bias_noise**2 * T])
    H = np.array([[1.0, 0.0, 0.0]])
    Rm = np.array([[max(pos_noise, 1e-5) ** 2]])
    P = scipy.linalg.solve_discrete_are(F.T, H.T, Q, Rm)
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + Rm)
    return float(K[0, 0]), float(K[1, 0]), float(K[2, 0])


class StateEstimator:
    ATTITUDE_GAIN = 0.1  # fraction of the mocap attitude residual applied per sample
    BIAS_NOISE = 0.5  # m/s²/√s, random walk of the acceleration bias

    def __init__(self, params: AirframeParams, control_dt_s: float) -> None:
        s = params.sensors
        self.dt = control_dt_s
        self.latency_ticks = int(round(s.mocap_latency_s / control_dt_s))
        self.mocap_every = max(1, int(round(1.0 / (s.mocap_rate_hz * control_dt_s))))
        self.gains = kalman_gains(self.mocap_every * control_dt_s, params.control.estimator_accel_noise_m_s2,
                                  self.BIAS_NOISE, s.mocap_position_noise_m)
        self.reset((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))

    def reset(self, position: Vec3, quat: Quat) -> None:
        self.p = list(position)
        self.v = [0.0, 0.0, 0.0]
        self.b = [0.0, 0.0, 0.0]
        self.q: Quat = tuple(quat)
        # (a_x, a_y, a_z, w_x, w_y, w_z) for the last latency_ticks + 1 ticks
        self.history: deque[tuple[float, ...]] = deque(
            [(0.0,) * 6] * (self.latency_ticks + 1), maxlen=self.latency_ticks + 1)

    def update(self, gyro: Vec3, mocap: tuple[Vec3, Quat] | None) -> tuple[Vec3, Vec3, Quat]:
        """Advance the delayed filter one tick, correct with `mocap` (the pose at t − d) if given,
        and return position, velocity and attitude predicted to now."""
        dt = self.dt
        p, v, b = self.p, self.v, self.b
        u = self.history[0]  # input of tick n − k − 1
        for i in range(3):
            a = u[i] + b[i]
            p[i] += v[i] * dt + 0.5 * a * dt * dt
            v[i] += a * dt
        q = quat_mul(self.q, quat_exp(u[3] * dt, u[4] * dt, u[5] * dt))
        if mocap is not None:
            pm, qm = mocap
            kp, kv, kb = self.gains
            for i in range(3):
                r = pm[i] - p[i]
                p[i] += kp * r
                v[i] += kv * r
                b[i] += kb * r
            e = quat_log(quat_mul((q[0], -q[1], -q[2], -q[3]), qm))
            k = self.ATTITUDE_GAIN
            q = quat_mul(q, quat_exp(e[0] * k, e[1] * k, e[2] * k))
        self.q = q = quat_normalize(q)
        # carry to now through the last k ticks
        pp, vv = list(p), list(v)
        hist = self.history
        for j in range(1, len(hist)):
            h = hist[j]
            for i in range(3):
                a = h[i] + b[i]
                pp[i] += vv[i] * dt + 0.5 * a * dt * dt
                vv[i] += a * dt
            q = quat_mul(q, quat_exp(h[3] * dt, h[4] * dt, h[5] * dt))
        self._gyro = gyro
        return (pp[0], pp[1], pp[2]), (vv[0], vv[1], vv[2]), q

    def record_input(self, accel_world: Vec3) -> None:
        """Store this tick's commanded acceleration (world) and gyro, used by the next updates."""
        g = self._gyro
        self.history.append((accel_world[0], accel_world[1], accel_world[2], g[0], g[1], g[2]))
