"""The interactive application: composes window, camera, scene, renderer and the key table.

Per frame: input -> camera and lights -> uniforms -> draw -> present.  No GL math here.

Where a frame's time step and input come from is a frame source (raytracer/recording.py): the
live window, a recorder wrapped around it, or a replay, in the window or headless; the frame
logic is the same for all, so a replay reproduces the camera states of the recorded run exactly.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from . import screenshot
from .camera import FlyCamera
from .errors import UserError, one_line
from .gl_objects import RenderTarget
from .gl_program import ShaderCompileError
from .image_io import write_image
from .input_map import MOUSE_SENSITIVITY, MOVE_SPEED, SPEED_LEVELS, SPEED_STEP, help_text, movement
from .recording import Frame, LiveFrames
from .renderer import GpuRenderer
from .sampling import Sampling
from .scene import Scene
from .window import Window

TITLE = "Raytracer"
MAX_SAMPLES = 4096  # progressive refinement stops here; the converged image is shown as it is
# Non-finite pixels are counted on a read-back of the float target: once per NAN_CHECK_INTERVAL
# seconds, on every screenshot and on every frame a replay writes; never every frame (a read-back
# of a 1200x800 float target costs milliseconds).  A NaN in any sample stays in the running mean.
NAN_CHECK_INTERVAL = 1.0
MOTION_FRAME_MS = 25.0  # while the view moves, render at 1/s of the size so a frame takes about this long
MAX_MOTION_SCALE = 8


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


@dataclass
class AppOptions:
    max_samples: int = MAX_SAMPLES
    seed: int = 0  # of the Monte Carlo samples (sample 0 is unjittered, later ones jittered)
    view: str = "shaded"  # the renderer's view at the start
    screenshot_dir: Path = Path(".")
    headless_flags: tuple[str, ...] = ()  # main.py flags that make a headless render draw what this draws
    log_state: TextIO | None = None  # one JSON line per frame goes here
    present: bool = True  # False: headless, nothing is shown
    output_dir: Path | None = None  # write frame-NNNNNN.png of every `every`-th frame here
    video: Any = None  # video.VideoWriter: every `every`-th frame goes into it too (--video)
    every: int = 1
    nan_check_interval: float = NAN_CHECK_INTERVAL
    motion_frame_ms: float | None = None  # live window: reduced resolution while moving (None: never)


def count_nonfinite(image: np.ndarray) -> int:
    """Pixels with a NaN or an infinity in any channel (1 ms for 1200x800 when there are none)."""
    finite = np.isfinite(image)
    if finite.all():
        return 0
    return int(image.size // image.shape[-1] - np.count_nonzero(finite.all(axis=-1)))


def _title_line(e: Exception) -> str:
    """One line for the title: the first line of a driver log that names an error, else the first."""
    lines = [line.strip() for line in str(e).splitlines() if line.strip()] or [type(e).__name__]
    return one_line(next((line for line in lines[1:] if "error" in line.lower()), lines[0]), 200)


class Application:
    def __init__(
        self,
        scene: Scene,
        window: Window,
        renderer: GpuRenderer,
        start_time: float = 0.0,
        *,
        options: AppOptions | None = None,
        frames=None,
        input=None,
        reloader=None,
    ) -> None:
        self.scene = scene
        self.window = window
        self.renderer = renderer
        self.options = options or AppOptions()
        self.frames = frames if frames is not None else LiveFrames(window)
        self.input = input if input is not None else window.input
        self.reloader = reloader  # hot_reload.Reloader, or None
        self.camera = FlyCamera.from_scene(scene.camera)
        self.start_time = start_time
        self.light_time = start_time  # advances with the frame times unless paused
        self.clock = 0.0  # seconds since the start: the sum of the frame times
        self.view = self.options.view
        self.paused = False
        self.speed_level = 0
        self.target: RenderTarget | None = None
        self.frame_index = 0  # every frame, minimised ones too (a record's line number - 2)
        self.frames_drawn = 0
        self.samples = 0  # samples accumulated in the target for the current view
        self._view_state: tuple | None = None
        self._generation = 0  # bumped when the renderer is replaced (shader reload)
        self.errors: dict[str, str] = {}  # 'scene' / 'shaders' -> the failed reload's title line
        self.nonfinite = 0  # NaN/Inf pixels found, summed over all checks
        self.nan_checks = 0
        self._next_nan_check = 0.0
        self._screenshot_wanted = False
        self.screenshots: list[Path] = []
        self._title = TITLE
        self.motion_scale = 1  # 1/s resolution for frames drawn while the view moves
        self._last_scale = 1  # the scale the previous frame was drawn at
        self._motion_target: RenderTarget | None = None
        self._drawn: RenderTarget | None = None  # what this frame drew into (the motion target or the full one)
        self.render_size = (0, 0)  # the size this frame was traced at (reduced while moving; 0 x 0: not drawn)

    # ---- input -------------------------------------------------------------------------------

    @property
    def move_speed(self) -> float:
        return MOVE_SPEED * SPEED_STEP**self.speed_level

    def _escape(self) -> None:
        if self.window.mouse_captured:
            self.window.capture_mouse(False)
        else:
            self.window.request_close()

    def _pause(self) -> None:
        self.paused = not self.paused

    def _reset(self) -> None:
        self.camera = FlyCamera.from_scene(self.scene.camera)

    def _faster(self) -> None:
        self.speed_level = min(SPEED_LEVELS, self.speed_level + 1)

    def _slower(self) -> None:
        self.speed_level = max(-SPEED_LEVELS, self.speed_level - 1)

    def _fullscreen(self) -> None:
        self.window.toggle_fullscreen()

    def _screenshot(self) -> None:
        self._screenshot_wanted = True  # taken once this frame is drawn

    def _help(self) -> None:
        print(f"keys in the window:\n{help_text()}", file=sys.stderr, flush=True)

    _ACTIONS = {
        "escape": _escape, "pause": _pause, "reset": _reset, "faster": _faster, "slower": _slower,
        "fullscreen": _fullscreen, "screenshot": _screenshot, "help": _help,
    }  # fmt: skip

    def process_input(self, dt: float) -> None:
        """Apply this frame's keys and mouse motion to the camera (movement scaled by frame time)."""
        pressed, dx, dy, clicked = self.input.take_events()
        for action in pressed:
            handler = self._ACTIONS.get(action)
            if handler is not None:
                handler(self)
            elif action.startswith("view:"):
                self.set_view(action[5:])
        if clicked and not self.window.mouse_captured:
            self.window.capture_mouse(True)
        if self.window.mouse_captured:
            self.camera.rotate(dx * MOUSE_SENSITIVITY, -dy * MOUSE_SENSITIVITY)  # screen y grows downwards
        fwd, right, up = movement(self.input.held)
        step = self.move_speed * dt
        if fwd or right or up:
            self.camera.move(fwd * step, right * step, up * step)

    def set_view(self, view: str) -> None:
        """Switch the debug view; a view whose program does not compile leaves the current one."""
        if view == self.view:
            return
        try:
            self.renderer.set_view(view)
        except (ShaderCompileError, UserError) as e:
            self.renderer.set_view(self.view)  # the current view's program is cached
            self._failed("shaders", e, f"view {view} does not compile, staying in view {self.view}")
            return
        self.view = view

    # ---- hot reload --------------------------------------------------------------------------

    def reload_scene(self, load) -> None:
        """Load the scene again; a broken file keeps the last good scene.  The camera jumps only
        when the file's [camera] changed."""
        old = self.scene
        try:
            scene = load()
            self.renderer.set_scene(scene)
        except (UserError, ShaderCompileError) as e:
            if getattr(self.renderer, "scene", old) is not old:
                self.renderer.set_scene(old)  # its program is cached: nothing compiles
            self._failed("scene", e, "scene edit not applied, keeping the last good scene")
            return
        if scene.camera != old.camera:
            self.camera = FlyCamera.from_scene(scene.camera)
        self.scene = scene
        self._recovered("scene", f"scene reloaded: {scene.source}")

    def reload_shaders(self, make_renderer) -> None:
        """Compile the shaders again into a new renderer; a broken edit keeps the current one."""
        renderer = None
        try:
            renderer = make_renderer(self.scene, self.view)
            if self.target is not None and self.options.present:
                # present.frag compiles on first use: do it now, not half-way through a frame
                renderer.present(self.target, self.target.width, self.target.height)
        except (ShaderCompileError, UserError) as e:
            if renderer is not None:
                renderer.delete()
            self._failed("shaders", e, "shader edit not applied, keeping the last good shaders")
            return
        self.renderer.delete()
        self.renderer = renderer
        self._generation += 1
        self._recovered("shaders", "shaders reloaded")

    def _failed(self, what: str, e: Exception, doing: str) -> None:
        self.errors[what] = _title_line(e)
        text = str(e) if isinstance(e, ShaderCompileError) else one_line(str(e))  # a driver log keeps its lines
        print(f"error: {doing}: {text}", file=sys.stderr, flush=True)
        self.window.set_title(self._decorate(self._title))

    def _recovered(self, what: str, message: str) -> None:
        self.errors.pop(what, None)
        print(message, file=sys.stderr, flush=True)
        self.window.set_title(self._decorate(self._title))

    # ---- frames ------------------------------------------------------------------------------

    def _target_for(self, width: int, height: int) -> RenderTarget:
        if self.target is None or (self.target.width, self.target.height) != (width, height):
            if self.target is not None:
                self.target.delete()
            self.target = RenderTarget(width, height)
        return self.target

    def _adapt_motion_scale(self, dt: float) -> None:
        """From the last frame's time, the scale at which a moving frame takes about MOTION_FRAME_MS:
        the cost of a full-size frame is about dt * s^2 when it was drawn at 1/s of the size."""
        target = self.options.motion_frame_ms
        if target is None or dt <= 0.0:
            return
        full_ms = 1000.0 * dt * self._last_scale**2
        self.motion_scale = min(MAX_MOTION_SCALE, max(1, math.ceil(math.sqrt(full_ms / target))))

    def _motion_target_for(self, width: int, height: int) -> RenderTarget:
        size = (max(1, width // self.motion_scale), max(1, height // self.motion_scale))
        t = self._motion_target
        if t is None or (t.width, t.height) != size:
            if t is not None:
                t.delete()
            t = self._motion_target = RenderTarget(*size)
        return t

    def draw_frame(self, width: int, height: int, time: float, present_size: tuple[int, int] | None = None) -> None:
        """Trace one more sample into the running mean while nothing moves; any change starts over.
        While the view moves in the live window, frames are drawn at reduced resolution (docs/performance.md).
        Shown at `present_size` (default: the drawn size) unless the application is headless."""
        lights = self.scene.lights_at(time)
        cam = self.camera
        camera = (width, height, tuple(cam.position), cam.yaw, cam.pitch, cam.fov)
        state = (camera, lights, self.scene, self.view, self._generation)  # anything that changes the image
        changed = state != self._view_state
        camera_moved = self._view_state is None or camera != self._view_state[0]  # not just the lights
        if changed:
            self._view_state, self.samples = state, 0
        reduced = (camera_moved and self.options.motion_frame_ms is not None and self.motion_scale > 1
                   and not self._screenshot_wanted)  # fmt: skip
        self._last_scale = self.motion_scale if reduced else 1
        if reduced:
            small = self._drawn = self._motion_target_for(width, height)
            self.renderer.draw(cam, lights, small, Sampling(0, seed=self.options.seed))
            self._present(small, width, height, present_size)
            self.frames_drawn += 1
            return
        target = self._drawn = self._target_for(width, height)
        if self.samples < self.options.max_samples:
            # The first sample goes through pixel centres (the deterministic image), later ones are jittered.
            sampling = Sampling(self.samples, seed=self.options.seed, jitter=self.samples > 0)
            self.renderer.draw(cam, lights, target, sampling)
            self.samples += 1
        self._present(target, width, height, present_size)
        self.frames_drawn += 1

    def _present(self, target: RenderTarget, width: int, height: int, present_size) -> None:
        if self.options.present:
            pw, ph = present_size or (width, height)
            if pw and ph:
                self.renderer.present(target, pw, ph)
                self.window.swap()

    def _check(self, image: np.ndarray) -> int:
        bad = count_nonfinite(image)
        self.nan_checks += 1
        self._next_nan_check = self.clock + self.options.nan_check_interval
        if bad:
            self.nonfinite += bad
            print(f"warning: frame {self.frame_index}: {bad} pixels are NaN or Inf (view {self.view}, "
                  f"{self.samples} samples)", file=sys.stderr, flush=True)  # fmt: skip
        return bad

    def state(self) -> dict:
        """The camera state of this frame, as --log-state and the screenshot sidecars write it."""
        cam = self.camera
        return {
            "frame": self.frame_index, "time": self.clock, "position": [float(c) for c in cam.position],
            "yaw": cam.yaw, "pitch": cam.pitch, "fov": cam.fov, "light_time": self.light_time, "view": self.view,
            "samples": self.samples, "seed": self.options.seed,
        }  # fmt: skip

    def _after_draw(self) -> None:
        target = self._drawn
        image = None
        if self._screenshot_wanted:
            self._screenshot_wanted = False
            image = target.read()
            state = {**self.state(), "width": target.width, "height": target.height}
            state["nonfinite_pixels"] = self._check(image)
            try:
                path = screenshot.save(self.options.screenshot_dir, image, state, self.options.headless_flags)
            except UserError as e:
                print(f"error: {one_line(str(e))}", file=sys.stderr, flush=True)
            else:
                self.screenshots.append(path)
                print(f"saved {path}", file=sys.stderr, flush=True)
        out, video = self.options.output_dir, self.options.video
        if (out is not None or video is not None) and self.frame_index % self.options.every == 0:
            if image is None:
                image = target.read()
                self._check(image)
            if out is not None:
                write_image(out / f"frame-{self.frame_index:06d}.png", image)
            if video is not None:
                video.write(image)
        elif image is None and self.clock >= self._next_nan_check:
            self._check(target.read())

    def _log(self, frame: Frame) -> None:
        cam = self.camera
        line = {
            "time": self.clock, "position": [float(c) for c in cam.position], "yaw": cam.yaw, "pitch": cam.pitch,
            "fps": round(1.0 / frame.dt, 1) if frame.dt > 0 else None, "frame": self.frame_index, "dt": frame.dt,
            "size": list(frame.size), "render_size": list(self.render_size), "samples": self.samples, "view": self.view, "light_time": self.light_time,
            "paused": self.paused, "speed": self.move_speed, "captured": self.window.mouse_captured,
            "held": sorted(self.input.held), "nonfinite": self.nonfinite, "nan_checks": self.nan_checks,
        }  # fmt: skip
        self.options.log_state.write(json.dumps(line) + "\n")
        self.options.log_state.flush()

    def step(self, frame: Frame) -> bool:
        """One frame: input, clocks, hot reload, draw (unless minimised); True if it drew."""
        self._adapt_motion_scale(frame.dt)
        self.process_input(frame.dt)
        self.clock += frame.dt
        if not self.paused:
            self.light_time += frame.dt
        if self.reloader is not None:
            self.reloader.poll(self, self.clock)
        width, height = frame.size
        drew = bool(width and height)
        self.render_size = (0, 0)
        if drew:
            self.draw_frame(width, height, self.light_time, frame.present_size)
            self.render_size = (self._drawn.width, self._drawn.height)
            self._after_draw()
            if self.samples >= self.options.max_samples and self.options.present:
                self.window.wait(1.0 / 60.0)  # converged: idle until input instead of spinning
        else:  # minimised: nothing to draw into
            self.window.wait(0.1)
        if self.options.log_state is not None:
            self._log(frame)
        self.frame_index += 1
        return drew

    def _decorate(self, title: str) -> str:
        if self.errors:
            return f"{TITLE} - error: {next(iter(self.errors.values()))}"
        parts = [title]
        if self.view != "shaded":
            parts.append(f"view {self.view}")
        if self.paused:
            parts.append("lights paused")
        if self.speed_level:
            parts.append(f"speed x{SPEED_STEP**self.speed_level:g}")
        if self._last_scale > 1 and self._drawn is not None:
            parts.append(f"moving: drawn at {self._drawn.width}x{self._drawn.height}")
        return " - ".join(parts)

    def run(self, max_frames: int | None = None) -> None:
        self.window.capture_mouse(True)
        self.frames.start()
        clock = FrameClock(self.clock)
        while not self.window.should_close():
            frame = self.frames.next()
            if frame is None:  # the replay is over
                break
            if not self.step(frame):
                continue
            title = clock.tick(self.clock, self.samples)
            if title:
                self._title = title
                self.window.set_title(self._decorate(title))
            if max_frames is not None and self.frames_drawn >= max_frames:
                break

    def close(self) -> None:
        self.frames.close()
        for t in (self.target, self._motion_target):
            if t is not None:
                t.delete()
        self.renderer.delete()
        self.window.close()
