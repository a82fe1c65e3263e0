"""The control panel in a real window under Xvfb, driven with xdotool: open it, drag a slider, see
the image change, save the edited scene and render it headless to the same image; the panel is on
the screen but never in a screenshot; the recorded panel edits replay to the same images."""

from __future__ import annotations

import json
import subprocess
import time

import numpy as np
import pytest

from tests.test_window_e2e import SCENE, Session, headless, png, replayed_states

pytestmark = [pytest.mark.window, pytest.mark.slow]
SIZE = (800, 520)
# Where the panel's widgets are (screen pixels; Dear ImGui's default font and style, raytracer/window/panel.py)
REFLECTIVITY_ROW = 401  # sphere 0's reflectivity slider, from x = 8 to 253
SAVE_AS = (274, 179)


def grab(display: str, window: str, s: Session) -> np.ndarray:
    """What the screen shows of the window (ffmpeg's x11grab, the binary imageio-ffmpeg ships)."""
    import imageio_ffmpeg

    geometry = dict(line.split("=") for line in s.xdotool("getwindowgeometry", "--shell", window).splitlines())
    out = s.folder / "grab.png"
    subprocess.run(
        [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-loglevel",
            "error",
            "-f",
            "x11grab",
            "-video_size",
            f"{geometry['WIDTH']}x{geometry['HEIGHT']}",
            "-i",
            f"{display}+{geometry['X']},{geometry['Y']}",
            "-frames:v",
            "1",
            "-y",
            str(out),
        ],
        check=True,
        timeout=60,
    )
    return png(out)


def _pixel_of(scene_file, state: dict, wanted: tuple[str, int]) -> tuple[int, int]:
    """A pixel right of the panel where the reference's primary ray hits `wanted` (the middle one)."""
    from raytracer.app.picking import pick
    from raytracer.core.loader import load_scene
    from raytracer.core.scene import Camera

    scene = load_scene(scene_file)
    camera = Camera(tuple(state["position"]), state["yaw"], state["pitch"], scene.camera.fov)
    hits = [
        (x, y)
        for y in range(0, SIZE[1], 8)
        for x in range(400, SIZE[0], 8)
        if pick(scene, camera, *SIZE, x, y) == wanted
    ]
    assert hits, f"{wanted} is not in view"
    return hits[len(hits) // 2]


def test_panel_edits_show_save_render_headless_and_replay(display, tmp_path):
    (tmp_path / "scene.toml").write_text(SCENE)
    (tmp_path / "shots").mkdir()
    args = [
        "--scene",
        "scene.toml",
        "--width",
        str(SIZE[0]),
        "--height",
        str(SIZE[1]),
        "--no-reload",
        "--record",
        "flight.jsonl",
        "--screenshot-dir",
        "shots",
    ]
    s = Session(display, tmp_path, args)
    shots = tmp_path / "shots"

    def screenshot(n: int) -> dict:
        start = s.last()["frame"]
        s.key("F12")
        s.wait(
            lambda: (shots / f"screenshot-{n:04d}.json").exists() and (shots / f"screenshot-{n:04d}.png").exists(),
            f"screenshot {n}",
        )
        s.wait_state(lambda st: True, "a frame after the screenshot", start + 1)
        return json.loads((shots / f"screenshot-{n:04d}.json").read_text())

    try:
        s.wait_state(lambda st: st["captured"] and st["samples"] >= 1, "frames to be drawn")
        s.xdotool("windowfocus", "--sync", s.window)
        s.key("p")  # still lights: the image refines, and each screenshot is a fixed state
        s.wait_state(lambda st: st["paused"], "P to pause the lights")
        s.key("Tab")
        s.wait_state(lambda st: st["panel"] and not st["captured"], "Tab to open the panel and release the mouse")
        time.sleep(0.5)
        before = screenshot(1)
        on_screen = grab(display, s.window, s)
        s.xdotool("mousemove", "--window", s.window, "20", str(REFLECTIVITY_ROW))
        time.sleep(0.3)
        s.xdotool("mousedown", "1")
        for x in range(40, 201, 20):  # drag the slider to the right
            s.xdotool("mousemove", "--window", s.window, str(x), str(REFLECTIVITY_ROW))
            time.sleep(0.1)
        s.xdotool("mouseup", "1")
        edited = s.wait_state(lambda st: st["edited"], "the drag to edit the scene")
        s.wait_state(lambda st: st["samples"] >= 2, "the edited scene refining", edited["frame"])
        after = screenshot(2)
        s.xdotool("mousemove", "--window", s.window, *map(str, SAVE_AS))
        time.sleep(0.3)
        s.xdotool("click", "1")
        saved = tmp_path / "scene-edited.toml"
        s.wait(lambda: saved.exists(), "Save as to write scene-edited.toml")
        target = _pixel_of(tmp_path / "scene.toml", s.last(), ("sphere", 2))
        s.xdotool("mousemove", "--window", s.window, *map(str, target))
        time.sleep(0.3)
        s.xdotool("click", "1")
        s.wait_state(lambda st: st["selected"] == "sphere[2]", "a click on the mirror sphere to select it")
        s.key("Escape")
        s.wait_state(lambda st: not st["panel"] and not st["captured"], "Esc to hide the panel, the mouse free")
        s.key("Escape")
        assert s.proc.wait(60) == 0, s.stderr()
        s.read()
    finally:
        s.close()
    assert "Traceback" not in s.stderr()

    one, two = png(shots / "screenshot-0001.png"), png(shots / "screenshot-0002.png")
    assert one.shape == (SIZE[1], SIZE[0], 3) and not np.array_equal(one, two), "the drag changed the image"
    assert "scene" not in before and after["scene"] == "screenshot-0002.toml"
    # the panel is on the screen, over the left of the image; the screenshot is the traced image alone
    panel_area = (slice(40, 480), slice(10, 370))
    assert np.abs(on_screen[panel_area].astype(int) - one[panel_area]).mean() > 20
    for side in (before, after):
        r = headless(*side["headless"])
        assert r.returncode == 0, r.stderr
        assert np.array_equal(png(shots / side["image"]), png(side["headless"][-1])), side["image"]

    from raytracer.core.loader import load_scene

    edited_scene = load_scene(saved)
    assert 0.3 < edited_scene.spheres[0].reflectivity < 1.0 and edited_scene == load_scene(
        shots / "screenshot-0002.toml"
    )
    args = list(after["headless"])
    args[args.index("--scene") + 1] = str(saved)
    args[-1] = str(tmp_path / "from-saved.png")
    assert headless(*args).returncode == 0
    assert np.array_equal(png(tmp_path / "from-saved.png"), two), "the saved scene renders the window's image"

    replayed = replayed_states(tmp_path)
    assert [(st["position"], st["yaw"], st["samples"], st["edited"]) for st in replayed] == [
        (st["position"], st["yaw"], st["samples"], st["edited"]) for st in s.states
    ]
    for name in ("screenshot-0001.png", "screenshot-0002.png"):
        assert np.array_equal(png(tmp_path / "replayed" / name), png(shots / name)), f"replayed {name}"
