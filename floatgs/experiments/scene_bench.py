"""`floatgs bench` figures of the scenes: real-time factors of the full missions (median of 3 runs).

gap_rtf: the FA gap mission; curtain_rtf: the curtain mission with the cloth, the hooks and the wake
drag (FLOAT); watering_rtf: the watering mission with the particles. Default rates, one process. Like
`figure8_rtf`, the flight itself is timed (not building the world); `gap_with_setup_rtf` includes it.
"""

from __future__ import annotations

import time
from typing import Any


def scene_bench() -> dict[str, Any]:
    from floatgs.bench import _median_rtf
    from floatgs.experiments.scene_curtain import CurtainConfig, run_curtain
    from floatgs.experiments.scene_gap import GapConfig, run_gap
    from floatgs.experiments.scene_watering import WateringConfig, run_watering

    def flight(fn, cfg, sim_key: str = "sim_s", wall_key: str = "flight_wall_s") -> tuple[float, float]:
        r = fn(cfg)
        return r[sim_key], r[wall_key]

    def whole(fn, cfg) -> tuple[float, float]:
        t0 = time.perf_counter()
        r = fn(cfg)
        return r["sim_s"], time.perf_counter() - t0

    return {
        "gap_rtf": _median_rtf(lambda: flight(run_gap, GapConfig())),
        "curtain_rtf": _median_rtf(lambda: flight(run_curtain, CurtainConfig(station=False), "mission_sim_s",
                                                  "mission_flight_wall_s")),
        "watering_rtf": _median_rtf(lambda: flight(run_watering, WateringConfig())),
        "gap_with_setup_rtf": _median_rtf(lambda: whole(run_gap, GapConfig())),
    }
