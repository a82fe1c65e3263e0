"""The ray inspector in a real window under Xvfb, driven with xdotool: Tab, a right click on the image
draws the tree's overlay on the screen but not into the F12 screenshot; flying keeps the overlay on the
same world points; the recording replays the inspection."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from tests.test_panel_window import _pixel_of, grab
from tests.test_window_e2e import SCENE, Session, headless, png, replayed_states

pytestmark = [pytest.mark.window, pytest.mark.slow]
SIZE = (800, 520)
HIT = np.array([0.1, 1.0, 0.2]) * 255  # raytracer.app.inspection.COLOURS["hit"] as the screen shows it


def _marker_near(image: np.ndarray, xy: tuple[float, float], radius: int = 3) -> bool:
    """Whether a hit-point marker (a 9-pixel square of COLOURS["hit"]) covers a pixel near xy."""
    x, y = int(xy[0]), int(xy[1])
    patch = image[max(0, y - radius) : y + radius + 1, max(0, x - radius) : x + radius + 1].astype(float)
    return bool((np.abs(patch - HIT).max(axis=2) < 40).any())


def _hit_point(scene_file, state: dict, pixel: tuple[int, int]) -> np.ndarray:
    """The primary hit of `pixel` at the logged camera, by the float64 reference (independent of the window)."""
    import raytracer
    from raytracer.core.scene import Camera

    scene = raytracer.load_scene(scene_file)
    camera = Camera(tuple(state["position"]), state["yaw"], state["pitch"], scene.camera.fov)
    tree = raytracer.inspect(scene, *pixel, width=SIZE[0], height=SIZE[1], camera=camera, renderer="reference")
    return np.array(tree.root.hit.point)


def test_right_click_draws_the_tree_over_the_window_not_into_screenshots_and_replays(display, tmp_path):
    from raytracer.app.inspection import project
    from raytracer.core.scene import Camera

    (tmp_path / "scene.toml").write_text(SCENE)
    (tmp_path / "shots").mkdir()
    args = ["--scene", "scene.toml", "--width", str(SIZE[0]), "--height", str(SIZE[1]), "--no-reload"]
    args += ["--record", "flight.jsonl", "--screenshot-dir", "shots"]
    s = Session(display, tmp_path, args)
    shots = tmp_path / "shots"

    def screenshot(n: int) -> dict:
        start = s.last()["frame"]
        s.key("F12")
        s.wait(lambda: (shots / f"screenshot-{n:04d}.json").exists(), f"screenshot {n}")
        s.wait_state(lambda st: True, "a frame after the screenshot", start + 1)
        return json.loads((shots / f"screenshot-{n:04d}.json").read_text())

    try:
        s.wait_state(lambda st: st["captured"] and st["samples"] >= 1, "frames to be drawn")
        s.xdotool("windowfocus", "--sync", s.window)
        s.key("p")
        s.wait_state(lambda st: st["paused"], "P to pause the lights")
        s.key("Tab")
        opened = s.wait_state(lambda st: st["panel"] and not st["captured"], "Tab to open the panel")
        time.sleep(0.5)
        before = grab(display, s.window, s)
        target = _pixel_of(tmp_path / "scene.toml", s.last(), ("sphere", 0))
        s.xdotool("mousemove", "--window", s.window, *map(str, target))
        time.sleep(0.3)
        s.xdotool("click", "3")
        inspected = s.wait_state(lambda st: st["inspected"] is not None, "a right click to inspect the pixel")
        assert inspected["inspected"] == list(target)
        assert inspected["selected"] == opened["selected"]  # a right click does not select
        s.xdotool("mousemove", "--window", s.window, "200", "500")  # the cursor off the marker, over the panel
        time.sleep(0.5)
        shown = grab(display, s.window, s)
        shot = screenshot(1)
        s.key("Tab")  # hide the panel, capture the mouse: fly with the overlay on
        s.wait_state(lambda st: not st["panel"] and st["captured"], "Tab to hide the panel")
        s.xdotool("keydown", "d")
        time.sleep(0.4)
        s.xdotool("keyup", "d")
        moved = s.wait_state(lambda st: st["position"] != inspected["position"] and not st["held"], "the camera to fly")
        time.sleep(0.6)
        s.read()
        flown_state = s.last()
        flown = grab(display, s.window, s)
        s.key("Escape", "Escape")
        assert s.proc.wait(60) == 0, s.stderr()
        s.read()
    finally:
        s.close()
    assert "Traceback" not in s.stderr()
    assert moved["position"] == flown_state["position"]

    # on the screen: the overlay changed the image's pixels (right of the panel), with a marker at the click
    image_area = (slice(0, SIZE[1]), slice(400, SIZE[0]))
    assert (np.abs(shown[image_area].astype(int) - before[image_area]).max(axis=2) > 60).sum() > 50
    assert _marker_near(shown, target) and not _marker_near(before, target)
    # the screenshot is the traced image alone, equal to its headless render
    r = headless(*shot["headless"])
    assert r.returncode == 0, r.stderr
    assert np.array_equal(png(shots / shot["image"]), png(shot["headless"][-1]))
    assert not _marker_near(png(shots / shot["image"]), target)
    # flying: the marker follows the world point (projected with the new camera), not the old pixel
    point = _hit_point(tmp_path / "scene.toml", inspected, target)
    fov = 60.0
    camera = Camera(tuple(flown_state["position"]), flown_state["yaw"], flown_state["pitch"], fov)
    now = project(camera, *SIZE, point)
    assert now is not None and abs(now[0] - target[0]) > 15, "the camera did not move the point on the screen"
    assert _marker_near(flown, now) and not _marker_near(flown, target)
    # the recording replays the inspection at the same frames
    replayed = replayed_states(tmp_path)
    assert [(st["frame"], st["inspected"]) for st in replayed] == [(st["frame"], st["inspected"]) for st in s.states]
    assert any(st["inspected"] == list(target) for st in replayed)
