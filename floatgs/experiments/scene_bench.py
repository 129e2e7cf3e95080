"""`floatgs bench` figures of the scenes: real-time factors of the full missions (median of 3 runs).

gap_rtf: the FA gap mission; curtain_rtf: the curtain mission with the cloth, the hooks and the wake
drag (FLOAT); watering_rtf: the watering mission with the particles. Default rates, one process.
"""

from __future__ import annotations

import time
from typing import Any


def scene_bench() -> dict[str, Any]:
    from floatgs.bench import _median_rtf
    from floatgs.experiments.scene_curtain import CurtainConfig, run_curtain
    from floatgs.experiments.scene_gap import GapConfig, run_gap
    from floatgs.experiments.scene_watering import WateringConfig, run_watering

    def timed(fn, cfg) -> tuple[float, float]:
        t0 = time.perf_counter()
        r = fn(cfg)
        return r["sim_s"], time.perf_counter() - t0

    return {
        "gap_rtf": _median_rtf(lambda: timed(run_gap, GapConfig())),
        "curtain_rtf": _median_rtf(lambda: timed(run_curtain, CurtainConfig(station=False))),
        "watering_rtf": _median_rtf(lambda: timed(run_watering, WateringConfig())),
    }
