"""DNS rebinding: which `Host` and `Origin` names the ground station answers, with real HTTP requests
and real websocket handshakes (raw sockets, so the Host header is exactly the one under test), with
the token and with `--no-auth`. A page of an attacker's name resolved to 127.0.0.1 sends that name."""

from __future__ import annotations

import base64
import os
import socket

import pytest

from floatgs.ui.app import GroundStation
from floatgs.ui.browser import free_port
from floatgs.ui.commands import vehicle_sources
from floatgs.ui.security import Access, HostNames, host_name

REFUSED = ("127.attacker.example", "127.0.0.1.rebind.evil", "localhost.evil", "evil", "127.1", "[::ffff:127.0.0.1]",
           "localhost.", "", "::1", "<i>evil</i>")


def accepted(port: int) -> tuple[str, ...]:
    return (f"127.0.0.1:{port}", "127.5.6.7", f"[::1]:{port}", f"localhost:{port}", "LOCALHOST", "[::1]")


def exchange(port: int, path: str, host: str, websocket: bool, origin: str | None = None) -> tuple[int, bytes]:
    """(status, body start) of one request to 127.0.0.1:`port` with exactly this `Host`."""
    lines = [f"GET {path} HTTP/1.1", f"Host: {host}", "Connection: " + ("Upgrade" if websocket else "close")]
    if websocket:
        key = base64.b64encode(os.urandom(16)).decode()
        lines += ["Upgrade: websocket", f"Sec-WebSocket-Key: {key}", "Sec-WebSocket-Version: 13"]
    if origin is not None:
        lines.append(f"Origin: {origin}")
    with socket.create_connection(("127.0.0.1", port), timeout=10) as sock:
        sock.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        data = b""
        while b"\r\n\r\n" not in data:
            chunk = sock.recv(65536)
            if not chunk:
                break
            data += chunk
        if not websocket:
            sock.settimeout(2)
            try:
                while len(data) < 4096 and (chunk := sock.recv(65536)):
                    data += chunk
            except TimeoutError:
                pass
    status_line = data.split(b"\r\n", 1)[0]
    assert status_line.startswith(b"HTTP/1.1 "), data[:200]
    return int(status_line.split()[1]), data.partition(b"\r\n\r\n")[2]


@pytest.fixture(scope="module", params=["token", "no-auth"])
def station(request):
    access = Access.create() if request.param == "token" else Access.create(auth=False)
    st = GroundStation(vehicle_sources(tlog_dir=None), port=free_port(), scene="empty", access=access)
    st.start()
    yield st
    st.stop()


def page_path(station) -> str:
    return station.url.removeprefix(station.base_url)


@pytest.mark.parametrize("host", REFUSED)
def test_a_name_that_is_not_this_station_is_refused_on_http_and_websocket(station, host):
    path = page_path(station)
    status, body = exchange(station.port, path, host, websocket=False)
    assert status == 403 and b"not a name of this station" in body, (host, body[:300])
    assert b"<i>" not in body  # the page quotes the Host it refused, escaped
    assert exchange(station.port, path, host, websocket=True, origin=f"http://{host}")[0] == 403, host
    assert exchange(station.port, path, host, websocket=True)[0] == 403, host
    assert not station.server.get_clients()


def test_loopback_literals_and_localhost_are_served(station):
    path = page_path(station)
    for host in accepted(station.port):
        status, body = exchange(station.port, path, host, websocket=False)
        assert status == 200 and b"<script" in body, host
        assert exchange(station.port, path, host, websocket=True, origin=f"http://{host}")[0] == 101, host
        assert exchange(station.port, path, host, websocket=True)[0] == 101, host  # a program: no Origin


@pytest.mark.parametrize("origin", ["http://127.attacker.example:{port}", "http://127.0.0.1.rebind.evil:{port}",
                                    "http://localhost.evil:{port}", "http://evil", "null",
                                    "http://127.0.0.1:{other}", "ftp://127.0.0.1:{port}"])
def test_an_origin_other_than_the_page_is_refused_under_a_good_host(station, origin):
    origin = origin.format(port=station.port, other=station.port + 1)
    host = f"127.0.0.1:{station.port}"
    for websocket in (False, True):
        assert exchange(station.port, page_path(station), host, websocket, origin=origin)[0] == 403, origin


def test_the_bound_name_is_accepted_and_the_rules_are_exact():
    assert host_name("[::1]:8080") == "::1" and host_name("LocalHost:80") == "localhost"
    assert host_name("localhost:") is None and host_name("a:b") is None and host_name("[evil]:1") is None
    assert host_name("host:99999") is None and host_name("[::1]x") is None
    bound = HostNames("groundstation.lan")
    assert bound.accepts("groundstation.lan") and bound.accepts("127.0.0.1") and bound.accepts("localhost")
    assert not bound.accepts("groundstation.lan.evil") and not bound.accepts("192.168.1.5")
    assert bound.describe().endswith("localhost, groundstation.lan")  # what the 403 page lists
    assert HostNames("192.168.1.5").accepts("192.168.1.5") and not HostNames("192.168.1.5").accepts("192.168.1.6")
    anywhere = HostNames("0.0.0.0")  # every address: any IP literal, still no other name
    assert anywhere.accepts("192.168.1.6") and anywhere.accepts("fe80::1") and not anywhere.accepts("evil")
