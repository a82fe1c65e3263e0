"""The interactive application: composes window, camera, scene, renderer and the key table.

Per frame: input -> camera and lights -> uniforms -> draw -> present.  No GL math here.
"""

from __future__ import annotations

from .camera import FlyCamera
from .input_map import MOUSE_SENSITIVITY, MOVE_SPEED, movement
from .renderer import Renderer, RenderTarget, Sampling
from .scene import Scene
from .window import Window

TITLE = "Raytracer"
MAX_SAMPLES = 4096  # progressive refinement stops here; the converged image is shown as it is


class FrameClock:
    """Frame time averaged over about half a second, for the title."""

    def __init__(self, now: float) -> None:
        self.start, self.frames = now, 0

    def tick(self, now: float, samples: int = 1) -> str | None:
        self.frames += 1
        elapsed = now - self.start
        if elapsed < 0.5:
            return None
        ms = 1000.0 * elapsed / self.frames
        self.start, self.frames = now, 0
        return f"{TITLE} - {ms:.1f} ms/frame ({1000.0 / ms:.0f} fps) - {samples} sample{'s' * (samples != 1)}"


class Application:
    def __init__(self, scene: Scene, window: Window, renderer: Renderer, start_time: float = 0.0) -> None:
        self.scene = scene
        self.window = window
        self.renderer = renderer
        self.camera = FlyCamera.from_scene(scene.camera)
        self.start_time = start_time
        self.target: RenderTarget | None = None
        self.frames_drawn = 0
        self.samples = 0  # samples accumulated in the target for the current view
        self._view_state: tuple | None = None

    def process_input(self, dt: float) -> None:
        """Apply this frame's keys and mouse motion to the camera (movement scaled by frame time)."""
        pressed, dx, dy, clicked = self.window.input.take_events()
        for action in pressed:
            if action == "escape":
                if self.window.mouse_captured:
                    self.window.capture_mouse(False)
                else:
                    self.window.request_close()
        if clicked and not self.window.mouse_captured:
            self.window.capture_mouse(True)
        if self.window.mouse_captured:
            self.camera.rotate(dx * MOUSE_SENSITIVITY, -dy * MOUSE_SENSITIVITY)  # screen y grows downwards
        fwd, right, up = movement(self.window.input.held)
        step = MOVE_SPEED * dt
        if fwd or right or up:
            self.camera.move(fwd * step, right * step, up * step)

    def _target_for(self, width: int, height: int) -> RenderTarget:
        if self.target is None or (self.target.width, self.target.height) != (width, height):
            if self.target is not None:
                self.target.delete()
            self.target = RenderTarget(width, height)
        return self.target

    def draw_frame(self, width: int, height: int, time: float) -> None:
        """Trace one more sample into the running mean while nothing moves; any change starts over."""
        lights = self.scene.lights_at(time)
        cam = self.camera
        state = (width, height, tuple(cam.position), cam.yaw, cam.pitch, cam.fov, lights, self.scene)
        if state != self._view_state:
            self._view_state, self.samples = state, 0
        target = self._target_for(width, height)
        if self.samples < MAX_SAMPLES:
            # The first sample goes through pixel centres (the deterministic image), later ones are jittered.
            self.renderer.draw(cam, lights, target, Sampling(self.samples, jitter=self.samples > 0))
            self.samples += 1
        self.renderer.present(target, width, height)
        self.window.swap()
        self.frames_drawn += 1

    def run(self, max_frames: int | None = None) -> None:
        self.window.capture_mouse(True)
        t0 = last = self.window.time()
        clock = FrameClock(t0)
        while not self.window.should_close():
            self.window.poll()
            now = self.window.time()
            self.process_input(now - last)
            last = now
            width, height = self.window.framebuffer_size()
            if width == 0 or height == 0:  # minimised: nothing to draw into
                self.window.wait(0.1)
                continue
            self.draw_frame(width, height, self.start_time + now - t0)
            title = clock.tick(now, self.samples)
            if title:
                self.window.set_title(title)
            if max_frames is not None and self.frames_drawn >= max_frames:
                break

    def close(self) -> None:
        if self.target is not None:
            self.target.delete()
        self.renderer.delete()
        self.window.close()
