"""State estimator of the flight controller: fuses delayed motion-capture poses with the gyro and the
commanded acceleration, and predicts across the mocap latency.

Position, per axis: a steady-state Kalman filter on (p, v, b) — b an acceleration bias that absorbs an
unknown mass or surface gain — runs on the delayed timeline (t − d) where the mocap samples belong,
then is propagated to now with the inputs of the last d seconds. Attitude: the delayed quaternion is
propagated with the gyro and pulled towards each mocap sample (complementary filter), then carried to
now with the last d seconds of gyro.
"""

from __future__ import annotations

import functools
import math
from collections import deque

import numpy as np
import scipy.linalg

from floatgs.airframe.params import AirframeParams
from floatgs.control.so3 import Quat, Vec3, quat4, quat_mul, quat_normalize, quat_rotate


@functools.lru_cache(maxsize=64)
def kalman_gains(period_s: float, accel_noise: float, bias_noise: float, pos_noise: float) -> Vec3:
    """Steady-state gain of x = (p, v, b), x⁺ = F x + G a, measured p every `period_s` (a Riccati solve of
    ~30 ms: kept for the next simulation with the same sensors, as a sweep or a reset builds)."""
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
    """Attitude bookkeeping: the gyro's increments are chained into G_n = Δq_0 ⊗ … ⊗ Δq_{n−1}, and
    the estimate is C ⊗ G with one world-frame correction C. Then the delayed attitude (at t − d) is
    C ⊗ G_{n−k}, the attitude now is C ⊗ G_n, and a mocap residual r (world frame) updates only C:
    C ← exp(k_a r) ⊗ C — one product per tick instead of sliding a window product (the same filter as
    correcting the delayed attitude in the body frame and carrying it across the window).
    """

    BIAS_NOISE = 0.5  # m/s²/√s, random walk of the acceleration bias
    RELOCK_SAMPLES = 25  # after this many rejected samples in a row the next one is taken (a real jump)

    def __init__(self, params: AirframeParams, control_dt_s: float) -> None:
        s = params.sensors
        self.dt = control_dt_s
        self.latency_ticks = int(round(s.mocap_latency_s / control_dt_s))
        self.mocap_every = max(1, int(round(1.0 / (s.mocap_rate_hz * control_dt_s))))
        self.gains = kalman_gains(self.mocap_every * control_dt_s, params.control.estimator_accel_noise_m_s2,
                                  self.BIAS_NOISE, s.mocap_position_noise_m)
        # complementary filter: the fraction of a mocap attitude residual applied per sample, and the
        # gyro-bias integrator's gain (rad/s of bias per rad of residual per sample; 0: no bias estimate)
        self.attitude_gain = params.control.estimator_attitude_gain
        self.gyro_bias_gain = params.control.estimator_gyro_bias_gain
        # innovation gate: a sample this far from the prediction is an outlier (a marker swap), not news
        self.gate_m = params.control.estimator_gate_m
        self.gate_sin_half = math.sin(0.5 * math.radians(params.control.estimator_gate_deg))
        self.rejected = 0  # samples rejected in a row
        self.rejected_total = 0
        self.reset((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))

    def reset(self, position: Vec3, quat: Quat) -> None:
        k = self.latency_ticks
        self.p = list(position)
        self.v = [0.0, 0.0, 0.0]
        self.b = [0.0, 0.0, 0.0]
        self.correction: Quat = quat4(quat)  # C
        self.gyro_chain: Quat = (1.0, 0.0, 0.0, 0.0)  # G_n
        # Inputs of the last k + 1 ticks, oldest first: (a_x, a_y, a_z, G) with G the gyro chain
        # before that tick. [0] advances the delayed state; [1:] is the latency window.
        self.history: deque[tuple[float, float, float, Quat]] = deque(
            [(0.0, 0.0, 0.0, self.gyro_chain)] * (k + 1), maxlen=k + 1)
        # Running sums over the window (j = 1..k, oldest first) for the prediction to now:
        #   p_now = p + k dt v + dt² Σ (k − j + ½) a_j + ½ (k dt)² b,   v_now = v + dt Σ a_j + k dt b
        self.s1 = [0.0, 0.0, 0.0]
        self.s2 = [0.0, 0.0, 0.0]
        self._ticks = 0
        self._gyro: Vec3 = (0.0, 0.0, 0.0)
        self.gyro_bias = [0.0, 0.0, 0.0]
        self.rejected = 0

    @property
    def q(self) -> Quat:
        """The delayed attitude (at t − d): C ⊗ G_{n−k}."""
        return quat_normalize(quat_mul(self.correction, self._delayed_chain()))

    def _delayed_chain(self) -> Quat:
        """G_{n−k}: the gyro chain at the time the mocap samples belong to."""
        return self.history[1][3] if self.latency_ticks else self.gyro_chain

    def update(self, gyro: Vec3, mocap: tuple[Vec3, Quat] | None) -> tuple[Vec3, Vec3, Quat]:
        """Advance the delayed filter one tick, correct with `mocap` (the pose at t − d) if given,
        and return position, velocity and attitude predicted to now."""
        dt = self.dt
        p, v, b = self.p, self.v, self.b
        ax, ay, az, _ = self.history[0]  # input of tick n − k − 1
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
        accepted = self._accepted(mocap) if mocap is not None else None
        if accepted is not None:
            pm, (w, x, y, z), (rw, rx, ry, rz) = accepted
            kp, kv, kb = self.gains
            r = pm[0] - p[0]
            p[0] += kp * r
            v[0] += kv * r
            b[0] += kb * r
            r = pm[1] - p[1]
            p[1] += kp * r
            v[1] += kv * r
            b[1] += kb * r
            r = pm[2] - p[2]
            p[2] += kp * r
            v[2] += kv * r
            b[2] += kb * r
            c = self.correction
            k = self.attitude_gain if rw >= 0.0 else -self.attitude_gain  # the short way round
            self.correction = quat_normalize(quat_mul((1.0, k * rx, k * ry, k * rz), c))
            if self.gyro_bias_gain:
                # Mahony's integral term: a residual that persists is a gyro bias; in the body frame,
                # b ← b − k_b Rᵀ (2 r) (the estimate runs ahead of the mocap where the gyro reads high)
                kb2 = 2.0 * self.gyro_bias_gain * (1.0 if rw >= 0.0 else -1.0)
                bx, by, bz = quat_rotate((w, -x, -y, -z), (rx, ry, rz))  # Rᵀ r
                gb = self.gyro_bias
                gb[0] -= kb2 * bx
                gb[1] -= kb2 * by
                gb[2] -= kb2 * bz
        kdt = self.latency_ticks * dt
        dt2 = dt * dt
        hb = 0.5 * kdt * kdt
        s1, s2 = self.s1, self.s2
        if self.gyro_bias_gain:
            gb = self.gyro_bias
            gyro = (gyro[0] - gb[0], gyro[1] - gb[1], gyro[2] - gb[2])
        self._gyro = gyro
        return ((p[0] + kdt * v[0] + dt2 * s2[0] + hb * b[0], p[1] + kdt * v[1] + dt2 * s2[1] + hb * b[1],
                 p[2] + kdt * v[2] + dt2 * s2[2] + hb * b[2]),
                (v[0] + dt * s1[0] + kdt * b[0], v[1] + dt * s1[1] + kdt * b[1], v[2] + dt * s1[2] + kdt * b[2]),
                quat_mul(self.correction, self.gyro_chain))

    def _accepted(self, mocap: tuple[Vec3, Quat]) -> tuple[Vec3, Quat, Quat] | None:
        """The sample's position, the delayed attitude q = C ⊗ G_{n−k} and the sample's attitude
        residual in the world frame, r = qm ⊗ q⁻¹ (its vector part is sin(angle/2) along the axis, the
        half rotation vector to third order in the milliradian residuals of a mocap sample), if the
        sample passes the innovation gate (position residual ≤ gate_m, attitude residual ≤ gate_deg);
        None if it does not. After RELOCK_SAMPLES rejections in a row a sample passes anyway. The
        update goes on with the same q and r: they are computed once."""
        (mx, my, mz), qm = mocap
        p = self.p
        dx, dy, dz = mx - p[0], my - p[1], mz - p[2]
        q = w, x, y, z = quat_mul(self.correction, self._delayed_chain())
        r = quat_mul(qm, (w, -x, -y, -z))
        if ((dx * dx + dy * dy + dz * dz <= self.gate_m * self.gate_m
             and r[1] * r[1] + r[2] * r[2] + r[3] * r[3] <= self.gate_sin_half * self.gate_sin_half)
                or self.rejected >= self.RELOCK_SAMPLES):
            self.rejected = 0
            return mocap[0], q, r
        self.rejected += 1
        self.rejected_total += 1
        return None

    def record_input(self, accel_world: Vec3) -> None:
        """Store this tick's commanded acceleration (world) and gyro, and slide the latency window."""
        g, dt = self._gyro, self.dt
        hx, hy, hz = 0.5 * g[0] * dt, 0.5 * g[1] * dt, 0.5 * g[2] * dt
        hist = self.history
        ax, ay, az = accel_world
        hist.append((ax, ay, az, self.gyro_chain))
        # Δq = exp(ω dt): a rotation of a few milliradians, cos/sin to second order; the chain is
        # renormalised, which normalises Δq with it
        self.gyro_chain = quat_normalize(quat_mul(self.gyro_chain, (1.0 - 0.5 * (hx * hx + hy * hy + hz * hz),
                                                                    hx, hy, hz)))
        k = self.latency_ticks
        if k > 0:
            self._ticks += 1
            if self._ticks % 1000 == 0:
                self._recompute_sums()
                return
            old = hist[0]  # left the window (it advances the delayed state next tick)
            s1, s2 = self.s1, self.s2
            kh = k + 0.5
            s2[0] += s1[0] - kh * old[0] + 0.5 * ax
            s2[1] += s1[1] - kh * old[1] + 0.5 * ay
            s2[2] += s1[2] - kh * old[2] + 0.5 * az
            s1[0] += ax - old[0]
            s1[1] += ay - old[1]
            s1[2] += az - old[2]

    def _recompute_sums(self) -> None:
        """Rebuild the running sums from the history (bounds their rounding drift)."""
        k = self.latency_ticks
        accels = [(h[0], h[1], h[2]) for h in list(self.history)[1:]]
        self.s1 = [sum(a[i] for a in accels) for i in range(3)]
        self.s2 = [sum((k - j + 0.5) * a[i] for j, a in enumerate(accels, start=1)) for i in range(3)]
