"""The notebook viewer without a kernel or a browser: its handlers fed synthetic jupyter_rfb events, its
frames against raytracer.render and the PNG writer's curve, its inspector against raytracer.inspect,
the GPU's 8-bit pass against the float64 sRGB curve, and what it does with bad input, closing and
20 create/close cycles.  The real browser: tests/test_notebook_browser.py."""

from __future__ import annotations

import io
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage

import raytracer
from raytracer.app.input_map import MOUSE_SENSITIVITY, MOVE_SPEED
from raytracer.core.fly_camera import FlyCamera
from raytracer.core.image_io import to_srgb8
from raytracer.errors import SceneError, UserError
from raytracer.notebook.controls import MAX_STEP_S, WHEEL_STEP, Controls, key_action, orbit, orbit_pivot

ROOT = Path(__file__).resolve().parent.parent
DEFAULT = ROOT / "scenes" / "default.toml"
W, H = 64, 40


def resize(w: int = W, h: int = H, ratio: float = 1.0) -> dict:
    return {"type": "resize", "width": w / ratio, "height": h / ratio, "pwidth": w, "pheight": h, "ratio": ratio}


def key(kind: str, name: str, *mods: str) -> dict:
    return {"type": kind, "key": name, "modifiers": mods}


def pointer(kind: str, x: float, y: float, button: int = 1, *mods: str) -> dict:
    return {"type": kind, "x": x, "y": y, "button": button, "buttons": (button,), "modifiers": mods}


class Clock:
    """A clock the test advances (the viewer integrates motion from elapsed time)."""

    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


# ---- controls: no GL


def test_browser_keys_map_onto_the_window_key_table():
    assert [key_action(k) for k in ("w", "W", "a", "s", "d", " ", "Shift")] == [
        "forward",
        "forward",
        "left",
        "back",
        "right",
        "up",
        "down",
    ]
    assert key_action("=") == key_action("+") == "faster" and key_action("-") == "slower"
    assert key_action("r") == "reset" and key_action("p") == "pause" and key_action("2") == "view:normals"
    assert key_action("ArrowUp") is None and key_action(None) is None


def test_held_keys_move_by_speed_times_elapsed_time_along_the_view():
    c = Controls()
    cam = FlyCamera(np.array([1.0, 2.0, 3.0]), yaw=-60.0)
    assert c.handle(key("key_down", "w"))
    c.handle(key("key_down", "w"))  # a second key_down while held is no new press
    assert c.input.held == {"forward"} and c.input.pressed == ["forward"]
    assert c.apply_motion(cam, 0.2, MOVE_SPEED, np.zeros(3))
    y = math.radians(-60.0)  # horizontal forward: (cos yaw, 0, sin yaw)
    expected = np.array([1.0, 2.0, 3.0]) + MOVE_SPEED * 0.2 * np.array([math.cos(y), 0.0, math.sin(y)])
    np.testing.assert_allclose(cam.position, expected, rtol=0, atol=1e-12)
    c.handle(key("key_down", " "))
    c.handle(key("key_up", "W", "Shift"))  # released with Shift down: the same key
    before = cam.position.copy()
    c.apply_motion(cam, 10.0, MOVE_SPEED, np.zeros(3))  # a stall moves by at most MAX_STEP_S
    np.testing.assert_allclose(cam.position - before, [0.0, MOVE_SPEED * MAX_STEP_S, 0.0], atol=1e-12)
    c.handle(key("key_up", " "))
    assert not c.moving and not c.apply_motion(cam, 0.5, MOVE_SPEED, np.zeros(3))


def test_a_drag_looks_around_by_the_window_mouse_sensitivity():
    c = Controls()
    cam = FlyCamera(np.zeros(3), yaw=-90.0, pitch=0.0)
    assert not c.handle(pointer("pointer_move", 5, 5))  # no button down: no drag
    c.handle(pointer("pointer_down", 10, 10))
    c.handle(pointer("pointer_move", 30, 16))
    c.handle(pointer("pointer_move", 40, 16))
    assert c.moving
    c.apply_motion(cam, 0.0, MOVE_SPEED, np.zeros(3))
    assert cam.yaw == pytest.approx(-90.0 + 30 * MOUSE_SENSITIVITY)
    assert cam.pitch == pytest.approx(-6 * MOUSE_SENSITIVITY)  # down the screen looks down
    np.testing.assert_array_equal(cam.position, np.zeros(3))
    c.handle(pointer("pointer_up", 40, 16))
    assert not c.moving


def test_orbit_keeps_the_pivot_at_its_distance_straight_ahead():
    cam = FlyCamera(np.array([0.0, 1.6, 6.0]), yaw=-90.0, pitch=-8.0)
    pivot = orbit_pivot(cam, np.array([0.0, 1.0, 0.0]))
    d = np.linalg.norm(pivot - cam.position)
    orbit(cam, pivot, 35.0, -20.0)
    assert np.linalg.norm(pivot - cam.position) == pytest.approx(d, rel=1e-12)
    to_pivot = (pivot - cam.position) / d
    assert float(to_pivot @ cam.forward()) == pytest.approx(1.0, abs=1e-12)
    assert cam.yaw == pytest.approx(-55.0) and cam.pitch == pytest.approx(-28.0)
    c = Controls(orbit=True)  # through the handlers: the pivot is fixed at the drag's start
    cam2 = FlyCamera(np.array([0.0, 1.6, 6.0]), yaw=-90.0, pitch=-8.0)
    start = orbit_pivot(cam2, np.array([0.0, 1.0, 0.0]))
    c.handle(pointer("pointer_down", 0, 0))
    for x in (10, 20, 30):
        c.handle(pointer("pointer_move", x, 0))
        c.apply_motion(cam2, 0.0, MOVE_SPEED, np.array([0.0, 1.0, 0.0]))
    assert np.linalg.norm(start - cam2.position) == pytest.approx(np.linalg.norm(start - [0.0, 1.6, 6.0]))
    assert cam2.yaw == pytest.approx(-90.0 - 30 * MOUSE_SENSITIVITY)


def test_wheel_notches_change_the_speed_level_within_the_window_limits():
    c = Controls()
    c.handle({"type": "wheel", "x": 0, "y": 0, "dx": 0, "dy": -WHEEL_STEP / 2})
    assert c.speed_level == 0  # half a notch waits for the rest
    c.handle({"type": "wheel", "x": 0, "y": 0, "dx": 0, "dy": -WHEEL_STEP / 2})
    assert c.speed_level == 1  # scrolled up: faster
    c.handle({"type": "wheel", "x": 0, "y": 0, "dx": 0, "dy": 30 * WHEEL_STEP})
    assert c.speed_level == -5


def test_right_click_and_shift_click_inspect_and_a_double_click_resets():
    c = Controls()
    c.handle(pointer("pointer_down", 12, 7, 2))
    assert c.inspect_at == (12, 7) and c.pointer is None
    c.inspect_at = None
    c.handle(key("key_down", "Shift"))
    assert c.input.held == {"down"}
    c.handle(pointer("pointer_down", 3, 4, 1, "Shift"))
    assert c.inspect_at == (3, 4) and c.pointer is None and c.input.held == set()  # not a drag, not a move
    assert c.handle({"type": "double_click", "x": 1, "y": 1}) and c.reset
    c.handle(key("key_down", "a"))
    c.handle({"type": "focus_out"})  # its key_up will never come
    assert c.input.held == set()


def test_resize_takes_physical_pixels():
    c = Controls()
    c.handle(resize(160, 100, ratio=2.0))
    assert c.size == (160, 100) and c.ratio == 2.0


def test_events_with_missing_or_non_finite_numbers_are_ignored_not_raised():
    # handle_event must never raise into jupyter_rfb (it would print a traceback under the cell)
    c = Controls()
    c.handle(resize(160, 100, ratio=2.0))
    c.handle(pointer("pointer_down", 10, 10))
    nan = float("nan")
    bad = [
        {"type": "pointer_down", "x": None, "y": 1, "button": 2},
        {"type": "pointer_down", "x": nan, "y": 3, "button": 2},
        {"type": "pointer_move", "x": "7", "y": 3},
        {"type": "pointer_move", "x": float("inf"), "y": 3},
        {"type": "wheel", "dy": None},
        {"type": "wheel", "dy": nan},
        {"type": "resize", "width": None, "height": None, "ratio": 1},
        {"type": "resize", "width": 80, "height": 50, "ratio": nan},
    ]
    for event in bad:
        c.handle(event)
    assert c.inspect_at is None and c.size == (160, 100) and c.ratio == 2.0 and c.speed_level == 0
    assert (c.pointer.x, c.pointer.y) == (10, 10) and c.input.mouse_dx == 0 and c.input.mouse_dy == 0


# ---- static images: no GL


def test_image_repr_png_holds_the_png_writers_pixels(tmp_path):
    rng = np.random.default_rng(3)
    img = rng.uniform(-0.2, 1.3, (5, 7, 3)).astype(np.float32)
    im = raytracer.Image(img)
    png = np.asarray(PILImage.open(io.BytesIO(im._repr_png_())))
    raytracer.save_image(img, tmp_path / "a.png")
    np.testing.assert_array_equal(png, np.asarray(PILImage.open(tmp_path / "a.png")))
    with pytest.raises(UserError, match="Image: img: must be an \\(H, W, 3\\) array"):
        raytracer.Image(np.zeros((4, 4)))
    with pytest.raises(UserError, match="floats"):
        raytracer.Image(np.zeros((4, 4, 3), np.uint8))


def test_the_missing_extra_is_one_line_naming_what_to_install():
    code = (
        "import sys; sys.modules['jupyter_rfb'] = None\n"
        "try:\n    from raytracer.notebook import Viewer\nexcept ImportError as e:\n"
        "    print(type(e).__name__); print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    name, line, *rest = out.stdout.splitlines()
    assert name == "MissingExtraError" and not rest
    assert "jupyter_rfb" in line and "pip install 'raytracer[notebook]'" in line


# ---- the GPU's 8-bit pass


@pytest.mark.gl
def test_the_gpu_srgb8_pass_equals_the_png_writers_curve(gl):
    from OpenGL import GL

    from raytracer.gpu.objects import FullscreenQuad, RenderTarget
    from raytracer.gpu.presenter import Presenter
    from raytracer.gpu.srgb8 import Srgb8Pass

    # each 8-bit code's own value (IEC 61966-2-1's decoding of k/255), a ramp, out-of-range values, the toe
    code = np.arange(256) / 255.0
    decoded = np.where(code <= 0.04045, code / 12.92, ((code + 0.055) / 1.055) ** 2.4)
    extra = [-1.0, -0.0, 2.0, 50.0, 0.0031308, 0.002, 1e-5]
    linear = np.concatenate([decoded, np.linspace(0.0, 1.0, 777), extra])
    h, w = 8, len(linear) // 8 + 1
    pixels = np.zeros((h, w, 4), np.float32)
    flat = pixels.reshape(-1, 4)
    flat[: len(linear), 0] = linear
    flat[: len(linear), 1] = linear[::-1]
    flat[: len(linear), 2] = 0.5
    quad = FullscreenQuad()
    target = RenderTarget(w, h)
    presenter = Presenter(quad)
    encoder = Srgb8Pass(presenter)
    try:
        GL.glBindTexture(GL.GL_TEXTURE_2D, target.texture)
        GL.glTexSubImage2D(GL.GL_TEXTURE_2D, 0, 0, 0, w, h, GL.GL_RGBA, GL.GL_FLOAT, pixels[::-1].copy())
        got = encoder.encode(target)
    finally:
        encoder.delete()
        presenter.delete()
        target.delete()
        quad.delete()
    want = to_srgb8(pixels[..., :3].astype(np.float64))
    diff = np.abs(got.astype(int) - want.astype(int))
    assert got.shape == (h, w, 3) and got.dtype == np.uint8
    assert diff.max() <= 1, "the GPU's curve is the PNG writer's up to float32 rounding"
    assert (diff == 0).mean() > 0.98
    assert len(np.unique(got[..., 0])) == 256  # the ramp reaches every code


# ---- the viewer: GL, no kernel, no browser


@pytest.fixture
def viewer():
    from raytracer.notebook import Viewer

    made = []

    def make(scene=DEFAULT, **kw):
        v = Viewer(scene, width=W, height=H, **kw)
        v._clock = Clock()
        v.handle_event(resize())
        made.append(v)
        return v

    yield make
    for v in made:
        v.close()


@pytest.mark.gl
def test_a_still_frame_is_raytracer_render_at_the_viewers_camera_and_refines_losslessly(viewer):
    v = viewer()
    first = v.get_frame()
    assert first.shape == (H, W, 3) and first.dtype == np.uint8 and v.quality == 100  # PNG
    want = raytracer.to_srgb8(raytracer.render(v.scene, camera=v.camera, width=W, height=H))
    assert np.abs(first.astype(int) - want.astype(int)).max() <= 1
    assert v.progressive.samples == 1
    v.get_frame()
    assert v.progressive.samples == 2 and v._rfb_draw_requested  # still refining: it asks for the next


@pytest.mark.gl
def test_held_w_moves_the_camera_and_frames_shrink_while_moving(viewer):
    v = viewer()
    v.get_frame()
    v.progressive.motion_frame_ms = 1e-6  # any measured frame is over budget: the governor goes coarse
    v.get_frame()
    start = np.array(v.camera.position)
    v.handle_event(key("key_down", "w"))
    for _ in range(4):
        v._clock.t += 0.05
        frame = v.get_frame()
    moved = np.array(v.camera.position) - start
    np.testing.assert_allclose(moved, [0.0, 0.0, -MOVE_SPEED * 0.2], atol=1e-9)  # yaw -90: forward is -z
    assert frame.shape[0] < H and frame.shape[1] < W and v.quality < 100  # reduced, JPEG
    v.handle_event(key("key_up", "w"))
    v._clock.t += 0.05
    still = v.get_frame()
    assert still.shape == (H, W, 3) and v.quality == 100
    assert np.array(v.camera.position) == pytest.approx(start + moved)


@pytest.mark.gl
def test_a_held_key_keeps_asking_for_frames_from_a_kernel_timer(viewer):
    import asyncio
    import time

    v = viewer()
    asked = []
    v.request_draw = lambda: asked.append(time.monotonic())  # the browser sends no repeats: the timer asks

    async def hold() -> tuple[int, int]:
        v.handle_event(key("key_down", "w"))
        await asyncio.sleep(0.3)
        held = len(asked)
        v.handle_event(key("key_up", "w"))
        await asyncio.sleep(0.2)
        return held, len(asked)

    held, after = asyncio.run(hold())
    assert held >= 5, asked  # the key_down's request and about 9 ticks at 30 Hz
    assert after - held == 1, asked  # the key_up's request; then the timer stops


@pytest.mark.gl
def test_the_browser_closing_the_model_releases_the_viewer(viewer):
    v = viewer()
    v.get_frame()
    v._rfb_handle_msg(v, {"type": "close"}, [])  # what jupyter_rfb's JS sends when the model goes
    assert v.closed and v._renderer is None and v.get_frame() is None


@pytest.mark.gl
def test_a_drag_that_pauses_draws_nothing_until_the_pointer_moves_or_lifts(viewer):
    v = viewer()
    v.get_frame()
    v.progressive.motion_frame_ms = 1e-6
    v.get_frame()
    v.handle_event(pointer("pointer_down", 10, 10))
    v.handle_event(pointer("pointer_move", 20, 10))
    v._clock.t += 0.05
    moving = v.get_frame()
    assert moving.shape[0] < H  # reduced while it turns
    frames = v.frames
    v._clock.t += 0.05
    assert v.get_frame() is None and v.frames == frames  # held still: no full-size sample blocks the kernel
    v.handle_event(pointer("pointer_up", 20, 10))
    assert v.get_frame().shape == (H, W, 3) and v.quality == 100


@pytest.mark.gl
def test_right_click_inspects_the_pixel_under_the_cursor_as_raytracer_inspect(viewer):
    v = viewer()
    v.get_frame()
    v.handle_event(resize(W, H, ratio=2.0))  # logical px x ratio = the image's pixel
    v.handle_event(pointer("pointer_down", W / 4, H / 4, 2))
    tree = v.inspected
    assert tree is not None and tree.pixel == (W // 2, H // 2) and tree.root.hit.object == "sphere[0]"
    want = raytracer.inspect(v.scene, W // 2, H // 2, camera=v.camera, width=W, height=H, renderer="reference")
    got = tree.to_dict()
    assert got.pop("gpu_radiance") is not None
    assert got == {k: val for k, val in want.to_dict().items() if k != "gpu_radiance"}
    assert v.selection.kind == "sphere" and v.selection.index == 0  # the material widgets show it
    v.handle_event(pointer("pointer_down", 2, 2, 1, "Shift"))  # the sky at the top left
    assert v.inspected.pixel == (4, 4) and v.inspected.root.hit is None
    with pytest.raises(UserError, match="outside the 64x40 image"):
        v.inspect(W, 0)


@pytest.mark.gl
def test_keys_and_double_click_act_as_in_the_window(viewer):
    v = viewer()
    v.get_frame()
    v.handle_event(key("key_down", "="))
    assert v.speed_level == 1 and v.move_speed == 2 * MOVE_SPEED
    v.handle_event(key("key_down", "p"))
    assert v.paused is False and v.panel.paused.value is False  # the checkbox follows the key
    v.handle_event(key("key_down", "3"))
    assert v.view == "id" and v.panel.view.value == "id"  # the window's view keys
    assert "speed 6 units/s" in v.panel.speed.value
    v.handle_event(key("key_down", "d"))
    v._clock.t += 0.1
    v.get_frame()
    assert v.camera.position != raytracer.load_scene(DEFAULT).camera.position
    v.handle_event(key("key_up", "d"))
    v.handle_event({"type": "double_click", "x": 3, "y": 3})
    assert v.camera == raytracer.load_scene(DEFAULT).camera


@pytest.mark.gl
def test_edits_go_through_the_scene_rules_and_the_panel_widgets_drive_the_viewer(viewer):
    v = viewer()
    before = v.get_frame()
    with pytest.raises(SceneError, match=r"sphere\[0\]\.radius"):
        v.edit("sphere[0].radius", -1.0)
    assert v.scene.spheres[0].radius == 1.0
    v.edit("sphere[0].color", [0.1, 0.9, 0.1])
    assert v.scene.spheres[0].color == (0.1, 0.9, 0.1)
    after = v.get_frame()
    centre = (H // 2, W // 2)
    assert after[centre][1] > after[centre][0] and before[centre][0] > before[centre][1]  # red -> green
    p = v.panel
    p.bounces.value = 1
    assert v.scene.render.max_bounces == 1
    p.view.value = "normals"
    assert v.view == "normals"
    p.paused.value = False
    assert not v.paused
    reflect = dict(p._rows)["sphere[0].reflectivity"]
    reflect.value = 0.5
    assert v.scene.spheres[0].reflectivity == 0.5
    colour = dict(p._rows)["sphere[0].color"]
    v.edit("sphere[0].color", (0.2, 0.3, 0.4))  # an edit from code shows in the widget, and is not re-edited
    assert colour.value == "#334c66" and v.scene.spheres[0].color == (0.2, 0.3, 0.4)
    bundle = v._repr_mimebundle_()
    data = bundle[0] if isinstance(bundle, tuple) else bundle
    assert data["application/vnd.jupyter.widget-view+json"]["model_id"] == p.box.model_id


@pytest.mark.gl
def test_a_refused_material_widget_edit_snaps_back_to_the_scenes_value(viewer):
    # scenes/textured.toml's teapot is an open mesh: the scene's rules refuse it any transparency
    v = viewer(ROOT / "scenes" / "textured.toml")
    v.inspect(W // 2, H // 2)
    assert (v.selection.kind, v.selection.index) == ("mesh", 0)
    slider = dict(v.panel._rows)["mesh[0].transparency"]
    slider.value = 0.5
    assert v.scene.meshes[0].transparency == 0.0 and "must be closed" in v.error  # refused, and says why
    assert slider.value == 0.0, "the widget shows a transparency the scene does not have"
    assert "must be closed" in v.panel.status.value  # the reason stays shown after the snap back


@pytest.mark.gl
def test_on_colab_the_viewer_enables_the_custom_widget_manager(viewer, monkeypatch):
    import types

    enabled = []
    output = types.ModuleType("google.colab.output")
    output.enable_custom_widget_manager = lambda: enabled.append(True)
    output._widgets = types.SimpleNamespace(_installed_url="https://colab.example/manager.js")
    monkeypatch.setitem(sys.modules, "google.colab.output", output)  # what anywidget looks for
    from anywidget import _util

    _util.enable_custom_widget_manager_once.cache_clear()
    v = viewer()
    data, metadata = v._repr_mimebundle_()
    assert enabled and data["application/vnd.jupyter.widget-view+json"]["model_id"] == v.panel.box.model_id
    manager = metadata["application/vnd.jupyter.widget-view+json"]["colab"]["custom_widget_manager"]
    assert manager == {"url": "https://colab.example/manager.js"}
    _util.enable_custom_widget_manager_once.cache_clear()


@pytest.mark.gl
def test_exposure_and_tone_map_reach_the_presenter(viewer):
    v = viewer()
    plain = v.get_frame()
    assert v.panel.exposure is not None and v.panel.tone_map is not None
    v.panel.exposure.value = 1.0  # one stop: twice the radiance, then the clamp and the sRGB curve
    brighter = v.frame()
    linear = raytracer.render(v.scene, camera=v.camera, width=W, height=H)
    assert np.abs(plain.astype(int) - raytracer.to_srgb8(linear).astype(int)).max() <= 1
    assert np.abs(brighter.astype(int) - raytracer.to_srgb8(2.0 * linear).astype(int)).max() <= 1
    v.panel.tone_map.value = "reinhard"
    assert v.tone_map == "reinhard" and not np.array_equal(v.frame(), brighter)


@pytest.mark.gl
def test_save_png_writes_the_current_image(viewer, tmp_path):
    v = viewer()
    frame = v.get_frame()
    v.save_png(tmp_path / "v.png")
    saved = np.asarray(PILImage.open(tmp_path / "v.png"))
    assert saved.shape == frame.shape and np.abs(saved.astype(int) - frame.astype(int)).max() <= 1
    with pytest.raises(UserError, match=r"\.png"):
        v.save_png(tmp_path / "v.jpg")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.png"]


@pytest.mark.gl
def test_a_bad_scene_raises_scene_error_and_a_bad_argument_names_the_viewer(tmp_path):
    from raytracer.notebook import Viewer

    with pytest.raises(SceneError, match="nope.toml"):
        Viewer(tmp_path / "nope.toml", width=W, height=H)
    with pytest.raises(UserError, match="^Viewer: width: "):
        Viewer(DEFAULT, width=0, height=H)
    with pytest.raises(UserError, match="^Viewer: view: must be one of shaded"):
        Viewer(DEFAULT, width=W, height=H, view="x-ray")
    with pytest.raises(UserError, match="^Viewer: path: must be a file path"):
        Viewer(42, width=W, height=H)
    bad = tmp_path / "bad.toml"
    bad.write_text("[[sphere]]\nposition = [0, 0, 0]\nradius = -2\n")
    with pytest.raises(SceneError, match="radius"):
        Viewer(bad, width=W, height=H)


@pytest.mark.gl
def test_a_viewer_that_fails_half_way_releases_its_context(monkeypatch):
    from raytracer.gl.egl import _display_users
    from raytracer.notebook import Viewer, panel

    users = dict(_display_users)

    def broken(self, viewer):
        raise RuntimeError("the widgets failed")

    monkeypatch.setattr(panel.ViewerPanel, "__init__", broken)
    with pytest.raises(RuntimeError, match="widgets failed"):
        Viewer(DEFAULT, width=W, height=H)
    assert dict(_display_users) == users


@pytest.mark.gl
def test_events_for_a_closed_viewer_are_ignored(viewer):
    v = viewer()
    v.get_frame()
    v.close()
    assert v.closed
    for event in (resize(32, 20), key("key_down", "w"), pointer("pointer_down", 5, 5, 2), {"type": "double_click"}):
        v.handle_event(event)  # no GL call, no error, no effect
    assert v.controls.input.held == set() and v.controls.size == (W, H) and not v.controls.reset
    assert v.get_frame() is None and v.inspect(1, 1) is None and v.inspected is None
    v._rfb_handle_msg(v, {"type": "pointer_down", "x": 1, "y": 1, "button": 2, "buttons": [2], "modifiers": []}, [])
    v.close()  # twice is fine
    with pytest.raises(UserError, match="closed"):
        v.frame()


@pytest.mark.gl
def test_a_still_frame_reaches_the_browser_as_png_through_jupyter_rfb(viewer):
    v = viewer()
    sent = []
    v.send = lambda msg, buffers=None: sent.append((msg, buffers))
    v._has_visible_views = True
    v._rfb_handle_msg(v, resize(), [])  # the browser's message path
    v._rfb_maybe_draw()
    (msg, buffers), *_ = sent
    assert msg["type"] == "framebufferdata" and msg["mimetype"] == "image/png"
    png = np.asarray(PILImage.open(io.BytesIO(buffers[0])))
    np.testing.assert_array_equal(png[..., :3], v._last_frame)
    # a shift-click as the browser sends it (JSON lists), through jupyter_rfb's own message handler
    click = {"type": "pointer_down", "x": W / 2, "y": H / 2, "button": 1, "buttons": [1], "modifiers": ["Shift"]}
    v._rfb_handle_msg(v, click, [])
    assert v.inspected is not None and v.inspected.root.hit.object == "sphere[0]"
    v._rfb_handle_msg(v, {"type": "key_down", "key": "w", "modifiers": []}, [])
    v._clock.t += 0.1
    v._rfb_maybe_draw()
    assert sent[-1][0]["mimetype"] == "image/jpeg" and v.camera.position[2] < 6.0  # moving: JPEG


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


def _live_gl_objects(limit: int = 256) -> int:
    """Names of textures, framebuffers, buffers, vertex arrays, programs and shaders alive in the current context."""
    from OpenGL import GL

    checks = (GL.glIsTexture, GL.glIsFramebuffer, GL.glIsBuffer, GL.glIsVertexArray, GL.glIsProgram, GL.glIsShader)
    return sum(bool(check(i)) for check in checks for i in range(1, limit))


@pytest.mark.gl
@pytest.mark.slow
def test_twenty_create_close_cycles_leak_no_gl_objects_widgets_or_memory():
    from ipywidgets.widgets.widget import _instances  # every open widget (ipywidgets' registry)

    from raytracer.gl.egl import _display_users
    from raytracer.notebook import Viewer

    users, widgets = dict(_display_users), len(_instances)
    rss = []
    for cycle in range(20):
        v = Viewer(DEFAULT, width=W, height=H)
        v.handle_event(resize())
        for _ in range(2):
            v.get_frame()
        v.handle_event(pointer("pointer_down", W / 2, H / 2, 2))
        if cycle in (0, 19):
            v._renderer.frame_renderer()
            alive = _live_gl_objects()
            v._free_gl()
            v._renderer._gpu.delete()
            assert alive > 0 and _live_gl_objects() == 0, f"{_live_gl_objects()} GL objects outlive close"
            v._renderer._gpu = None
        v.close()
        assert v._renderer is None
        rss.append(_rss_mb())
        assert len(_instances) == widgets, "a closed viewer left widgets (Layout, Style, Output) registered"
    assert dict(_display_users) == users, "a viewer's EGL display stayed initialised"
    growth = rss[-1] - rss[4]
    assert growth < 8.0, f"RSS grew {growth:.1f} MB over 15 create/close cycles: {[round(r, 1) for r in rss]}"
