"""The interactive application: composes window, camera, scene, renderer and the key table.

Per frame (`step`): input -> clocks -> hot reload -> camera and lights -> draw -> present
(-> overlays) -> output and checks -> state log.  No GL here: the application is written against
the interfaces of raytracer/app/protocols.py, and its parts are small objects of their own
(key_actions.KeyActions, progressive.Progressive, nan_monitor.NanMonitor, title_status.TitleStatus,
frame_output.FrameOutput and StateLog, and the control panel's panel_control.PanelControl).

Where a frame's time step and input come from is a frame source (raytracer/app/frame_sources.py): the
live window, a recorder wrapped around it, or a replay, in the window or headless; the frame
logic is the same for all, so a replay reproduces the camera states of the recorded run exactly.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..core.fly_camera import FlyCamera
from ..core.scene import Scene
from ..errors import ShaderCompileError, UserError
from .frame_output import FrameOutput, StateLog
from .frame_sources import LiveFrames
from .input_map import MOUSE_SENSITIVITY, MOVE_SPEED, SPEED_STEP, InputState, movement
from .key_actions import KeyActions
from .nan_monitor import NanMonitor
from .options import AppOptions
from .progressive import MAX_SAMPLES, MOTION_FRAME_MS, Progressive
from .protocols import Frame, FrameRenderer, FrameSource, Overlay, Target, WindowLike
from .title_status import TITLE, StatusReport, TitleStatus

if TYPE_CHECKING:
    from .hot_reload import Reloader
    from .panel_control import PanelControl

__all__ = ["MAX_SAMPLES", "MOTION_FRAME_MS", "TITLE", "AppOptions", "Application"]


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
        self.keys = KeyActions()
        self.status = StatusReport(window, self.title)

    @property
    def move_speed(self) -> float:
        return MOVE_SPEED * SPEED_STEP**self.speed_level

    def process_input(self, dt: float) -> None:
        """Apply this frame's keys and mouse motion to the camera (movement scaled by frame time)."""
        pressed, dx, dy, clicked = self.input.take_events()
        for action in pressed:
            self.keys.act(self, action)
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
            self.status.failed(self, "shaders", e, f"view {view} does not compile, staying in view {self.view}")
            return
        self.view = view

    def reset_camera(self) -> None:
        """Back to the scene's camera (R)."""
        self.camera = FlyCamera.from_scene(self.scene.camera)

    def replace_renderer(self, renderer: FrameRenderer) -> None:
        """Draw with `renderer` from now on (a shader reload, the panel's float64 / general switches)."""
        self.renderer.delete()
        self.renderer = renderer
        self._generation += 1

    def use_scene(self, scene: Scene) -> None:
        """Draw `scene` (a panel edit); raises what the renderer raises when its program does not compile."""
        self.renderer.set_scene(scene)
        self.scene = scene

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
        self.output.after_draw(self, target)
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
                self.status.show(self)
            if max_frames is not None and self.frames_drawn >= max_frames:
                break

    def close(self) -> None:
        self.frames.close()
        self.progressive.close()
        self.renderer.delete()
        if self.panel is not None:
            self.panel.close()
        self.window.close()
