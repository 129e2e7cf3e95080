"""The missions the UI offers, sized to the workspace, and how they are flown on each vehicle kind.

A vehicle with `Missions` (the simulated drone) flies a trajectory itself (full feed-forward, paced
by its own loop); any other `Vehicle` (MAVLink) gets the trajectory's position + attitude streamed
with `set_setpoint` at `STREAM_RATE_HZ` by a `SetpointStreamer` thread.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

from floatgs.control.trajectories import AttitudeSine, Figure8, bimodal_figure8, lemniscate_amplitude
from floatgs.control.waypoints import WaypointPath
from floatgs.replay.source import REFUSED, LogPlayback
from floatgs.scene import SceneSpec
from floatgs.ui.limits import Workspace
from floatgs.ui.workspace_fit import fit_mission
from floatgs.vehicle import Capabilities, CommandResult, ControlModes, FlightMode, Setpoint, Trajectory, Vehicle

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


def build_mission(name: str, workspace: Workspace, scene: SceneSpec | None = None) -> Trajectory:
    """The trajectory for mission `name`; ValueError naming the mission when it is unknown, unavailable,
    or cannot be placed inside the workspace clear of the scene's geometry.

    The generic missions are placed by `fit_mission`: as near the scene's start (or the workspace's
    centre) as they fit inside the workspace and clear of every obstacle, at full size or shrunk.
    """
    if name == SCENE_MISSION:
        return _build_mission(name, workspace, scene, mission_center(workspace), 1.0)
    if name not in MISSIONS:
        raise ValueError(f"mission: unknown mission {name!r}; known: {', '.join(MISSIONS)}")
    centre = mission_center(workspace)
    start = tuple(scene.start_position_m) if scene is not None else centre
    return fit_mission(lambda c, shrink: _build_mission(name, workspace, scene, c, shrink), name,
                       workspace, scene, (start[0], start[1], centre[2]), centre[2])


def _build_mission(name: str, workspace: Workspace, scene: SceneSpec | None,
                   center: tuple[float, float, float], shrink: float) -> Trajectory:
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
        if scene is None:
            raise ValueError("mission: the empty world has no mission of its own (pick a scene)")
        return WaypointPath(scene.waypoints)
    raise ValueError(f"mission: unknown mission {name!r}; known: {', '.join(MISSIONS)}")


def switches_control_mode(trajectory: Trajectory, step_s: float = 0.5) -> bool:
    """Whether flying `trajectory` sets the FA / UA control mode (any sample carries a mode)."""
    duration = trajectory.duration_s
    duration = duration if math.isfinite(duration) else 60.0
    n = int(duration / step_s) + 1
    return any(trajectory.sample(min(duration, i * step_s)).mode is not None for i in range(n + 1))


class SetpointStreamer:
    """Streams a trajectory to a vehicle with `set_setpoint` (and its mode changes) from a thread."""

    def __init__(self, vehicle: Vehicle, trajectory: Trajectory, rate_hz: float = STREAM_RATE_HZ,
                 on_done: Callable[[str], None] | None = None, name: str = "mission") -> None:
        self.vehicle, self.trajectory, self.period, self.name = vehicle, trajectory, 1.0 / rate_hz, name
        self.modes = vehicle if isinstance(vehicle, ControlModes) else None  # FA / UA switches, when it has them
        self.on_done = on_done
        self.paused = False
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="mission-stream", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def alive(self) -> bool:
        return self._thread.is_alive()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)

    def _run(self) -> None:
        t, mode = 0.0, None
        duration = self.trajectory.duration_s
        next_tick = time.perf_counter()
        while not self._stop.is_set() and t <= duration:
            if not self.paused:
                ref = self.trajectory.sample(t)
                if ref.mode is not None and ref.mode != mode and self.modes is not None:
                    mode = ref.mode
                    self.modes.set_control_mode(mode)
                self.vehicle.set_setpoint(Setpoint(ref.position, ref.rpy, ref.velocity, ref.acceleration))
                t += self.period
            next_tick += self.period
            time.sleep(max(0.0, next_tick - time.perf_counter()))
        if self.on_done is not None and not self._stop.is_set():
            self.on_done("done")


class MissionControl:
    """Start / stop / pause a mission on whichever vehicle is current: flown by the vehicle itself when
    it has `Missions`, else streamed as setpoints."""

    def __init__(self) -> None:
        self.streamer: SetpointStreamer | None = None
        self.name = ""  # the mission last started, and its duration (for the progress shown)
        self.duration_s = math.nan

    def start(self, caps: Capabilities, trajectory: Trajectory, name: str) -> CommandResult:
        vehicle = caps.vehicle
        if isinstance(vehicle, LogPlayback):
            return CommandResult(False, REFUSED)
        if switches_control_mode(trajectory) and not (isinstance(vehicle, ControlModes)
                                                      and vehicle.state().float_component):
            return CommandResult(False, f"{name} switches FA / UA, which needs a FLOAT controller on the "
                                 "vehicle; none reports on this link")
        self.stop(caps)
        self.name, self.duration_s = name, trajectory.duration_s
        if caps.missions is not None:
            return caps.missions.start_mission(trajectory, name)
        self.streamer = SetpointStreamer(vehicle, trajectory, name=name)
        self.streamer.start()
        return CommandResult(True, f"streaming {name} at {STREAM_RATE_HZ:.0f} Hz")

    def stop(self, caps: Capabilities) -> CommandResult:
        if self.streamer is not None:
            self.streamer.stop()
            self.streamer = None
        if caps.missions is not None:
            return caps.missions.stop_mission()
        return CommandResult(True, "mission stopped")

    def set_paused(self, caps: Capabilities, paused: bool) -> CommandResult:
        """Pause the stream, or else the vehicle's world (a simulation)."""
        if self.streamer is not None:
            self.streamer.paused = paused
            return CommandResult(True, "paused" if paused else "resumed")
        if caps.pause is not None:
            return caps.pause.set_paused(paused)
        return CommandResult(False, "this vehicle cannot pause")

    def running(self, caps: Capabilities) -> str | None:
        """The running mission's name, or None."""
        if self.streamer is not None:
            return self.streamer.name if self.streamer.alive() else None
        return caps.missions.running_mission() if caps.missions is not None else None
