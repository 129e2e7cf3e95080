"""Simulated sensors: motion-capture pose (noisy, delayed, at its own rate) and a noisy gyro. Seeded."""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from typing import Protocol

import numpy as np

from floatgs.airframe.params import SensorParams
from floatgs.control.so3 import Quat, Vec3, quat_mul, quat_normalize


def normal_rows(rng: np.random.Generator, width: int, block: int = 4096,
                scale: Sequence[float] | None = None) -> Callable[[], list[float]]:
    """A function returning the next row of `width` standard normal draws as plain floats (each
    column times its `scale`, if given).

    Rows are drawn ahead in blocks and handed out by a C-level iterator: one call per sample costs
    a quarter of a Python method's in the control loop."""
    k = None if scale is None else np.asarray(scale, dtype=float)

    def blocks() -> Iterator[list[list[float]]]:
        while True:
            n = rng.standard_normal((block, width))
            yield (n if k is None else n * k).tolist()

    return itertools.chain.from_iterable(blocks()).__next__


class PoseSensor(Protocol):
    """A motion-capture system: a (position, attitude) measurement, or None on a tick without one."""

    def sample(self, position: Vec3, quat: Quat) -> tuple[Vec3, Quat] | None: ...

    def reset(self) -> None: ...


class RateSensor(Protocol):
    """A gyro: the measured body rate for the true one."""

    def sample(self, omega_body: Vec3) -> Vec3: ...


class MotionCapture:
    """Pose of the body `latency_ticks` control ticks ago, every `every` ticks, with white noise."""

    def __init__(self, params: SensorParams, control_dt_s: float, rng: np.random.Generator) -> None:
        self.latency_ticks = int(round(params.mocap_latency_s / control_dt_s))
        self.every = max(1, int(round(1.0 / (params.mocap_rate_hz * control_dt_s))))
        self.pos_sigma = params.mocap_position_noise_m
        self.att_sigma = math.radians(params.mocap_attitude_noise_deg)
        self.noise = normal_rows(rng, 6)
        self.buffer: deque[tuple[Vec3, Quat]] = deque(maxlen=self.latency_ticks + 1)
        self.tick = 0

    def sample(self, position: Vec3, quat: Quat) -> tuple[Vec3, Quat] | None:
        """Feed the true pose of this tick; returns the measurement that arrives now, if any."""
        self.buffer.append((position, quat))
        self.tick += 1
        if len(self.buffer) <= self.latency_ticks or self.tick % self.every:
            return None
        (px, py, pz), q = self.buffer[0]
        n = self.noise()
        s, a = self.pos_sigma, self.att_sigma
        # a noise rotation of a few milliradians: exp to first order, renormalised
        qn = quat_normalize(quat_mul(q, (1.0, 0.5 * n[3] * a, 0.5 * n[4] * a, 0.5 * n[5] * a)))
        return (px + n[0] * s, py + n[1] * s, pz + n[2] * s), qn

    def reset(self) -> None:
        self.buffer.clear()
        self.tick = 0


class Gyro:
    """Body rates with white noise."""

    def __init__(self, params: SensorParams, rng: np.random.Generator) -> None:
        self.sigma = params.gyro_noise_rad_s
        self.noise = normal_rows(rng, 3)

    def sample(self, omega_body: Vec3) -> Vec3:
        n, s = self.noise(), self.sigma
        return (omega_body[0] + n[0] * s, omega_body[1] + n[1] * s, omega_body[2] + n[2] * s)
