"""The missions the UI offers, sized to the workspace, and how they are flown on each vehicle kind.

A `SimulatedVehicle` flies a trajectory itself (`start_mission`, full feed-forward, paced by its own
loop); any other `Vehicle` (MAVLink) gets the trajectory's position + attitude streamed with
`set_setpoint` at `STREAM_RATE_HZ` by a `SetpointStreamer` thread.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import Any

from floatgs.control.trajectories import AttitudeSine, Figure8, bimodal_figure8, lemniscate_amplitude
from floatgs.replay.source import REFUSED, LogPlayback
from floatgs.ui.limits import Workspace
from floatgs.ui.workspace_fit import fit_mission
from floatgs.vehicle import CommandResult, ControlModes, FlightMode, Setpoint

STREAM_RATE_HZ = 50.0
MISSION_HEIGHT_M = 1.0

FIGURE8_FA = "Figure-8, fully-actuated"
FIGURE8_UA = "Figure-8, underactuated"
FIGURE8_BIMODAL = "Figure-8, bi-modal (FA → UA → FA)"
ATTITUDE_SINE = "Attitude sine (hover)"
SCENE_MISSION = "Scene mission"
MISSIONS = (FIGURE8_FA, FIGURE8_UA, FIGURE8_BIMODAL, ATTITUDE_SINE, SCENE_MISSION)


def _fit_speed(vmax: float, amax: float, amplitude_max: float) -> float:
    """The largest speed ≤ vmax whose figure-8 (at amax) has amplitude ≤ amplitude_max (A ∝ v²/a)."""
    amp = lemniscate_amplitude(vmax, amax)
    return vmax if amp <= amplitude_max else vmax * math.sqrt(amplitude_max / amp)


def mission_center(workspace: Workspace, start: tuple[float, float, float] | None = None) -> tuple[float, float, float]:
    lo, hi = workspace.min_m, workspace.max_m
    cx, cy = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]))
    z = min(max(MISSION_HEIGHT_M, lo[2] + 0.3), hi[2] - 0.2)
    return (cx, cy, z)


def build_mission(name: str, workspace: Workspace, vehicle: Any = None, scene: Any = None) -> Any:
    """The trajectory for mission `name`; ValueError naming the mission when it is unknown, unavailable,
    or cannot be placed inside the workspace clear of the scene's geometry.

    The generic missions are placed by `fit_mission`: as near the scene's start (or the workspace's
    centre) as they fit inside the workspace and clear of every obstacle, at full size or shrunk.
    """
    if name == SCENE_MISSION:
        return _build_mission(name, workspace, vehicle, scene, mission_center(workspace), 1.0)
    if name not in MISSIONS:
        raise ValueError(f"mission: unknown mission {name!r}; known: {', '.join(MISSIONS)}")
    centre = mission_center(workspace)
    start = tuple(scene.start_position_m) if scene is not None else centre
    return fit_mission(lambda c, shrink: _build_mission(name, workspace, vehicle, scene, c, shrink), name,
                       workspace, scene, (start[0], start[1], centre[2]), centre[2])


def _build_mission(name: str, workspace: Workspace, vehicle: Any, scene: Any,
                   center: tuple[float, float, float], shrink: float) -> Any:
    half = min(0.5 * (workspace.max_m[0] - workspace.min_m[0]), workspace.max_m[1] - workspace.min_m[1])
    amp_max = 0.8 * half * shrink  # x spans ±A, y ±A/2
    FA, UA = FlightMode.FULLY_ACTUATED, FlightMode.UNDERACTUATED
    if name == FIGURE8_FA:
        return Figure8.constant(_fit_speed(1.5, 0.7, amp_max), 0.7, laps=2, center=center, mode=FA)
    if name == FIGURE8_UA:
        return Figure8.constant(_fit_speed(3.0, 3.0, amp_max), 3.0, laps=2, center=center, mode=UA)
    if name == FIGURE8_BIMODAL:
        v_ua = _fit_speed(3.0, 3.0, amp_max)
        return bimodal_figure8(center=center, ua_vmax=v_ua, fa_vmax=min(1.5, v_ua))
    if name == ATTITUDE_SINE:
        return AttitudeSine(position=center)
    if name == SCENE_MISSION:
        traj = vehicle.scene_mission() if vehicle is not None and hasattr(vehicle, "scene_mission") else None
        if traj is None and scene is not None and getattr(scene, "waypoints", None):
            from floatgs.control.waypoints import WaypointPath  # a MAVLink drone flies the same waypoints

            traj = WaypointPath(scene.waypoints)
        if traj is None:
            raise ValueError("mission: this scene has no mission of its own (pick a scene: gap, curtain, watering)")
        return traj
    raise ValueError(f"mission: unknown mission {name!r}; known: {', '.join(MISSIONS)}")


def switches_control_mode(trajectory: Any, step_s: float = 0.5) -> bool:
    """Whether flying `trajectory` sets the FA / UA control mode (any sample carries a mode)."""
    duration = getattr(trajectory, "duration_s", 0.0)
    duration = duration if math.isfinite(duration) else 60.0
    n = int(duration / step_s) + 1
    return any(trajectory.sample(min(duration, i * step_s)).mode is not None for i in range(n + 1))


class SetpointStreamer:
    """Streams a trajectory to a vehicle with `set_setpoint` (and its mode changes) from a thread."""

    def __init__(self, vehicle: Any, trajectory: Any, rate_hz: float = STREAM_RATE_HZ,
                 on_done: Callable[[str], None] | None = None) -> None:
        self.vehicle, self.trajectory, self.period = vehicle, trajectory, 1.0 / rate_hz
        self.on_done = on_done
        self.paused = False
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="mission-stream", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)

    def _run(self) -> None:
        t, mode = 0.0, None
        duration = getattr(self.trajectory, "duration_s", math.inf)
        next_tick = time.perf_counter()
        while not self._stop.is_set() and t <= duration:
            if not self.paused:
                ref = self.trajectory.sample(t)
                if ref.mode is not None and ref.mode != mode:
                    mode = ref.mode
                    self.vehicle.set_control_mode(mode)
                self.vehicle.set_setpoint(Setpoint(ref.position, ref.rpy, tuple(ref.velocity), tuple(ref.acceleration)))
                t += self.period
            next_tick += self.period
            time.sleep(max(0.0, next_tick - time.perf_counter()))
        if self.on_done is not None and not self._stop.is_set():
            self.on_done("done")


class MissionControl:
    """Start / stop / pause / reset a mission on whichever vehicle is current."""

    def __init__(self) -> None:
        self.streamer: SetpointStreamer | None = None
        self.name = ""  # the mission last started, and its duration (for the progress shown)
        self.duration_s = math.nan

    @staticmethod
    def simulated(vehicle: Any) -> bool:
        return hasattr(vehicle, "start_mission")

    def start(self, vehicle: Any, trajectory: Any, name: str) -> CommandResult:
        if isinstance(vehicle, LogPlayback):
            return CommandResult(False, REFUSED)
        if switches_control_mode(trajectory) and not (isinstance(vehicle, ControlModes)
                                                      and vehicle.state().float_component):
            return CommandResult(False, f"{name} switches FA / UA, which needs a FLOAT controller on the "
                                 "vehicle; none reports on this link")
        self.stop(vehicle)
        self.name, self.duration_s = name, float(getattr(trajectory, "duration_s", math.nan))
        if self.simulated(vehicle):
            return vehicle.start_mission(trajectory, name)
        self.streamer = SetpointStreamer(vehicle, trajectory)
        self.streamer.start()
        return CommandResult(True, f"streaming {name} at {STREAM_RATE_HZ:.0f} Hz")

    def stop(self, vehicle: Any) -> CommandResult:
        if self.streamer is not None:
            self.streamer.stop()
            self.streamer = None
        if self.simulated(vehicle):
            return vehicle.stop_mission()
        return CommandResult(True, "mission stopped")

    def set_paused(self, vehicle: Any, paused: bool) -> CommandResult:
        if self.streamer is not None:
            self.streamer.paused = paused
        elif hasattr(vehicle, "set_paused"):
            vehicle.set_paused(paused)
        else:
            return CommandResult(False, "this vehicle cannot pause")
        return CommandResult(True, "paused" if paused else "resumed")

    def running(self, vehicle: Any) -> bool:
        if self.streamer is not None:
            return self.streamer._thread.is_alive()
        return getattr(vehicle, "mission", None) is not None
