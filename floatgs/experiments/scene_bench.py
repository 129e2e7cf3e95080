"""`floatgs bench` figures of the scenes: real-time factors of the full missions (median of 3 runs).

gap_rtf: the FA gap mission; curtain_rtf: the curtain mission with the cloth, the hooks and the wake
drag (FLOAT); watering_rtf: the watering mission with the particles. Default rates, one process. Like
`figure8_rtf`, the flight itself is timed on the wall clock (building the world is not; the gap's
figure with it is `gap_with_setup_rtf`). `*_cpu_rtf` divide by the flying thread's CPU time instead, which
a machine shared with other work distorts much less.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

RUNS = 3


def scene_bench(realism: str | None = None) -> dict[str, Any]:
    """The scenes' figures, on the realism profile `realism` (None: ideal)."""
    from floatgs.experiments.scene_curtain import CurtainConfig, run_curtain
    from floatgs.experiments.scene_gap import GapConfig, run_gap
    from floatgs.experiments.scene_watering import WateringConfig, run_watering

    profile = realism or "ideal"
    cases = {
        "gap": (lambda: run_gap(GapConfig(realism=profile)), "sim_s", "flight_wall_s", "flight_cpu_s"),
        "curtain": (lambda: run_curtain(CurtainConfig(station=False, realism=profile)), "mission_sim_s",
                    "mission_flight_wall_s", "mission_flight_cpu_s"),
        "watering": (lambda: run_watering(WateringConfig(realism=profile)), "sim_s", "flight_wall_s",
                     "flight_cpu_s"),
    }
    out: dict[str, Any] = {}
    for name, (run, sim_key, wall_key, cpu_key) in cases.items():
        wall, cpu, whole = [], [], []
        for _ in range(RUNS):
            t0 = time.perf_counter()
            r = run()
            whole.append(r[sim_key] / (time.perf_counter() - t0))
            wall.append(r[sim_key] / r[wall_key])
            cpu.append(r[sim_key] / r[cpu_key])
        out[f"{name}_rtf"] = statistics.median(wall)
        out[f"{name}_cpu_rtf"] = statistics.median(cpu)
        if name == "gap":
            out["gap_with_setup_rtf"] = statistics.median(whole)
    return out
