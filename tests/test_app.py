"""Application logic with a fake window and renderer: input handling, minimise, the frame path."""

from __future__ import annotations

import numpy as np
import pytest

from raytracer.app import Application, FrameClock
from raytracer.input_map import MOUSE_SENSITIVITY, MOVE_SPEED
from raytracer.scene_loader import parse_scene
from raytracer.window import InputState


class FakeWindow:
    def __init__(self, sizes):
        self.input = InputState()
        self.mouse_captured = False
        self.sizes = list(sizes)
        self.closed = False
        self.clock = 0.0
        self.swaps = 0
        self.waits = 0
        self.titles = []

    def capture_mouse(self, captured):
        self.mouse_captured = captured

    def request_close(self):
        self.closed = True

    def should_close(self):
        return self.closed or not self.sizes

    def poll(self):
        pass

    def wait(self, seconds):
        self.waits += 1

    def time(self):
        self.clock += 0.01
        return self.clock

    def framebuffer_size(self):
        return self.sizes.pop(0)

    def swap(self):
        self.swaps += 1

    def set_title(self, title):
        self.titles.append(title)


class FakeRenderer:
    def __init__(self):
        self.draws = []
        self.samplings = []

    def draw(self, camera, lights, target, sampling=None):
        self.draws.append((target.width, target.height, lights))
        self.samplings.append(sampling)

    def present(self, target, width, height):
        pass


class FakeTarget:
    def __init__(self, width, height):
        self.width, self.height = width, height

    def delete(self):
        pass


@pytest.fixture
def app(monkeypatch):
    import raytracer.app as app_module

    monkeypatch.setattr(app_module, "RenderTarget", FakeTarget)
    scene = parse_scene({"camera": {"position": [0, 1, 5]}, "light": [{"position": [1, 2, 3], "orbit_speed": 90}]})

    def make(sizes=((64, 32),) * 3):
        return Application(scene, FakeWindow(sizes), FakeRenderer())

    return make


def test_escape_releases_then_quits(app):
    a = app()
    a.window.capture_mouse(True)
    a.window.input.pressed.append("escape")
    a.process_input(0.016)
    assert not a.window.mouse_captured and not a.window.closed
    a.window.input.clicked = True
    a.process_input(0.016)
    assert a.window.mouse_captured, "a click captures the mouse again"
    a.window.input.pressed += ["escape", "escape"]
    a.process_input(0.016)
    assert a.window.closed


def test_movement_is_scaled_by_frame_time(app):
    a = app()
    a.window.input.held = {"forward", "up"}
    a.process_input(0.5)
    assert np.allclose(a.camera.position, [0, 1 + 0.5 * MOVE_SPEED, 5 - 0.5 * MOVE_SPEED])


def test_mouse_turns_only_while_captured(app):
    a = app()
    a.window.input.mouse_dx, a.window.input.mouse_dy = 50.0, 20.0
    a.process_input(0.0)
    assert (a.camera.yaw, a.camera.pitch) == (-90.0, 0.0)
    a.window.capture_mouse(True)
    a.window.input.mouse_dx, a.window.input.mouse_dy = 50.0, 20.0
    a.process_input(0.0)
    assert a.camera.yaw == pytest.approx(-90.0 + 50 * MOUSE_SENSITIVITY)
    assert a.camera.pitch == pytest.approx(-20 * MOUSE_SENSITIVITY), "moving the mouse down looks down"


def test_minimised_window_draws_nothing_and_resize_follows_framebuffer(app):
    a = app(sizes=[(64, 32), (0, 0), (0, 0), (100, 50)])
    a.run()
    assert [(w, h) for w, h, _ in a.renderer.draws] == [(64, 32), (100, 50)]
    assert a.window.waits == 2 and a.window.swaps == 2


def test_lights_rotate_with_time(app):
    a = app()
    a.run(max_frames=2)
    (_, _, l0), (_, _, l1) = a.renderer.draws
    assert l0 != l1


def test_frame_clock_title():
    c = FrameClock(0.0)
    assert all(c.tick(0.1 * k) is None for k in range(1, 5))
    assert c.tick(0.5, 12) == "Raytracer - 100.0 ms/frame (10 fps) - 12 samples"


def test_progressive_refinement_accumulates_while_still_and_restarts_on_change(app):
    a = app()
    a.scene = a.scene.__class__(**{**a.scene.__dict__, "lights": ()})  # nothing orbits
    for _ in range(3):
        a.draw_frame(64, 32, 0.0)
    assert [s.index for s in a.renderer.samplings] == [0, 1, 2]
    assert [s.jitter for s in a.renderer.samplings] == [False, True, True]
    a.camera.move(0.1, 0.0, 0.0)
    a.draw_frame(64, 32, 0.0)
    a.draw_frame(64, 32, 0.0)
    a.draw_frame(80, 32, 0.0)  # a resize restarts too
    assert [s.index for s in a.renderer.samplings[3:]] == [0, 1, 0]
    assert a.samples == 1


def test_orbiting_lights_restart_the_mean_every_frame(app):
    a = app()
    a.draw_frame(64, 32, 0.0)
    a.draw_frame(64, 32, 0.1)
    assert [s.index for s in a.renderer.samplings] == [0, 0]
