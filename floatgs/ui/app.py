"""The ground station: a viser server, the current vehicle, and the render thread.

Flow (DESIGN §8): the vehicle's own loop owns the world; GUI callbacks (viser's thread pool) only
call `Vehicle` methods, which enqueue; the render thread reads `vehicle.state()` snapshots and pushes
the 3-D view at `RENDER_HZ` and the plots at `PLOT_HZ`, pacing itself so viser's sender is not
starved. Nothing here imports PyBullet: the simulated vehicle is built by `make_simulated_vehicle`,
which imports it lazily.
"""

from __future__ import annotations

import ctypes
import inspect
import logging
import math
import threading
import time
from typing import Any

import viser

from floatgs.airframe.params import AirframeParams, load_airframe
from floatgs.ui.drone_view import DroneView
from floatgs.ui.history import TelemetryHistory
from floatgs.ui.limits import GROUND_CLEARANCE_M, TiltLimiter, Workspace
from floatgs.ui.missions import MissionControl
from floatgs.ui.ownership import ControlOwnership
from floatgs.ui.recording import Recorder
from floatgs.ui.scene_view import SceneView
from floatgs.ui.text import plain

log = logging.getLogger("floatgs.ui")

RENDER_HZ = 50.0
PLOT_HZ = 20.0
STATUS_HZ = 4.0
TRAIL_HZ = 10.0
EMPTY_SCENE = "empty"


def scene_module() -> Any | None:
    """floatgs.scene once the scenes part exists, else None (the UI then offers an empty world)."""
    try:
        import floatgs.scene as scene
    except ImportError:
        return None
    return scene


def available_scenes() -> list[str]:
    mod = scene_module()
    names = list(mod.list_scenes()) if mod is not None else []
    return [*names, EMPTY_SCENE]


def default_scene() -> str:
    names = available_scenes()
    return "gap" if "gap" in names else names[0]


def make_simulated_vehicle(scene: str | None) -> tuple[Any, Any]:
    """A started-later SimulatedVehicle in `scene` (None / "empty": a floor only) and its SceneSpec."""
    from floatgs.sim.vehicle import SimulatedVehicle

    spec = None
    if scene and scene != EMPTY_SCENE:
        mod = scene_module()
        if mod is None:
            raise ValueError(f"scene: {scene!r} is unavailable (floatgs.scene is not installed); use 'empty'")
        spec = mod.load_scene(scene)
        if "scene" not in inspect.signature(SimulatedVehicle).parameters:
            raise ValueError(f"scene: the simulated vehicle cannot build scenes yet; use '{EMPTY_SCENE}'")
        return SimulatedVehicle(scene=spec), spec
    return SimulatedVehicle(), None


def scene_workspace(spec: Any | None) -> Workspace:
    """The scene's workspace with its floor raised to the standing CoM height (a setpoint below it
    would press the drone into the floor)."""
    if spec is None:
        return Workspace()
    lo = tuple(spec.workspace_min_m)
    return Workspace((lo[0], lo[1], max(lo[2], GROUND_CLEARANCE_M)), tuple(spec.workspace_max_m))


def return_freed_memory() -> None:
    """Hand the C heap's free pages back to the system (glibc's `malloc_trim`). A closed vehicle's
    PyBullet world was allocated in one thread's malloc arena and is freed from another; glibc keeps
    such pages, and the server's memory grew ~30 MB a scene switch (`floatgs bench --soak`). A C
    library without `malloc_trim` (not glibc) is left alone."""
    libc = ctypes.CDLL(None)
    trim = getattr(libc, "malloc_trim", None)
    if trim is not None:
        trim(0)


class GroundStation:
    """One viser server flying one vehicle at a time; several browsers may watch."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8080, scene: str | None = None,
                 params: AirframeParams | None = None, recordings_dir: str = "recordings") -> None:
        self.params = params or load_airframe()
        self.tilt = TiltLimiter(self.params)
        self.ownership = ControlOwnership()
        self.missions = MissionControl()
        self.recorder = Recorder(recordings_dir)
        self.history = TelemetryHistory(window_s=10.0, capacity=int(12 * PLOT_HZ))
        self.workspace = Workspace()
        self.scene_name = EMPTY_SCENE
        self.scene_spec: Any = None
        self.vehicle: Any = None
        self.source = "Simulation"
        self._vehicle_lock = threading.RLock()
        self._view_lock = threading.RLock()  # the render thread's frame vs. clearing the views from a callback
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.stats = {"frames": 0, "plot_updates": 0, "render_ms_max": 0.0, "render_errors": 0}
        self._last_error_notice = -math.inf
        self.rmse_sum_m2, self.rmse_n = 0.0, 0
        self.last_slider: tuple[float, Any] | None = None  # (arrival time.time(), Setpoint) of the last slider move
        self.slider_probe: Any = None  # f(arrival, position) called before a slider setpoint is sent (bench)
        self.show_trails = True

        self.server = viser.ViserServer(host=host, port=port, label="floatgs — FLOAT ground station", verbose=False)
        self.host, self.port = host, self.server.get_port()
        self.server.gui.configure_theme(control_width="large", show_logo=False, show_share_button=False,
                                        brand_color=(25, 113, 194))
        self.server.initial_camera.up = (0.0, 0.0, 1.0)
        self.ambient = self.server.scene.add_light_ambient("/lights/ambient", intensity=1.3)
        self.set_lighting(high_quality=False)
        self.scene_view = SceneView(self.server.scene)
        self.drone_view = DroneView(self.server.scene, self.params)
        from floatgs.ui.panels import Panels  # after the views: the panels reference them

        self.panels = Panels(self)
        self.server.on_client_connect(self.panels.client_connected)
        self.server.on_client_disconnect(self.panels.client_disconnected)
        self.switch_scene(scene if scene is not None else default_scene())

    def set_lighting(self, high_quality: bool) -> None:
        """Shadows + environment map, or (default) plain lights: software WebGL is several times faster."""
        scene = self.server.scene
        scene.configure_default_lights(True, cast_shadow=high_quality)
        scene.configure_environment_map("warehouse" if high_quality else None)
        self.ambient.visible = not high_quality

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}"

    # -- vehicles --------------------------------------------------------------------------------
    def switch_scene(self, scene: str) -> None:
        """Draw `scene`; with the simulation as source, fly a new SimulatedVehicle in it."""
        if self.source == "Simulation":
            vehicle, spec = make_simulated_vehicle(scene)
            self.use_vehicle(vehicle, "Simulation")
        else:
            mod = scene_module()
            spec = mod.load_scene(scene) if mod is not None and scene != EMPTY_SCENE else None
        self.scene_name, self.scene_spec = scene, spec
        self.workspace = scene_workspace(spec)
        with self._view_lock:
            self.scene_view.set_scene(spec)
        self.panels.scene_changed()
        self.frame_camera()

    def frame_camera(self) -> None:
        """Look at the middle between the drone's start and the workspace centre, from the side of the
        workspace's long axis (missions mostly run along it), a little above."""
        lo, hi = self.workspace.min_m, self.workspace.max_m
        target = [0.5 * (lo[i] + hi[i]) for i in range(2)] + [0.8]
        ex, ey = hi[0] - lo[0], hi[1] - lo[1]
        d = min(max(0.9 * max(ex, ey), 1.8), 6.5)
        # Nearly side-on and from above, so a wall across the long axis hides little of the path.
        if ex >= ey:  # long axis x: look along +y
            eye = (target[0] - 0.25 * d, target[1] - d, target[2] + 0.55 * d)
        else:
            eye = (target[0] - d, target[1] + 0.25 * d, target[2] + 0.55 * d)
        self.server.initial_camera.position = eye
        self.server.initial_camera.look_at = tuple(target)
        for client in self.server.get_clients().values():
            client.camera.position = eye
            client.camera.look_at = tuple(target)

    def use_vehicle(self, vehicle: Any, source: str) -> None:
        """Make `vehicle` current (starting its loop if it has one) and close the previous one."""
        with self._vehicle_lock:
            old, self.vehicle, self.source = self.vehicle, vehicle, source
            if hasattr(vehicle, "start"):
                vehicle.start()
        self.missions.stop(old) if old is not None and self.missions.streamer else None
        if old is not None:
            try:
                old.close()
            except Exception:  # a dying link must not stop the switch
                log.exception("closing the previous vehicle failed")
        if self.recorder.recording:  # one recording is one vehicle's flight: the file is complete
            self.recorder.stop("recording ended: the vehicle changed")
        self.panels.mission_panel.paused = False
        self.clear_views()
        return_freed_memory()

    def clear_views(self) -> None:
        """Plots, trails, the scene's moving things and the RMSE start again (not mid-frame)."""
        with self._view_lock:
            self.history.clear()
            self.reset_rmse()
            self.scene_view.clear_dynamic()

    def reset_rmse(self) -> None:
        self.rmse_sum_m2, self.rmse_n = 0.0, 0

    @property
    def rmse_m(self) -> float:
        return math.sqrt(self.rmse_sum_m2 / self.rmse_n) if self.rmse_n else float("nan")

    # -- render loop -----------------------------------------------------------------------------
    def start(self) -> None:
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._render_loop, name="ui-render", daemon=True)
            self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self.missions.stop(self.vehicle) if self.missions.streamer else None
        self.recorder.stop()
        with self._vehicle_lock:
            if self.vehicle is not None:
                self.vehicle.close()
        self.server.stop()

    def _render_loop(self) -> None:
        period = 1.0 / RENDER_HZ
        t_next = time.perf_counter()
        next_plot = next_status = next_trail = t_next
        last = t_next
        while not self._stop.is_set():
            now = time.perf_counter()
            try:
                self._render_frame(now - last, now >= next_trail)
                if now >= next_trail:
                    next_trail = now + 1.0 / TRAIL_HZ
                if now >= next_plot:
                    next_plot = max(next_plot + 1.0 / PLOT_HZ, now)
                    if self.history.append(self.vehicle.state()) and self.panels.plots.update(self.history):
                        self.stats["plot_updates"] += 1
                if now >= next_status:
                    next_status = now + 1.0 / STATUS_HZ
                    state = self.vehicle.state()
                    self._watch_link(state)
                    self.panels.refresh(state)
            except Exception as exc:  # the view must keep going whatever one frame did
                self._render_failed(exc)
            last = now
            self.stats["render_ms_max"] = max(self.stats["render_ms_max"], 1e3 * (time.perf_counter() - now))
            t_next += period
            delay = t_next - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            else:
                t_next = time.perf_counter()

    def notify_all(self, title: str, body: str, color: str = "red") -> None:
        """A notification to every browser (from the render thread: a client may be leaving)."""
        for client in list(self.server.get_clients().values()):
            try:
                client.add_notification(title, body, auto_close_seconds=8.0, color=color)
            except Exception:  # noqa: S110 - that client is gone; the others are told
                pass

    def _render_failed(self, exc: Exception) -> None:
        """Log a failed frame and show it to the users (at most every 5 s); the loop goes on."""
        log.exception("render frame failed")
        self.stats["render_errors"] += 1
        now = time.monotonic()
        if now - self._last_error_notice >= 5.0:
            self._last_error_notice = now
            self.notify_all("View error", plain(f"the 3-D view or the panels failed to update: "
                                                f"{type(exc).__name__}: {exc}"))

    def _watch_link(self, state: Any) -> None:
        """A mission streamed over a link that is lost stops: when the link comes back the vehicle
        must not jump to wherever the mission has got to meanwhile."""
        if not state.link_ok and self.missions.streamer is not None:
            self.missions.stop(self.vehicle)
            self.notify_all("Link lost", "The mission was stopped; the vehicle's own failsafe has it now.")

    def _render_frame(self, dt: float, trail: bool) -> None:
        with self._view_lock:
            self._draw_frame(dt, trail)

    def _draw_frame(self, dt: float, trail: bool) -> None:
        vehicle = self.vehicle
        state = vehicle.state()
        snap = vehicle.scene_snapshot() if hasattr(vehicle, "scene_snapshot") else None
        with self.server.atomic():
            self.drone_view.update(state, dt)
            self.scene_view.update_reference(state, trail and self.show_trails)
            self.scene_view.update_snapshot(snap)
        self.recorder.add(state)
        if state.armed and trail:
            err = math.dist(state.position_m, state.reference_position_m)
            if math.isfinite(err):
                self.rmse_sum_m2 += err * err
                self.rmse_n += 1
        self.stats["frames"] += 1
