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
        k = self.latency_ticks
        self.p = list(position)
        self.v = [0.0, 0.0, 0.0]
        self.b = [0.0, 0.0, 0.0]
        self.q: Quat = tuple(quat)
        # Inputs of the last k + 1 ticks, oldest first: (a_x, a_y, a_z, Δq) with Δq = exp(ω dt) the
        # gyro's rotation over the tick. [0] advances the delayed state; [1:] is the latency window.
        self.history: deque[tuple[float, float, float, Quat]] = deque(
            [(0.0, 0.0, 0.0, (1.0, 0.0, 0.0, 0.0))] * (k + 1), maxlen=k + 1)
        # Running sums over the window (j = 1..k, oldest first) for the prediction to now:
        #   p_now = p + k dt v + dt² Σ (k − j + ½) a_j + ½ (k dt)² b,   v_now = v + dt Σ a_j + k dt b
        #   q_now = q ⊗ Δq_1 ⊗ … ⊗ Δq_k
        self.s1 = [0.0, 0.0, 0.0]
        self.s2 = [0.0, 0.0, 0.0]
        self.window: Quat = (1.0, 0.0, 0.0, 0.0)
        self._ticks = 0
        self._gyro: Vec3 = (0.0, 0.0, 0.0)

    def update(self, gyro: Vec3, mocap: tuple[Vec3, Quat] | None) -> tuple[Vec3, Vec3, Quat]:
        """Advance the delayed filter one tick, correct with `mocap` (the pose at t − d) if given,
        and return position, velocity and attitude predicted to now."""
        dt = self.dt
        p, v, b = self.p, self.v, self.b
        ax, ay, az, dq = self.history[0]  # input of tick n − k − 1
        hdt = 0.5 * dt * dt
        a = ax + b[0]
        p[0] += v[0] * dt + a * hdt
        v[0] += a * dt
        a = ay + b[1]
        p[1] += v[1] * dt + a * hdt
        v[1] += a * dt
        a = az + b[2]
        p[2] += v[2] * dt + a * hdt
        v[2] += a * dt
        q = quat_mul(self.q, dq)
        if mocap is not None:
            pm, qm = mocap
            kp, kv, kb = self.gains
            for i in (0, 1, 2):
                r = pm[i] - p[i]
                p[i] += kp * r
                v[i] += kv * r
                b[i] += kb * r
            e = quat_log(quat_mul((q[0], -q[1], -q[2], -q[3]), qm))
            k = self.ATTITUDE_GAIN
            q = quat_mul(q, quat_exp(e[0] * k, e[1] * k, e[2] * k))
        self.q = q = quat_normalize(q)
        kdt = self.latency_ticks * dt
        dt2 = dt * dt
        hb = 0.5 * kdt * kdt
        s1, s2 = self.s1, self.s2
        self._gyro = gyro
        return ((p[0] + kdt * v[0] + dt2 * s2[0] + hb * b[0], p[1] + kdt * v[1] + dt2 * s2[1] + hb * b[1],
                 p[2] + kdt * v[2] + dt2 * s2[2] + hb * b[2]),
                (v[0] + dt * s1[0] + kdt * b[0], v[1] + dt * s1[1] + kdt * b[1], v[2] + dt * s1[2] + kdt * b[2]),
                quat_mul(q, self.window))

    def record_input(self, accel_world: Vec3) -> None:
        """Store this tick's commanded acceleration (world) and gyro, and slide the latency window."""
        g, dt = self._gyro, self.dt
        hx, hy, hz = 0.5 * g[0] * dt, 0.5 * g[1] * dt, 0.5 * g[2] * dt
        # exp of a rotation of a few milliradians: cos/sin to second order, then renormalised
        dq = quat_normalize((1.0 - 0.5 * (hx * hx + hy * hy + hz * hz), hx, hy, hz))
        hist = self.history
        k = self.latency_ticks
        if k > 0:
            old = hist[1]  # leaves the window
            s1, s2 = self.s1, self.s2
            self._ticks += 1
            if self._ticks % 1000 == 0:
                hist.append((accel_world[0], accel_world[1], accel_world[2], dq))
                self._recompute_window()
                return
            for i in (0, 1, 2):
                s2[i] += s1[i] - (k + 0.5) * old[i] + 0.5 * accel_world[i]
                s1[i] += accel_world[i] - old[i]
            w = quat_mul(quat_mul((old[3][0], -old[3][1], -old[3][2], -old[3][3]), self.window), dq)
            self.window = quat_normalize(w)
        hist.append((accel_world[0], accel_world[1], accel_world[2], dq))

    def _recompute_window(self) -> None:
        """Rebuild the running sums from the history (bounds their rounding drift)."""
        k = self.latency_ticks
        items = list(self.history)[1:]
        self.s1 = [sum(h[i] for h in items) for i in range(3)]
        self.s2 = [sum((k - j + 0.5) * h[i] for j, h in enumerate(items, start=1)) for i in range(3)]
        w: Quat = (1.0, 0.0, 0.0, 0.0)
        for h in items:
            w = quat_mul(w, h[3])
        self.window = quat_normalize(w)
