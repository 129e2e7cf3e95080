"""Targets for the sweep tests: a toy objective with a known optimum, and flights that fail on purpose."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class ToyConfig:
    seed: int = 0
    x: float = 0.0
    y: float = 0.0
    fail_above: float = 1e9  # x above this raises
    sleep_s: float = 0.0
    nan_below: float = -1e9  # x below this returns NaN (a "diverged" flight)
    out_dir: str | None = None
    progress: bool = False


def run_toy(config: ToyConfig) -> dict[str, Any]:
    """loss = (x − 0.3)² + (y + 1)² + 0.01 · seed: its optimum is x = 0.3, y = −1."""
    if config.sleep_s:
        time.sleep(config.sleep_s)
    if config.x > config.fail_above:
        raise RuntimeError(f"x = {config.x} is too large")
    loss = (config.x - 0.3) ** 2 + (config.y + 1.0) ** 2 + 0.01 * config.seed
    if config.x < config.nan_below:
        loss = float("nan")
    return {"loss": loss, "x_squared": config.x**2, "passed": loss < 1.0}
