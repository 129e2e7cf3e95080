"""Attacks on the web UI from this machine's loopback, with a raw websocket client speaking viser's
protocol: who may connect (token, Origin, Host, framing, share tunnel) and what a client may change
(only `value`, in range, only with control; free-text fields and secrets per client)."""

from __future__ import annotations

import time
import urllib.error
import urllib.request

import pytest
import viser
import websockets.exceptions
import websockets.sync.client
from ui_support import joined_client, send_update
from viser import _messages

from floatgs.ui.app import GroundStation
from floatgs.ui.browser import free_port
from floatgs.ui.commands import vehicle_sources
from floatgs.ui.security import Access, Role
from floatgs.ui.viser_shim import widget_id
from floatgs.ui.wsclient import ViserClient


def wait_until(predicate, timeout_s: float = 10.0) -> bool:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if predicate():
            return True
        time.sleep(0.02)
    return bool(predicate())


class Client:
    """A websocket client the station counts: `update` sends any GUI update, hostile or not."""

    def __init__(self, station, url: str) -> None:
        self.ws, self.client_id = joined_client(station, url)

    def update(self, handle, **updates) -> None:
        send_update(self.ws, handle, **updates)

    def send(self, message: dict) -> None:
        self.ws.send(message)

    def close(self) -> None:
        self.ws.close()


def connect(url: str, origin: str | None = None, **headers: str):
    """A bare websocket handshake to the page at `url` (raises InvalidStatus when refused)."""
    extra = dict(headers, **({"Origin": origin} if origin else {}))
    ws = websockets.sync.client.connect(url.replace("http://", "ws://", 1), open_timeout=10,
                                        subprotocols=[f"viser-v{viser.__version__}"], additional_headers=extra)
    ws.close()


@pytest.fixture(scope="module")
def station():
    st = GroundStation(vehicle_sources(tlog_dir=None), port=free_port(), scene="empty")
    st.start()
    yield st
    st.stop()


@pytest.fixture
def pilot(station):
    """A raw client on the pilot link that holds control."""
    client = Client(station, station.url)
    station.ownership.take(client.client_id)
    yield client
    client.close()
    wait_until(lambda: client.client_id not in station.ownership.clients)


def http_get(url: str, **headers: str):
    try:
        with urllib.request.urlopen(urllib.request.Request(url, headers=headers), timeout=10) as r:
            return r.status, r.headers, r.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.headers, exc.read()


# -- who may connect ---------------------------------------------------------------------------------
def test_the_page_needs_the_token_and_refuses_framing(station):
    token = station.access.pilot_token
    assert station.url == f"{station.base_url}/{token}/" and station.watch_url != station.url
    status, headers, body = http_get(station.base_url + "/")
    assert status == 403 and b"needs its access token" in body and b"<script" not in body
    assert headers["X-Frame-Options"] == "DENY"
    for wrong in ("/" + "x" * 32 + "/", "/?token=" + "x" * 32, "/index.html", f"/x/{token}/"):
        assert http_get(station.base_url + wrong)[0] == 403, wrong
    assert http_get(f"{station.base_url}/?token={token}")[0] == 200  # Jupyter's form redirects to /<token>/
    for url in (station.url, station.watch_url):
        status, headers, body = http_get(url)
        assert status == 200 and b"<script" in body
        assert headers["X-Frame-Options"] == "DENY"
        assert "frame-ancestors 'none'" in headers["Content-Security-Policy"]


def test_websocket_without_token_or_with_a_wrong_one_is_refused(station):
    for url in (station.base_url + "/", station.base_url + "/" + "y" * 32, station.url.rstrip("/") + "x",
                f"{station.base_url}/?token=" + "y" * 32):
        with pytest.raises(websockets.exceptions.InvalidStatus) as info:
            connect(url)
        assert info.value.response.status_code == 403
    connect(station.url, origin=station.base_url)  # the page's own origin passes
    ViserClient(station.base_url + "/", token=station.access.pilot_token).close()  # so does ?token= from a program


def test_websocket_from_a_foreign_origin_is_refused_even_with_the_token(station):
    for origin in ("http://evil.example", "null", f"http://localhost:{station.port + 1}"):
        with pytest.raises(websockets.exceptions.InvalidStatus) as info:
            connect(station.url, origin=origin)
        assert info.value.response.status_code == 403, origin
    assert not station.vehicle.state().armed


def test_a_host_that_is_not_this_machine_is_refused(station):
    """DNS rebinding: a page of evil.example resolved to 127.0.0.1 sends Host: evil.example."""
    assert http_get(station.url, Host=f"evil.example:{station.port}")[0] == 403
    with pytest.raises(websockets.exceptions.InvalidStatus):
        connect(station.url, origin=f"http://evil.example:{station.port}", Host=f"evil.example:{station.port}")


def test_tokens_can_be_fixed_and_are_checked():
    access = Access.create("a-fixed-token-of-enough-length")
    assert access.role_of("a-fixed-token-of-enough-length") is Role.PILOT
    assert access.role_of(access.watch_token) is Role.WATCH
    assert access.role_of("a-fixed-token-of-enough-lengtH") is None and access.role_of(None) is None
    assert Access.create("a-fixed-token-of-enough-length").watch_token == access.watch_token
    with pytest.raises(ValueError, match="--token: a token needs at least 16"):
        Access.create("short")
    with pytest.raises(ValueError, match="may only hold"):
        Access.create("<script>alert(1)</script>")
    assert Access.create(auth=False).role_of(None) is Role.PILOT


def test_share_tunnel_requests_go_nowhere(station, pilot):
    ws = station.server._websock_server
    assert _messages.ShareUrlRequest not in ws._incoming_handlers
    pilot.send({"type": "ShareUrlRequest"})
    assert wait_until(lambda: any(d[1] == "ShareUrlRequest" for d in station.filter.dropped), 5)
    time.sleep(0.3)
    assert station.server._share_tunnel is None


# -- what a client may change --------------------------------------------------------------------------
def test_a_watch_only_link_commands_nothing(station, pilot):
    watcher = Client(station, station.watch_url)
    try:
        panels = station.panels
        assert not station.ownership.may_fly(watcher.client_id)
        watcher.update(panels.take_control, value=True)
        watcher.update(panels.arm, value="Arm")
        watcher.update(panels.mission_panel.mission, value=panels.mission_panel.mission.options[-1])
        assert wait_until(lambda: sum(d[0] == watcher.client_id for d in station.filter.dropped) >= 3, 5)
        assert station.ownership.holder == pilot.client_id
        assert panels.mission_panel.mission.value == panels.mission_panel.mission.options[0]
        assert not station.vehicle.state().armed
    finally:
        watcher.close()


def test_a_watcher_cannot_rewrite_shared_widgets_before_viser_applies_them(station, pilot):
    other = Client(station, station.url)  # a pilot link, but not holding control
    try:
        mission = station.panels.mission_panel.mission
        before = mission.value
        other.update(mission, value=mission.options[-1])
        assert wait_until(lambda: any(d[0] == other.client_id for d in station.filter.dropped), 5)
        time.sleep(0.2)
        assert mission.value == before  # never applied, so never broadcast
    finally:
        other.close()


@pytest.mark.parametrize("updates", [
    {"removed": True}, {"update_cb": []}, {"value": "Arm", "disabled": True}, {"visible": False},
])
def test_only_value_may_change_even_for_the_holder(station, pilot, updates):
    arm = station.panels.arm
    n = len(station.filter.dropped)
    pilot.update(arm, **updates)
    assert wait_until(lambda: len(station.filter.dropped) > n, 5)
    assert "only 'value' may change" in station.filter.dropped[-1][2]
    assert not arm._impl.removed and arm._impl.update_cb and arm.visible and not arm.disabled
    assert not station.vehicle.state().armed


@pytest.mark.parametrize("widget, value", [
    ("z", 1e6), ("z", float("nan")), ("z", "1"), ("z", True),
    ("scene", "/etc/passwd"), ("scene", "/dev/zero"), ("arm", "Launch"), ("trails", "yes"),
])
def test_out_of_range_or_mistyped_values_are_dropped(station, pilot, widget, value):
    panels = station.panels
    handle = {"z": panels.setpoint.pos[2], "scene": panels.mission_panel.scene, "arm": panels.arm,
              "trails": panels.mission_panel.trails}[widget]
    before = handle.value
    n = len(station.filter.dropped)
    pilot.update(handle, value=value)
    assert wait_until(lambda: len(station.filter.dropped) > n, 5)
    assert station.filter.dropped[-1][0] == pilot.client_id
    assert handle.value == before and station.scene_name == "empty"


def test_free_text_fields_are_per_client_and_the_signing_key_never_leaves(station, pilot):
    watcher = Client(station, station.url)
    try:
        secret = "correct-horse-battery-staple-" + "9" * 8
        mine = station.panels.fields.of(pilot.client_id)
        pilot.update(station.panels.source, value="MAVLink")  # shows the connection and signing-key fields
        assert wait_until(lambda: mine.passphrase.visible, 5)
        pilot.update(mine.passphrase, value=secret)
        pilot.update(mine.goto, value="1, 2, 3")
        assert wait_until(lambda: mine.passphrase.value == secret and mine.goto.value == "1, 2, 3", 5)
        theirs = station.panels.fields.of(watcher.client_id)
        assert theirs.passphrase.value == "" and theirs.goto.value != "1, 2, 3"
        # the watcher writes into the pilot's fields: its client-scoped handlers do not know them
        watcher.update(mine.goto, value="9, 9, 9")
        watcher.update(mine.connection, value="udpout:evil.example:14550")
        time.sleep(0.5)
        assert mine.goto.value == "1, 2, 3" and mine.connection.value.startswith("udpin:127.0.0.1")
        widgets = list(watcher.ws.widgets.values())  # the watcher's mirror of the whole GUI it was sent
        assert widgets and not any(secret in str(w.value) + str(w.props) for w in widgets)
        assert not any(w.value == "1, 2, 3" for w in widgets)
    finally:
        watcher.close()
        pilot.update(station.panels.source, value="Simulation")


def test_uploads_only_to_an_upload_button_from_the_holder_and_bounded(station, pilot):
    upload = station.panels.replay_panel.upload
    watcher = Client(station, station.url)
    try:
        def start(client, size: int, parts: int, target=upload, transfer: str = "t1") -> None:
            client.send({"type": "FileTransferStartUpload", "source_component_uuid": widget_id(target),
                         "transfer_uuid": transfer, "filename": "../../etc/x.tlog", "mime_type": "",
                         "part_count": parts,
                         "size_bytes": size})

        n = len(station.filter.dropped)
        start(pilot, 2**40, 2**21)  # 1 TiB
        start(pilot, 10, 5)  # parts that do not add up
        start(pilot, 10, 1, target=station.panels.arm)
        start(watcher, 10, 1, transfer="t2")  # no control
        pilot.send({"type": "FileTransferPart", "source_component_uuid": widget_id(upload), "transfer_uuid": "t9",
                    "part_index": 0, "content": b"x" * 10})  # never started
        expected = ("at most 64 MiB", "do not make", "upload button only", "holds control", "did not start")

        def reasons() -> set[str]:
            whys = [d[2] for d in station.filter.dropped[n:]]
            return {e for e in expected if any(e in w for w in whys)}

        wait_until(lambda: len(reasons()) == len(expected), 10)  # each of the five was dropped, for its reason
        assert reasons() == set(expected)
        assert not station.server.gui._current_file_upload_states
    finally:
        watcher.close()


def _client_button(station, client_id: int, label: str):
    client = station.server.get_clients()[client_id]
    found = [h for h in list(client.gui._gui_input_handle_from_uuid.values()) if h.label == label]
    return found[-1] if found else None


def test_take_control_asks_the_pilot_and_passes_when_nobody_answers(station, pilot):
    other = Client(station, station.url)
    try:
        station.ownership.handover_timeout_s = 1.0
        other.update(station.panels.take_control, value=True)
        assert wait_until(lambda: _client_button(station, pilot.client_id, "Keep control") is not None, 5)
        assert station.ownership.holder == pilot.client_id  # asked, not taken
        assert wait_until(lambda: station.ownership.holder == other.client_id, 10)  # the pilot never answered
        # and back: this time the holder refuses
        pilot.update(station.panels.take_control, value=True)
        assert wait_until(lambda: (b := _client_button(station, other.client_id, "Keep control")) is not None
                          and not b._impl.removed, 5)
        other.update(_client_button(station, other.client_id, "Keep control"), value=True)
        assert wait_until(lambda: station.ownership.request_pending is None, 5)
        time.sleep(1.5)
        assert station.ownership.holder == other.client_id
    finally:
        station.ownership.handover_timeout_s = 15.0
        other.close()


def test_an_arm_whose_client_leaves_mid_command_is_cancelled(station, pilot, monkeypatch):
    vehicle = station.vehicle
    real_arm = vehicle.arm

    def slow_arm():
        time.sleep(1.0)  # a MAVLink arm waits for the vehicle's answer
        return real_arm()

    monkeypatch.setattr(vehicle, "arm", slow_arm)
    pilot.update(station.panels.arm, value="Arm")
    assert wait_until(lambda: _client_button(station, pilot.client_id, "Confirm arm") is not None, 5)
    pilot.update(_client_button(station, pilot.client_id, "Confirm arm"), value=True)
    time.sleep(0.3)
    pilot.close()  # the browser closes while the arm is under way
    time.sleep(2.0)
    assert not vehicle.state().armed and station.ownership.holder is None


# -- the command line ----------------------------------------------------------------------------------
def test_run_server_prints_the_tokenised_links_and_warns_off_loopback(tmp_path):
    import os
    import subprocess
    import sys

    port = free_port()
    token_file = tmp_path / "token"
    proc = subprocess.Popen([sys.executable, "run_server.py", "--port", str(port), "--scene", "empty",
                             "--token-file", str(token_file)], stdout=subprocess.PIPE, text=True,
                            cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    try:
        lines = []
        while not any("watch-only link" in line for line in lines):
            line = proc.stdout.readline()
            assert line, "run_server.py exited early"
            lines.append(line)
        token = token_file.read_text().strip()
        assert oct(token_file.stat().st_mode & 0o777) == "0o600"
        pilot_url = next(line.split()[3] for line in lines if "ground station:" in line)
        assert pilot_url == f"http://127.0.0.1:{port}/{token}/"
        assert http_get(pilot_url)[0] == 200 and http_get(f"http://127.0.0.1:{port}/")[0] == 403
    finally:
        proc.terminate()
        proc.wait(timeout=20)


def test_serve_warns_beyond_loopback_and_without_auth():
    from floatgs.cli import build_parser
    from floatgs.ui.commands import access_from, warnings_for

    args = build_parser().parse_args(["serve"])
    assert warnings_for(args) == [] and access_from(args).auth
    args = build_parser().parse_args(["serve", "--host", "0.0.0.0", "--no-auth"])
    text = " ".join(warnings_for(args))
    assert "reachable from other machines" in text and "NO ACCESS TOKEN" in text and "network" in text
    assert not access_from(args).auth
    args = build_parser().parse_args(["serve", "--token", "a-fixed-token-of-enough-length"])
    assert access_from(args).pilot_token == "a-fixed-token-of-enough-length"


def test_a_short_token_on_the_command_line_is_an_error_naming_it(capsys):
    from floatgs.cli import main

    assert main(["serve", "--token", "abc"]) == 2
    assert "--token: a token needs at least 16 characters" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["/etc/passwd", "/dev/zero", "../scenes/gap.toml", "gap.toml"])
def test_the_station_loads_scenes_by_name_only(station, name):
    with pytest.raises(ValueError, match="scene: unknown scene"):
        station.switch_scene(name)
    assert station.scene_name == "empty"


def test_no_auth_serves_without_a_token_but_still_checks_origin_and_framing():
    st = GroundStation(vehicle_sources(tlog_dir=None), port=free_port(), scene="empty",
                       access=Access.create(auth=False))
    try:
        assert st.url == st.base_url + "/"
        status, headers, _ = http_get(st.url)
        assert status == 200 and headers["X-Frame-Options"] == "DENY"
        connect(st.url, origin=st.base_url)
        with pytest.raises(websockets.exceptions.InvalidStatus):
            connect(st.url, origin="http://evil.example")
    finally:
        st.stop()


def test_scene_clicks_only_from_the_holder_and_only_with_a_finite_ray(station, pilot):
    plan = station.panels.plan_panel
    pilot.update(plan.place, value=True)  # the plan editor listens for clicks on the floor
    assert wait_until(lambda: plan.place.value is True, 5)
    click = {"type": "ScenePointerMessage", "event_type": "click", "ray_origin": (0.0, 0.0, 3.0),
             "ray_direction": (0.3, 0.0, -1.0), "screen_pos": ((0.5, 0.5),), "modifier": None}
    watcher, other = Client(station, station.watch_url), Client(station, station.url)
    try:
        dropped = len(station.filter.dropped)
        watcher.send(click)
        other.send(click)  # a pilot link that does not hold control
        pilot.send({**click, "ray_direction": (float("nan"), 0.0, -1.0)})
        pilot.send({**click, "event_type": "rect-select"})
        assert wait_until(lambda: len(station.filter.dropped) >= dropped + 4, 5)
        assert plan.waypoints == []
        pilot.send(click)
        assert wait_until(lambda: len(plan.waypoints) == 1, 5)
        x, y, z = plan.waypoints[0]
        assert abs(x - 0.9) < 1e-6 and abs(y) < 1e-6 and z == plan.height.value  # 3 m down the ray: the floor
    finally:
        watcher.close()
        other.close()
        pilot.update(plan.edit, value="Clear")
        pilot.update(plan.place, value=False)
        wait_until(lambda: plan.waypoints == [] and plan.place.value is False, 5)
