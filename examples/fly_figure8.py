"""Fly the paper's bi-modal figure-8 headless from Python and print how well it tracked.

    python examples/fly_figure8.py [SECONDS]
"""

import sys

from floatgs.control.trajectories import bimodal_figure8
from floatgs.experiments.tracking import fly
from floatgs.sim.flight_log import rmse
from floatgs.sim.simulation import SimConfig, Simulation


def main(seconds: float | None = None) -> float:
    trajectory = bimodal_figure8()
    start = trajectory.sample(0.0)
    with Simulation(config=SimConfig(ground=False), start_position=start.position) as sim:
        log = fly(sim, trajectory, duration_s=seconds)
    error_m = rmse(log.pos_error)
    print(f"flew {log.t[-1]:.1f} s of the figure-8: position RMSE {1000 * error_m:.1f} mm, "
          f"max tilt {log.tilt_deg.max():.1f}°")
    return error_m


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else None)
