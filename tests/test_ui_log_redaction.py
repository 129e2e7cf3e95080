"""No token in any log line: every record the server makes, at DEBUG (websockets then prints each
request line and header), during refused and accepted requests that carry the pilot token, the watch
token and wrong ones, is captured; no token appears in any of them, tracebacks included."""

from __future__ import annotations

import logging
import urllib.error
import urllib.request

import pytest
import viser
import websockets.exceptions
import websockets.sync.client

from floatgs.ui import log_redaction
from floatgs.ui.app import GroundStation
from floatgs.ui.browser import free_port
from floatgs.ui.commands import vehicle_sources
from floatgs.ui.wsclient import ViserClient


def status_of(url: str, **headers: str) -> int:
    try:
        with urllib.request.urlopen(urllib.request.Request(url, headers=headers), timeout=10) as r:
            return r.status
    except urllib.error.HTTPError as exc:
        return exc.code


def handshake(url: str, **headers: str) -> int:
    try:
        ws = websockets.sync.client.connect(url.replace("http://", "ws://", 1), open_timeout=10,
                                            subprotocols=[f"viser-v{viser.__version__}"], additional_headers=headers)
    except websockets.exceptions.InvalidStatus as exc:
        return exc.response.status_code
    ws.close()
    return 101


def test_no_token_reaches_a_log_line(caplog):
    caplog.set_level(logging.DEBUG)
    station = GroundStation(vehicle_sources(tlog_dir=None), port=free_port(), scene="empty")
    station.start()
    pilot, watch = station.access.pilot_token, station.access.watch_token
    near = pilot[:-2] + ("xy" if not pilot.endswith("xy") else "zw")  # a typo of the pilot token
    base = station.base_url
    try:
        assert status_of(f"{base}/{near}/") == 403  # refused: a wrong token in the path
        assert status_of(f"{base}/?token={near}") == 403  # ... in the query
        assert status_of(station.url, Host="127.attacker.example") == 403  # refused with the right token
        assert status_of(f"{base}/{pilot}/", Origin="http://evil.example") == 403
        assert handshake(station.url, Origin="http://evil.example") == 403
        assert handshake(f"{base}/{near}/") == 403
        assert status_of(station.url) == 200 and status_of(station.watch_url) == 200  # accepted
        assert status_of(f"{base}/?token={pilot}") == 200  # redirected to /<token>/
        assert handshake(station.url, Origin=base) == 101
        ViserClient(base + "/", token=pilot).close()  # a program's ?token=
        logging.getLogger("floatgs.ui").error("a traceback naming %s", "the link", exc_info=ValueError(station.url))
    finally:
        station.stop()
    lines = [caplog.handler.format(r) for r in caplog.records]
    assert any("refused /<token>/: wrong token" in line for line in lines)
    assert any("< GET /<token>/ HTTP/1.1" in line for line in lines)  # websockets' debug lines were made
    assert any("ValueError: http://127.0.0.1" in line for line in lines)
    for token in (pilot, watch, near):
        assert token not in caplog.text
        assert not [line for line in lines if token in line]


@pytest.mark.parametrize("line, shown", [
    ("GET /{t}/index.html?token={t}", "GET /<token>/index.html?token=<token>"),
    ("see http://127.0.0.1:8080/{w}/ now", "see http://127.0.0.1:8080/<token>/ now"),
    ("token={other}&x=1", "token=<token>&x=1"),
])
def test_redaction_hides_known_and_token_shaped_parts(line, shown):
    redaction = log_redaction.TokenRedaction(["pilot-token-of-enough-length", "watch-token-of-enough-length"])
    text = line.format(t="pilot-token-of-enough-length", w="watch-token-of-enough-length", other="anything")
    assert redaction.redact(text) == shown
