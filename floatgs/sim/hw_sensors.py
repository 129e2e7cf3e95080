"""Sensors as the hardware has them (seeded, noise drawn ahead in blocks).

`HardwareMocap`: the pose of the body a true latency ago that the estimator is not told exactly
(drawn per seed around the profile's), each sample late by a further U(0, jitter), ~1 % dropped,
rare outliers (a marker swap: a jump of tens of centimetres and degrees).
`HardwareImu`: gyro with turn-on bias, random walk, rotor-synchronous vibration at each rotor's speed,
white noise and the IMU filter's delay; accelerometer with bias, vibration and noise.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Callable, Iterator, Sequence

import numpy as np

from floatgs.airframe.params import SensorParams
from floatgs.airframe.realism import Imu, Mocap
from floatgs.constants import GRAVITY_M_S2
from floatgs.control.so3 import Quat, Vec3, quat_mul, quat_normalize
from floatgs.sim.sensors import normal_rows


def uniform_rows(rng: np.random.Generator, width: int, block: int = 4096) -> Callable[[], list[float]]:
    """Like `normal_rows`, uniform on [0, 1)."""
    def blocks() -> Iterator[list[list[float]]]:
        while True:
            yield rng.random((block, width)).tolist()

    return itertools.chain.from_iterable(blocks()).__next__


def _unit(rng: np.random.Generator) -> Vec3:
    v = rng.standard_normal(3)
    v /= np.linalg.norm(v)
    return float(v[0]), float(v[1]), float(v[2])


class HardwareMocap:
    """`sample(position, quat)` as `MotionCapture`: feed the true pose each control tick, get the
    measurement that arrives now (or None)."""

    def __init__(self, params: SensorParams, mocap: Mocap, control_dt_s: float, rng: np.random.Generator) -> None:
        self.dt = control_dt_s
        self.latency_s = mocap.latency_s + mocap.latency_spread_s * (2.0 * float(rng.random()) - 1.0)
        self.jitter_s = mocap.jitter_s
        self.every = max(1, int(round(1.0 / (params.mocap_rate_hz * control_dt_s))))
        s, h = params.mocap_position_noise_m, 0.5 * math.radians(params.mocap_attitude_noise_deg)
        self.p_drop, self.p_out = mocap.dropout_probability, mocap.outlier_probability
        self.out_pos, self.out_att = mocap.outlier_position_m, math.radians(mocap.outlier_attitude_deg)
        # per sample: position noise (m), half the attitude noise angle (rad), then the outlier's two directions
        self.noise = normal_rows(rng, 12, scale=(s, s, s, h, h, h) + (1.0,) * 6)
        self.uniform = uniform_rows(rng, 3)
        longest = int(math.ceil((self.latency_s + self.jitter_s) / control_dt_s)) + 2
        self.buffer: deque[tuple[Vec3, Quat]] = deque(maxlen=longest)
        self.tick = 0

    def sample(self, position: Vec3, quat: Quat) -> tuple[Vec3, Quat] | None:
        self.buffer.append((position, quat))
        self.tick += 1
        if self.tick % self.every:
            return None
        u_drop, u_jit, u_out = self.uniform()
        if u_drop < self.p_drop:
            return None
        k = int(round((self.latency_s + u_jit * self.jitter_s) / self.dt))
        buf = self.buffer
        if k >= len(buf):
            return None
        (px, py, pz), q = buf[-1 - k]
        n = self.noise()
        px, py, pz = px + n[0], py + n[1], pz + n[2]
        hx, hy, hz = n[3], n[4], n[5]
        if u_out < self.p_out:
            # a jump of out_pos along a random direction and a rotation of out_att about a random axis
            d = math.sqrt(n[6] * n[6] + n[7] * n[7] + n[8] * n[8]) or 1.0
            e = math.sqrt(n[9] * n[9] + n[10] * n[10] + n[11] * n[11]) or 1.0
            px, py, pz = px + self.out_pos * n[6] / d, py + self.out_pos * n[7] / d, pz + self.out_pos * n[8] / d
            h = 0.5 * self.out_att
            hx, hy, hz = hx + h * n[9] / e, hy + h * n[10] / e, hz + h * n[11] / e
        return (px, py, pz), quat_normalize(quat_mul(q, (1.0, hx, hy, hz)))

    def reset(self) -> None:
        self.buffer.clear()
        self.tick = 0


def imu_error_rows(rng: np.random.Generator, gyro_bias: tuple[float, ...], walk_per_tick: float, gyro_sigma: float,
                   accel_bias: tuple[float, ...], accel_sigma: float, block: int = 4096) -> Callable[[], list[float]]:
    """A function returning each tick's sensor errors, drawn ahead in blocks of `block` ticks:
    (gyro bias b_n + σ_g n, accelerometer bias + σ_a n'), six plain floats, with the gyro bias a random
    walk b_n = b_{n−1} + σ_w √dt n'' summed over the block at once (np.cumsum)."""
    def blocks() -> Iterator[list[list[float]]]:
        bias = np.array(gyro_bias, dtype=float)
        acc = np.array(accel_bias, dtype=float)
        while True:
            n = rng.standard_normal((block, 9))
            path = bias + np.cumsum(walk_per_tick * n[:, 6:9], axis=0)
            bias = path[-1]
            yield np.hstack((path + gyro_sigma * n[:, 0:3], acc + accel_sigma * n[:, 3:6])).tolist()

    return itertools.chain.from_iterable(blocks()).__next__


class HardwareImu:
    """`sample(omega_body)` as `Gyro`, then the accelerometer's `acceleration`; `rotor_speeds` holds
    the two rotors' speeds (rad/s, a live sequence the actuators update), which set the vibration's
    frequencies."""

    def __init__(self, params: SensorParams, imu: Imu, control_dt_s: float, rng: np.random.Generator,
                 rotor_speeds: Sequence[float]) -> None:
        self.dt = control_dt_s
        bias = tuple(float(b) for b in rng.standard_normal(3) * imu.gyro_bias_sigma_rad_s)
        v = imu.vibration_rad_s
        # each rotor's vibration: amplitude times a random direction (per seed)
        self.dirs = tuple(tuple(v * c for c in _unit(rng)) for _ in range(2))
        self.phase = [float(x) for x in rng.random(2) * 2.0 * math.pi]
        acc_bias = tuple(float(b) for b in rng.standard_normal(3) * imu.accel_bias_sigma_m_s2)
        va = imu.accel_vibration_m_s2
        self.acc_dirs = tuple(tuple(va * c for c in _unit(rng)) for _ in range(2))
        self.rotor_speeds = rotor_speeds
        self.errors = imu_error_rows(rng, bias, imu.gyro_random_walk_rad_s2_sqrt_hz * math.sqrt(control_dt_s),
                                     params.gyro_noise_rad_s, acc_bias, imu.accel_noise_m_s2)
        self.delay = int(round(imu.filter_delay_s / control_dt_s))
        self.queue: deque[Vec3] = deque()
        self._e: list[float] = [0.0] * 6
        self._sin = (0.0, 0.0)
        self.reset()

    def sample(self, omega_body: Vec3) -> Vec3:
        e = self._e = self.errors()
        w = self.rotor_speeds
        ph, dt = self.phase, self.dt
        p0, p1 = ph[0] + w[0] * dt, ph[1] + w[1] * dt
        if p0 > 6.283185307179586:
            p0 -= 6.283185307179586
        if p1 > 6.283185307179586:
            p1 -= 6.283185307179586
        ph[0], ph[1] = p0, p1
        s1, s2 = math.sin(p0), math.sin(p1)
        self._sin = (s1, s2)
        (ax, ay, az), (bx, by, bz) = self.dirs
        g = (omega_body[0] + e[0] + ax * s1 + bx * s2, omega_body[1] + e[1] + ay * s1 + by * s2,
             omega_body[2] + e[2] + az * s1 + bz * s2)
        if not self.delay:
            return g
        q = self.queue
        q.append(g)
        return q.popleft() if len(q) > self.delay else q[0]

    def reset(self) -> None:
        """Forget the last velocity (the drone was placed): the next acceleration differences from rest."""
        self._velocity = (0.0, 0.0, 0.0)

    def acceleration(self, velocity: Vec3, R: tuple[float, ...], q_estimated: Quat) -> Vec3:
        """The acceleration the estimator integrates, from the accelerometer (call after `sample`, which
        draws this tick's errors): the true acceleration a = Δv/dt (world, over the control tick), its
        specific force f = Rᵀ(a + g) plus bias, rotor-synchronous vibration and noise, rotated back to
        the world by the estimated attitude, less g: q f q* − g."""
        pv, k = self._velocity, 1.0 / self.dt
        self._velocity = velocity
        ax, ay = (velocity[0] - pv[0]) * k, (velocity[1] - pv[1]) * k
        az = (velocity[2] - pv[2]) * k + GRAVITY_M_S2
        e, (s1, s2) = self._e, self._sin
        (vx, vy, vz), (ux, uy, uz) = self.acc_dirs
        fx = R[0] * ax + R[3] * ay + R[6] * az + e[3] + vx * s1 + ux * s2  # body, as measured
        fy = R[1] * ax + R[4] * ay + R[7] * az + e[4] + vy * s1 + uy * s2
        fz = R[2] * ax + R[5] * ay + R[8] * az + e[5] + vz * s1 + uz * s2
        w, x, y, z = q_estimated  # `quat_rotate`, inlined
        tx, ty, tz = 2.0 * (y * fz - z * fy), 2.0 * (z * fx - x * fz), 2.0 * (x * fy - y * fx)
        return (fx + w * tx + y * tz - z * ty, fy + w * ty + z * tx - x * tz,
                fz + w * tz + x * ty - y * tx - GRAVITY_M_S2)
