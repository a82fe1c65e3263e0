"""The interactive application: composes window, camera, scene, renderer and the key table.

Per frame (`step`): input -> clocks -> hot reload -> camera and lights -> draw -> present
(-> overlays) -> output and checks -> state log.  No GL here: the application is written against
the interfaces of raytracer/protocols.py, and its parts are small objects of their own
(progressive.Progressive, nan_monitor.NanMonitor, title_status.TitleStatus,
screenshot.FrameOutput, recording.StateLog, and the control panel's panel_control.PanelControl).

Where a frame's time step and input come from is a frame source (raytracer/recording.py): the
live window, a recorder wrapped around it, or a replay, in the window or headless; the frame
logic is the same for all, so a replay reproduces the camera states of the recorded run exactly.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from .camera import FlyCamera
from .errors import UserError, one_line
from .input_map import MOUSE_SENSITIVITY, MOVE_SPEED, SPEED_LEVELS, SPEED_STEP, InputState, help_text, movement
from .nan_monitor import NAN_CHECK_INTERVAL, NanMonitor
from .progressive import LIGHT_MOTIONS, MAX_SAMPLES, MOTION_FRAME_MS, Progressive
from .protocols import FrameRenderer, FrameSource, Overlay, Target, WindowLike
from .recording import Frame, LiveFrames, StateLog
from .scene import Scene
from .screenshot import FrameOutput
from .shader_source import ShaderCompileError
from .title_status import TITLE, TitleStatus

if TYPE_CHECKING:
    from .hot_reload import Reloader
    from .panel_control import PanelControl

__all__ = ["MAX_SAMPLES", "MOTION_FRAME_MS", "TITLE", "AppOptions", "Application"]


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
    light_motion: str = LIGHT_MOTIONS[0]  # progressive.LIGHT_MOTIONS: how frames are drawn while only the lights move


class Application:
    def __init__(
        self,
        scene: Scene,
        window: WindowLike,
        renderer: FrameRenderer,
        start_time: float = 0.0,
        *,
        options: AppOptions | None = None,
        frames: FrameSource | None = None,
        input: InputState | None = None,
        reloader: Reloader | None = None,
        overlays: tuple[Overlay, ...] = (),
        panel: PanelControl | None = None,
    ) -> None:
        self.scene, self.window, self.renderer = scene, window, renderer
        o = self.options = options or AppOptions()
        self.frames = frames if frames is not None else LiveFrames(window)
        self.input = input if input is not None else window.input  # the one place input is read
        self.reloader = reloader
        self.overlays = list(overlays)  # drawn after the frame is presented, before the swap
        self.panel = panel  # applies the control panel's events, live or replayed; draws it if it has a ui
        if panel is not None and panel.ui is not None:
            panel.ui.bind(self)
            self.overlays.append(panel.ui)
        self.frame_dt = 0.0
        self.camera = FlyCamera.from_scene(scene.camera)
        self.view = o.view
        self.paused = False
        self.speed_level = 0
        self.light_time = start_time  # advances with the frame times unless paused
        self.clock = 0.0  # seconds since the start: the sum of the frame times
        self.frame_index = 0  # every frame, minimised ones too (a record's line number - 2)
        self.frames_drawn = 0
        self.render_size = (0, 0)  # the size this frame was traced at (reduced while moving; 0 x 0: not drawn)
        self._generation = 0  # bumped when the renderer is replaced (shader reload)
        self.progressive = Progressive(o.max_samples, o.seed, o.motion_frame_ms, o.light_motion)
        self.nan = NanMonitor(o.nan_check_interval)
        self.title = TitleStatus()
        self.output = FrameOutput(o.screenshot_dir, o.headless_flags, o.output_dir, o.video, o.every)
        self.state_log = StateLog(o.log_state) if o.log_state is not None else None

    # ---- input -------------------------------------------------------------------------------

    @property
    def move_speed(self) -> float:
        return MOVE_SPEED * SPEED_STEP**self.speed_level

    def _escape(self) -> None:
        if self.window.mouse_captured:
            self.window.capture_mouse(False)
        elif self.panel is not None and self.panel.shown:
            self.panel.hide()  # the mouse stays free: Esc again quits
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
        self.output.request_screenshot()  # taken once this frame is drawn

    def _help(self) -> None:
        print(f"keys in the window:\n{help_text()}", file=sys.stderr, flush=True)

    def _toggle_panel(self) -> None:
        if self.panel is not None and self.options.present:
            self.panel.toggle(self.window)

    # fmt: off
    _ACTIONS: dict[str, Callable[[Application], None]] = {
        "escape": _escape, "pause": _pause, "reset": _reset, "faster": _faster, "slower": _slower,
        "fullscreen": _fullscreen, "screenshot": _screenshot, "help": _help, "panel": _toggle_panel,
    }
    # fmt: on

    def process_input(self, dt: float) -> None:
        """Apply this frame's keys and mouse motion to the camera (movement scaled by frame time)."""
        pressed, dx, dy, clicked = self.input.take_events()
        for action in pressed:
            handler = self._ACTIONS.get(action)
            if handler is not None:
                handler(self)
            elif action.startswith("view:"):
                self.set_view(action[5:])
        for event in self.input.take_panel():
            if self.panel is not None:
                self.panel.apply(self, event)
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

    def reload_scene(self, load: Callable[[], Scene]) -> None:
        """Load the scene again; a broken file keeps the last good scene.  The camera jumps only
        when the file's [camera] changed."""
        old = self.scene
        try:
            scene = load()
            if self.panel is not None and self.panel.keeps_edits_over(scene):
                print(f"note: {self.panel.editor.notice}", file=sys.stderr, flush=True)
                return
            self.renderer.set_scene(scene)
        except (UserError, ShaderCompileError) as e:
            if getattr(self.renderer, "scene", old) is not old:
                self.renderer.set_scene(old)  # its program is cached: nothing compiles
            self._failed("scene", e, "scene edit not applied, keeping the last good scene")
            return
        if scene.camera != old.camera:
            self.camera = FlyCamera.from_scene(scene.camera)
        self.scene = scene
        if self.panel is not None:
            self.panel.editor.disk_changed(scene)
        self._recovered("scene", f"scene reloaded: {scene.source}")

    def reload_shaders(self, make_renderer: Callable[[Scene, str], FrameRenderer]) -> None:
        """Compile the shaders again into a new renderer; a broken edit keeps the current one."""
        renderer = None
        target = self.progressive.target
        try:
            renderer = make_renderer(self.scene, self.view)
            if target is not None and self.options.present:
                # present.frag compiles on first use: do it now, not half-way through a frame
                renderer.present(target, target.width, target.height)
        except (ShaderCompileError, UserError) as e:
            if renderer is not None:
                renderer.delete()
            self._failed("shaders", e, "shader edit not applied, keeping the last good shaders")
            return
        self.replace_renderer(renderer)
        self._recovered("shaders", "shaders reloaded")

    def replace_renderer(self, renderer: FrameRenderer) -> None:
        """Draw with `renderer` from now on (a shader reload, the panel's float64 / general switches)."""
        self.renderer.delete()
        self.renderer = renderer
        self._generation += 1

    def use_scene(self, scene: Scene) -> None:
        """Draw `scene` (a panel edit); raises what the renderer raises when its program does not compile."""
        self.renderer.set_scene(scene)
        self.scene = scene

    def _failed(self, what: str, e: Exception, doing: str) -> None:
        self.title.failed(what, e)
        text = str(e) if isinstance(e, ShaderCompileError) else one_line(str(e))  # a driver log keeps its lines
        print(f"error: {doing}: {text}", file=sys.stderr, flush=True)
        self._show_title()

    def _recovered(self, what: str, message: str) -> None:
        self.title.recovered(what)
        print(message, file=sys.stderr, flush=True)
        self._show_title()

    def _show_title(self) -> None:
        self.window.set_title(self.title.text(self.view, self.paused, self.speed_level, self.progressive.reduced_size))

    # ---- frames ------------------------------------------------------------------------------

    def step(self, frame: Frame) -> bool:
        """One frame: input, clocks, hot reload, draw (unless minimised); True if it drew."""
        self.progressive.adapt(frame.dt)
        self.frame_dt = frame.dt
        self.process_input(frame.dt)
        self.clock += frame.dt
        if not self.paused:
            self.light_time += frame.dt
        if self.reloader is not None:
            self.reloader.poll(self, self.clock)
        drew = self._draw(frame) if frame.size[0] and frame.size[1] else self._minimised()
        if self.state_log is not None:
            self.state_log.write(self, frame)
        self.frame_index += 1
        return drew

    def _draw(self, frame: Frame) -> bool:
        target = self.draw_frame(*frame.size, self.light_time, frame.present_size)
        self.render_size = (target.width, target.height)
        self._after_draw(target)
        if self.progressive.converged and self.options.present:
            self.window.wait(1.0 / 60.0)  # converged: idle until input instead of spinning
        return True

    def _minimised(self) -> bool:
        self.render_size = (0, 0)
        self.window.wait(0.1)  # nothing to draw into
        return False

    def draw_frame(self, width: int, height: int, time: float, present_size: tuple[int, int] | None = None) -> Target:
        """Trace one more sample into the running mean while nothing moves; any change starts over.
        While the view moves in the live window, frames are drawn at reduced resolution.  Shown at
        `present_size` (default: the drawn size) unless the application is headless."""
        lights = self.scene.lights_at(time)
        context = (self.scene, self.view, self._generation)  # besides camera and lights, what changes the image
        full = self.output.screenshot_wanted
        target = self.progressive.draw(self.renderer, self.camera, lights, (width, height), context, full)
        if self.options.present:
            self._present(target, present_size or (width, height))
        self.frames_drawn += 1
        return target

    def _present(self, target: Target, size: tuple[int, int]) -> None:
        if size[0] and size[1]:
            self.renderer.present(target, *size)
            for overlay in self.overlays:
                overlay.draw(size)
            self.window.swap()

    def _after_draw(self, target: Target) -> None:
        """Screenshot, frame output and the periodic NaN check, sharing one read-back."""
        image = None
        if self.output.screenshot_wanted:
            image = target.read()
            state = {**self.state(), "width": target.width, "height": target.height}
            state["nonfinite_pixels"] = self._check(image)
            flags, edited = self.panel.screenshot_source(self.output.headless_flags) if self.panel else (None, None)
            self.output.take_screenshot(image, state, flags, edited)
        if self.output.writes(self.frame_index):
            if image is None:
                image = target.read()
                self._check(image)
            self.output.write(image, self.frame_index)
        elif image is None and self.nan.due(self.clock):
            if self.panel is not None and self.panel.shown:  # the shaded view's alpha counts each pixel's rays
                rgba = target.read(channels=4)
                p = self.progressive  # a banded frame traced only some of the target's rows
                self.panel.count_rays(rgba, self.view, self.frame_dt, p.last_fraction if p.last_scale == 1 else 1.0)
                self._check(rgba[..., :3])
            else:
                self._check(target.read())

    def _check(self, image) -> int:
        context = f"view {self.view}, {self.progressive.samples} samples"
        return self.nan.check(image, self.clock, self.frame_index, context)

    def state(self) -> dict:
        """The camera state of this frame, as the screenshot sidecars write it."""
        cam = self.camera
        return {
            "frame": self.frame_index,
            "time": self.clock,
            "position": [float(c) for c in cam.position],
            "yaw": cam.yaw,
            "pitch": cam.pitch,
            "fov": cam.fov,
            "light_time": self.light_time,
            "view": self.view,
            "samples": self.progressive.samples,
            "seed": self.options.seed,
        }

    def run(self, max_frames: int | None = None) -> None:
        self.window.capture_mouse(True)
        self.frames.start()
        self.title.start(self.clock)
        while not self.window.should_close():
            frame = self.frames.next()
            if frame is None:  # the replay is over
                break
            if not self.step(frame):
                continue
            if self.title.tick(self.clock, self.progressive.samples):
                self._show_title()
            if max_frames is not None and self.frames_drawn >= max_frames:
                break

    def close(self) -> None:
        self.frames.close()
        self.progressive.close()
        self.renderer.delete()
        if self.panel is not None:
            self.panel.close()
        self.window.close()
