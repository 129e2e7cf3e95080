"""The 3-D view's wheel zooms towards the point under the cursor (camera-controls' dollyToCursor, set
by the page script `floatgs.ui.viser_shim.ZOOM_TO_CURSOR_JS`): the camera's look-at point moves
towards the cursor's side of the view, as the browser's own camera controls report it."""

from __future__ import annotations

import shutil
import time

import numpy as np
import pytest

pytest.importorskip("playwright.sync_api", reason="the browser tests need the Python playwright package")
if shutil.which("chromium") is None and not __import__("os").path.exists("/usr/bin/chromium"):
    pytest.skip("the browser tests need Debian's chromium (.ci/run installs it)", allow_module_level=True)

from ui_support import browser_station_fixtures  # noqa: E402

from floatgs.ui.viser_shim import CLIENT_CAMERA_CONTROLS  # noqa: E402

station, browser, page = browser_station_fixtures("empty")

# The camera as the page's controls hold it: eye, look-at, and the ray from the eye through a point of
# the view given in normalised device coordinates (−1..1, y up).
JS_CAMERA = f"""(ndc) => {{
  const c = {CLIENT_CAMERA_CONTROLS};
  const V = c.camera.position.constructor;
  const eye = c.getPosition(new V()), look = c.getTarget(new V());
  const q = new V(ndc[0], ndc[1], 0.5).unproject(c.camera);
  return {{eye: [eye.x, eye.y, eye.z], look: [look.x, look.y, look.z], ray: [q.x - eye.x, q.y - eye.y, q.z - eye.z]}};
}}"""


def test_the_wheel_zooms_towards_the_cursor(page, station):
    page.get_by_role("button", name="Free", exact=True).click()  # no view of ours moves the camera meanwhile
    page.wait_for_function(f"() => {CLIENT_CAMERA_CONTROLS}?.dollyToCursor === true", timeout=10000)
    time.sleep(1.5)  # the Free view's framing has settled
    box = page.locator("canvas").first.bounding_box()
    fx, fy = 0.25, 0.35  # the cursor: left of and above the view's centre
    ndc = [2.0 * fx - 1.0, 1.0 - 2.0 * fy]
    before = page.evaluate(JS_CAMERA, ndc)
    page.mouse.move(box["x"] + fx * box["width"], box["y"] + fy * box["height"])
    for _ in range(3):
        page.mouse.wheel(0, -200)  # towards the scene
        time.sleep(0.3)
    time.sleep(1.5)
    after = page.evaluate(JS_CAMERA, ndc)
    eye, look, ray = (np.asarray(before[k]) for k in ("eye", "look", "ray"))
    forward = (look - eye) / np.linalg.norm(look - eye)
    aside = ray - (ray @ forward) * forward  # the cursor's direction across the view
    aside /= np.linalg.norm(aside)
    look_after, eye_after = np.asarray(after["look"]), np.asarray(after["eye"])
    moved = look_after - look
    assert np.linalg.norm(look_after - eye_after) < np.linalg.norm(look - eye)  # zoomed in
    assert moved @ aside > 0.05 * np.linalg.norm(look - eye), (moved, aside)  # the look-at went the cursor's way
