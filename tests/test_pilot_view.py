"""The pilot's view without a browser: state-bar chips, what the vehicle watch announces, camera views,
one toast per cause, plot ranges."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floatgs.ui.camera import FOLLOW_DISTANCE_M, VIEWS, turn_toward, view_pose
from floatgs.ui.limits import Workspace
from floatgs.ui.notifier import Notifier
from floatgs.ui.plots import padded_range
from floatgs.ui.state_bar import LinkInfo, MissionInfo, StationStatus, bar_html, chips
from floatgs.ui.vehicle_watch import NO_HEARTBEAT_S, VehicleWatch
from floatgs.vehicle import FlightMode, VehicleState


def _chips(**kw) -> dict:
    control = kw.pop("control", "yours")
    status = StationStatus(**{"source": "Simulation", "vehicle": "simulated FLOAT · gap", "scene": "gap",
                              "state": VehicleState(), **kw})
    return {c.key: c for c in chips(status, control)}


def test_state_bar_names_every_fact_with_its_colour():
    c = _chips(state=VehicleState(armed=True, mode=FlightMode.UNDERACTUATED, mode_blend=0.4, saturated=True,
                                  float_component=True, autopilot_mode="OFFBOARD",
                                  saturation="servo", battery_v=11.1, battery_soc=0.12,
                                  real_time_factor=1.0),
               mission=MissionInfo("Figure-8", "running", 10.0, 40.0), rmse_m=0.0123)
    assert set(c) >= {"vehicle", "link", "armed", "mode", "run", "control", "battery", "saturation", "mission",
                      "rmse"}
    assert (c["armed"].text, c["armed"].level) == ("ARMED", "alarm")
    assert c["mode"].text == "OFFBOARD · UA · blend 40%" and c["mode"].level == "warn"
    assert _chips(state=VehicleState(autopilot_mode="POSCTL"))["mode"].text == "POSCTL"  # no FLOAT on board
    assert c["saturation"].text == "SATURATED · servo" and c["saturation"].level == "warn"
    assert c["battery"].text == "11.1 V · 12 %" and c["battery"].level == "alarm"
    assert "25%" in c["mission"].text and "10 s / 30 s left" in c["mission"].text
    assert c["rmse"].text == "12 mm" and "reference" in c["rmse"].tip
    assert c["run"].text == "RTF 1.00" and "real-time factor" in c["run"].tip
    assert (c["control"].text, c["control"].level) == ("YOURS", "ok")
    assert _chips(control="watching")["control"].text == "watching"
    assert _chips(paused=True)["run"].text == "PAUSED"
    assert _chips()["battery"].text == "not reported"
    assert _chips(state=VehicleState(battery_v=15.2, battery_soc=0.8, power_w=281.4))["battery"].text \
        == "15.2 V · 80 % · 281 W"
    # the time to empty and the vehicle's own level, which sets the colour over the charge left
    low = _chips(state=VehicleState(battery_v=14.6, battery_soc=0.35, power_w=280.0, battery_time_s=252.0,
                                    battery_level="low"))["battery"]
    assert (low.text, low.level) == ("14.6 V · 35 % · 280 W · 4.2 min · LOW", "warn")
    crit = _chips(state=VehicleState(battery_soc=0.5, battery_level="critical"))["battery"]
    assert crit.level == "alarm" and crit.text.endswith("CRITICAL")
    assert _chips(state=VehicleState(battery_soc=0.12, battery_level="ok"))["battery"].level == "ok"


def test_state_bar_greys_vehicle_data_when_the_link_is_lost():
    lost = LinkInfo(connected=False, heartbeat_age_s=3.2, loss_pct=0.0, ever_connected=True)
    c = _chips(source="MAVLink", state=VehicleState(armed=True), link=lost)
    assert c["link"].level == "alarm" and "LOST" in c["link"].text and "3.2 s" in c["link"].text
    assert c["armed"].level == "stale" and c["mode"].level == "stale" and c["rmse"].level == "stale"
    never = LinkInfo(connected=False, heartbeat_age_s=math.inf, loss_pct=0.0, ever_connected=False)
    c = _chips(source="MAVLink", link=never)
    assert c["link"].text == "no heartbeat yet" and "inf" not in c["link"].text
    ok = LinkInfo(connected=True, heartbeat_age_s=0.3, loss_pct=1.0, ever_connected=True, autopilot="PX4")
    c = _chips(source="MAVLink", link=ok)
    assert c["link"].level == "ok" and "0.3 s" in c["link"].text and c["armed"].level == "idle"


def test_rmse_is_the_flight_in_progress_only():
    flying = chips(StationStatus("Simulation", "sim", "empty", VehicleState(armed=True), rmse_m=0.012), "yours")
    down = chips(StationStatus("Simulation", "sim", "empty", VehicleState(armed=False), rmse_m=0.012), "yours")
    assert [c.text for c in flying if c.key == "rmse"] == ["12 mm"]
    assert [c.text for c in down if c.key == "rmse"] == ["–"]


def test_state_bar_html_escapes_what_comes_from_outside():
    items = chips(StationStatus("MAVLink", "<img src=x onerror=alert(1)>", "empty", VehicleState()), "nobody")
    out = bar_html(items, ("LINK LOST <b>",))
    assert "<img" not in out and "&lt;img" in out and "LINK LOST &lt;b&gt;" in out


def test_watch_says_connected_only_after_a_heartbeat_and_reports_silence():
    w = VehicleWatch()
    silent = LinkInfo(False, math.inf, 0.0, False)
    assert w.observe(VehicleState(link_ok=False), silent, 1.0) == []
    events = w.observe(VehicleState(link_ok=False), silent, NO_HEARTBEAT_S + 0.5)
    assert [e.title for e in events] == ["No heartbeat"]
    assert w.observe(VehicleState(link_ok=False), silent, NO_HEARTBEAT_S + 1.0) == []  # said once
    events = w.observe(VehicleState(), LinkInfo(True, 0.1, 0.0, True), NO_HEARTBEAT_S + 2)
    assert [e.title for e in events] == ["Connected"]
    events = w.observe(VehicleState(), LinkInfo(False, 2.5, 0.0, True), 20.0)
    assert [e.title for e in events] == ["Link lost"] and events[0].stops_mission and events[0].sticky
    events = w.observe(VehicleState(), LinkInfo(True, 0.1, 0.0, True), 25.0)
    assert [e.title for e in events] == ["Link restored"]


def test_watch_announces_what_nobody_here_asked_for():
    w = VehicleWatch()
    w.observe(VehicleState(time_s=10.0, armed=True), None, 0.0)
    events = w.observe(VehicleState(time_s=10.5, armed=False), None, 1.0)
    assert [e.title for e in events] == ["Disarmed by the vehicle"] and events[0].stops_mission
    w.expect_armed(True, 2.0)
    assert w.observe(VehicleState(time_s=11.0, armed=True), None, 2.5) == []  # asked for
    events = w.observe(VehicleState(time_s=11.5, armed=True, mode=FlightMode.UNDERACTUATED), None, 3.0)
    assert [e.title for e in events] == ["Mode changed by the vehicle"]
    w.expect_mode(FlightMode.FULLY_ACTUATED, 3.0)
    assert w.observe(VehicleState(time_s=12.0, armed=True), None, 3.5) == []
    w.observe(VehicleState(time_s=15.0, armed=True, position_m=(0.0, 0.0, 1.0)), None, 19.0)
    events = w.observe(VehicleState(time_s=0.2, armed=False), None, 20.0)  # a reboot in the air: clock back, disarmed
    assert [e.title for e in events] == ["Vehicle restarted", "Disarmed by the vehicle"]
    w.observe(VehicleState(time_s=5.0, armed=True), None, 21.0)
    w.expect_restart(30.0)  # a Reset from here is not news
    assert [e.title for e in w.observe(VehicleState(time_s=0.1), None, 30.5)] == []


def test_a_disarm_at_rest_on_the_ground_is_news_and_one_in_the_air_is_the_alarm():
    w = VehicleWatch()
    floor = (0.0, 0.0, 0.146)
    w.observe(VehicleState(time_s=1.0, position_m=floor), None, 1.0)  # standing disarmed: this is the floor
    w.expect_armed(True, 1.5)
    w.observe(VehicleState(time_s=2.0, armed=True, position_m=floor), None, 2.0)
    w.observe(VehicleState(time_s=9.0, armed=True, position_m=(0.3, 0.0, 1.2), velocity_m_s=(0.0, 0.0, -0.4)),
              None, 9.0)
    landed = (0.3, 0.0, 0.16)
    w.observe(VehicleState(time_s=14.0, armed=True, position_m=landed, autopilot_mode="LAND"), None, 14.0)
    events = w.observe(VehicleState(time_s=14.1, position_m=landed), None, 14.1)  # LAND's own disarm
    assert [(e.title, e.color) for e in events] == [("Disarmed on the ground", "green")]
    assert "LAND" in events[0].body and not events[0].stops_mission

    w.expect_armed(True, 20.0)
    w.observe(VehicleState(time_s=20.0, armed=True, position_m=landed), None, 20.0)
    w.observe(VehicleState(time_s=25.0, armed=True, position_m=(0.3, 0.0, 1.0)), None, 25.0)  # hovering at 1 m
    events = w.observe(VehicleState(time_s=25.1, position_m=(0.3, 0.0, 0.99)), None, 25.1)
    assert [(e.title, e.color) for e in events] == [("Disarmed by the vehicle", "red")] and events[0].stops_mission
    # a disarm while still moving on the way down is not "at rest": the alarm too
    w.expect_armed(True, 30.0)
    w.observe(VehicleState(time_s=30.0, armed=True, position_m=landed), None, 30.0)
    w.observe(VehicleState(time_s=31.0, armed=True, position_m=(0.3, 0.0, 0.2), velocity_m_s=(0.0, 0.0, -1.0)),
              None, 31.0)
    assert [e.color for e in w.observe(VehicleState(time_s=31.1, position_m=landed), None, 31.1)] == ["red"]


def test_a_mission_changing_fa_and_ua_is_not_news():
    w = VehicleWatch()
    w.observe(VehicleState(time_s=1.0, armed=True), None, 1.0)
    ua = VehicleState(time_s=1.5, armed=True, mode=FlightMode.UNDERACTUATED)
    assert w.observe(ua, None, 1.5, mission_running=True) == []
    assert [e.title for e in w.observe(VehicleState(time_s=2.0, armed=True), None, 2.0)] == \
        ["Mode changed by the vehicle"]


def test_camera_views_frame_the_drone_or_the_workspace():
    ws = Workspace((-1.6, -1.0, 0.146), (1.6, 1.0, 2.0))
    drone = (-1.2, 0.0, 1.0)
    eye, target = view_pose("Follow", drone, ws, (1.0, 0.0))
    assert target == drone and math.hypot(eye[0] - drone[0], eye[1] - drone[1]) == pytest.approx(FOLLOW_DISTANCE_M)
    assert eye[0] < drone[0] and eye[2] > drone[2]  # behind (chasing +x) and above
    eye, target = view_pose("Top", drone, ws)
    assert eye[2] > 3.0 and abs(eye[0] - target[0]) < 1e-9 and abs(eye[1] - target[1]) < 0.2
    eye, target = view_pose("Side", drone, ws)
    assert eye[1] < ws.min_m[1] and target[0] == pytest.approx(0.0)
    for view in VIEWS:
        view_pose(view, drone, ws)
    with pytest.raises(ValueError, match="unknown 'Orbit'"):
        view_pose("Orbit", drone, ws)


class _Camera:
    def __init__(self) -> None:
        self.up_direction = None

    def on_update(self, _cb) -> None:
        pass


class _Watcher:
    def __init__(self, client_id: int) -> None:
        self.client_id, self.camera = client_id, _Camera()
        self.placed = 0


def test_a_follow_camera_is_sent_only_what_moved(monkeypatch):
    from floatgs.ui import camera
    from floatgs.ui.camera import CameraDirector

    def aim(client, eye_m, target_m) -> None:
        client.placed += 1

    monkeypatch.setattr(camera, "aim_camera", aim)
    ws = Workspace((-1.6, -1.0, 0.146), (1.6, 1.0, 2.0))
    director, watchers = CameraDirector(), [_Watcher(i) for i in range(3)]
    for w in watchers:
        director.add_client(w)
    for _ in range(20):  # at rest: one pose, sent once
        director.update((0.0, 0.0, 0.2), (0.0, 0.0, 0.0), ws)
    assert [w.placed for w in watchers] == [1, 1, 1]
    for k in range(1, 6):  # moving: every update
        director.update((0.01 * k, 0.0, 0.2), (0.0, 0.0, 0.0), ws)
    assert [w.placed for w in watchers] == [6, 6, 6]
    director.set_view(watchers[0], "Top", (0.05, 0.0, 0.2), ws)
    director.set_view(watchers[0], "Follow", (0.05, 0.0, 0.2), ws)  # back in Follow: placed at once
    director.update((0.05, 0.0, 0.2), (0.0, 0.0, 0.0), ws)  # and the others see the same again, harmless
    assert watchers[0].placed == 9 and watchers[1].placed == 7


def test_chase_direction_turns_toward_the_motion_and_holds_when_still():
    d = (1.0, 0.0)
    assert turn_toward(d, (0.0, 0.01, 0.0)) == d
    for _ in range(100):
        d = turn_toward(d, (0.0, 1.0, 0.0))
    assert d[1] > 0.99 and math.hypot(*d) == pytest.approx(1.0)


class _Client:
    def __init__(self) -> None:
        self.client_id = 7
        self.shown: list = []

    def add_notification(self, title, body, auto_close_seconds=None, color=None):
        handle = type("H", (), {})()
        handle.title, handle.body, handle.color, handle.removed = title, body, color, False
        handle.remove = lambda: setattr(handle, "removed", True)
        self.shown.append(handle)
        return handle


def test_one_toast_per_cause_updated_in_place():
    n, client = Notifier(), _Client()
    for i in range(8):
        n.notify(client, "Setpoint clamped", f"tilt {i}", "yellow", 5.0)
    n.notify(client, "Mode", "UA", "blue", 5.0)
    on_screen = [h for h in client.shown if not h.removed]
    assert [h.title for h in on_screen] == ["Setpoint clamped", "Mode"]
    assert on_screen[0].body == "tilt 7"
    n.dismiss(client, "Setpoint clamped")
    assert [h.title for h in client.shown if not h.removed] == ["Mode"]
    n.notify(client, "Link lost", "no heartbeat", "red", None)
    n.notify(client, "Link lost", "no heartbeat", "red", None)  # the same sticky message: not shown again
    assert [h.title for h in client.shown if not h.removed] == ["Mode", "Link lost"]
    assert sum(h.title == "Link lost" for h in client.shown) == 1
    other = _Client()  # another server's client #7 (two stations in one process): its own toasts
    other.client_id = client.client_id
    n.notify(other, "Mode", "UA", "blue", 5.0)
    assert [h.title for h in other.shown] == ["Mode"]
    n.forget(client)
    assert not n.showing(client, "Mode") and n.showing(other, "Mode")


def test_plot_ranges_have_a_minimum_span_and_change_rarely():
    lo, hi = padded_range(np.array([0.01, -0.02, 0.03]), 4.0)
    assert hi - lo >= 4.0 and lo <= -0.02 and hi >= 0.03
    assert padded_range(np.array([0.02, 0.0]), 4.0) == (lo, hi)  # noise does not move it
    lo, hi = padded_range(np.array([-10.0, 25.0]), 4.0)
    assert lo <= -10.0 and hi >= 25.0 and hi - lo < 40.0
    assert padded_range(np.array([np.nan]), 2.0) == (-1.0, 1.0)


@pytest.mark.parametrize("scene_name", ["gap", "curtain", "watering", "obstacles", None])
def test_generic_missions_fit_every_workspace_and_keep_clear(scene_name):
    from floatgs.airframe.geometry import standing_height_m
    from floatgs.airframe.params import load_airframe
    from floatgs.scene import load_scene, obstacle_near_path
    from floatgs.ui.app import scene_workspace
    from floatgs.ui.missions import MISSIONS, SCENE_MISSION, build_mission
    from floatgs.ui.workspace_fit import CLEARANCE_M, sampled_path

    spec = load_scene(scene_name) if scene_name else None
    ws = scene_workspace(spec, standing_height_m(load_airframe()))
    for name in MISSIONS:
        if name == SCENE_MISSION:
            continue
        path = sampled_path(build_mission(name, ws, spec))
        assert np.all(path >= np.asarray(ws.min_m)) and np.all(path <= np.asarray(ws.max_m)), name
        if spec is not None:
            assert obstacle_near_path(spec, path, CLEARANCE_M) is None, name
    if scene_name == "gap":  # the figure-8 once reached x = -1.84 past the -1.6 limit: now it is moved in
        path = sampled_path(build_mission(MISSIONS[0], ws, spec))
        assert path[:, 0].min() >= ws.min_m[0] and path[:, 0].max() < spec.params.wall_x_m


def test_a_mission_too_large_for_the_workspace_is_refused_with_the_reason():
    from floatgs.ui.missions import ATTITUDE_SINE, build_mission
    from floatgs.ui.workspace_fit import straight_path_problem

    with pytest.raises(ValueError, match="height"):
        build_mission(ATTITUDE_SINE, Workspace((-1.0, -1.0, 0.146), (1.0, 1.0, 0.3)))
    from floatgs.scene import load_scene

    gap = load_scene("gap")
    why = straight_path_problem(gap, (-1.2, 0.0, 1.0), (1.2, 0.0, 1.0))
    assert why is not None and "wall" in why
    assert straight_path_problem(gap, (-1.2, 0.0, 1.0), (-1.0, 0.2, 1.2)) is None
    assert straight_path_problem(None, (-1.2, 0.0, 1.0), (1.2, 0.0, 1.0)) is None
    assert straight_path_problem(gap, (-1.2, 0.0, 0.146), (-0.7, 0.0, 0.146)) is None  # over the floor marking


def test_new_contacts_are_the_causes_whose_count_rose():
    from floatgs.ui.pilot_view import new_contacts

    assert new_contacts({}, {"the wall": 3}) == {"the wall": 3}
    assert new_contacts({"the wall": 3}, {"the wall": 3}) == {}  # still touching nothing new
    assert new_contacts({"the wall": 3}, {"the wall": 5, "the pot": 1}) == {"the wall": 2, "the pot": 1}
    assert new_contacts({"the wall": 9}, {"the wall": 2}) == {"the wall": 2}  # reset, then touched again


def test_watch_tells_the_pilot_once_when_the_vehicle_speaks_from_another_address():
    w = VehicleWatch()
    w.observe(VehicleState(), LinkInfo(True, 0.1, 0.0, True, peer="127.0.0.1:5000"), 1.0)
    lost = w.observe(VehicleState(), LinkInfo(False, 2.5, 0.0, True, peer="127.0.0.1:5000"), 4.0)
    assert [e.title for e in lost] == ["Link lost"]
    events = w.observe(VehicleState(), LinkInfo(True, 0.1, 0.0, True, peer="127.0.0.1:6000", peer_changes=1), 5.0)
    assert [e.title for e in events] == ["Link restored", "Vehicle address changed"]
    assert "127.0.0.1:6000" in events[1].body and "signing" in events[1].body
    assert w.observe(VehicleState(), LinkInfo(True, 0.1, 0.0, True, peer="127.0.0.1:6000", peer_changes=1), 6.0) == []
