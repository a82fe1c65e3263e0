"""The live viewer in a notebook: a jupyter_rfb RemoteFrameBuffer whose frames the window's own parts
make.  The camera is core.fly_camera's, the keys are app/input_map's table (controls.py maps the
browser's names onto it), frames come from app/progressive.Progressive (reduced size while the view
moves, from its motion governor; one more sample into the running mean while it is still), a right
or shift click runs app/inspection.Inspection (the float64 inspector), and the 8-bit conversion is
the presenter's sRGB pass on the GPU (gpu/srgb8.py).  The context comes from the same `auto` backend
choice as --output (api.Renderer): EGL headless, a GPU's EGL device on Colab.

jupyter_rfb (>= 1, on anywidget) sends JPEG frames at `quality` and PNG at quality 100: the viewer
sets quality to MOVING_QUALITY while it moves and to 100 once it is still, so the refined image
arrives lossless.  See docs/notebook.md.
"""

from __future__ import annotations

import asyncio
import os
import time
from typing import Any

import numpy as np
from jupyter_rfb import RemoteFrameBuffer

from ..api import Renderer
from ..app.inspection import Inspection, camera_of
from ..app.key_actions import ACTIONS, KeyActions
from ..app.panel_model import Selection, apply_edit, from_json
from ..app.picking import pick
from ..app.progressive import Progressive
from ..core.fly_camera import FlyCamera
from ..core.image_io import write_atomic
from ..core.loader import load_scene
from ..core.rules import VIEWS
from ..core.scene import Camera, Scene
from ..errors import ShaderCompileError, UserError, path_argument
from ..inspector import RayTree
from .controls import NOTEBOOK_KEYS, Controls

MAX_SAMPLES = 256  # a still view refines up to this many samples per pixel (the window: 4096)
# the motion governor's budget: the browser's loop (~180 ms a round trip here, two frames in flight) caps
# the rate, not the kernel, so a moving frame may cost twice the window's 25 ms and be sharper for it
MOTION_FRAME_MS = 50.0
MOVING_QUALITY = 80  # JPEG quality of frames drawn while the view moves
TICK_S = 1.0 / 30.0  # the kernel-side timer that asks for frames while a key is held


class Viewer(RemoteFrameBuffer):
    """A live, interactive view of a scene: `Viewer("scenes/default.toml", width=800, height=500)`.

    Drag looks around (`orbit=True`, or the Orbit box: orbits about the scene); W A S D, Space and
    Shift move while held; the wheel changes the speed; a right click or shift-click inspects the
    pixel (`inspected`); a double click resets the camera.  `camera` and `scene` are the current
    state, `save_png(path)` saves the current image, `edit(key, value)` changes the scene as the
    window's panel does.  `close()` releases the GL context; events after it are ignored.

    max_samples: a still view refines up to this many samples; motion_frame_ms: the motion governor's
    budget for a moving frame; paused: the lights start still (the view converges and the kernel idles);
    gl_backend, gpu: the headless context as api.Renderer takes them; controls: the widgets beside it.
    """

    _event_compatibility = 2  # jupyter_rfb's new event keys only: type, timestamp, ratio

    def __init__(
        self,
        scene: Scene | str | os.PathLike[str],
        *,
        width: int = 800,
        height: int = 500,
        max_samples: int = MAX_SAMPLES,
        motion_frame_ms: float = MOTION_FRAME_MS,
        paused: bool = True,
        orbit: bool = False,
        view: str = "shaded",
        gl_backend: str | None = None,
        gpu: int | None = None,
        controls: bool = True,
    ) -> None:
        if not isinstance(scene, Scene):
            scene = load_scene(path_argument("Viewer", scene))  # a bad file is a SceneError naming it
        self._closed = False
        self._renderer: Renderer | None = None
        self._timer: asyncio.TimerHandle | None = None
        self._srgb8 = self._presenter = None
        self.progressive = Progressive(max_samples, 0, motion_frame_ms)  # made first: _release closes it
        # the context and the scene's program first: a failure raises before any widget exists
        try:
            self._renderer = Renderer(scene, width=width, height=height, view=view, gl_backend=gl_backend, gpu=gpu)
        except UserError as e:  # the argument's name is the viewer's (UserError only: a SceneError keeps its key)
            if type(e) is UserError and str(e).startswith("Renderer:"):
                raise UserError("Viewer:" + str(e).removeprefix("Renderer:")) from None
            raise
        try:
            self._build(width, height, max_samples, motion_frame_ms, paused, orbit, view, controls)
        except BaseException:
            self._release()  # a widget that failed half-way must not keep the context
            raise

    def _build(
        self,
        width: int,
        height: int,
        max_samples: int,
        motion_frame_ms: float,
        paused: bool,
        orbit: bool,
        view: str,
        controls: bool,
    ) -> None:
        scene = self._renderer.scene  # with the width and height of the canvas
        super().__init__(css_width=f"{width}px", css_height=f"{height}px", resizable=True)
        self.quality = MOVING_QUALITY
        self._scene = scene
        self._centre = _scene_centre(scene)  # the orbit's pivot, kept with the scene (get_frame reads it each frame)
        self._fly = FlyCamera.from_scene(scene.camera)
        self.view = view
        self.paused = paused
        self.light_time = 0.0
        self.exposure: float = scene.render.exposure  # display only, as the window's (docs/model.md)
        self.tone_map: str = scene.render.tone_map
        self.selection = Selection("sphere", 0) if scene.spheres else Selection()
        self.controls = Controls(orbit=orbit, size=(width, height))
        self._key_actions = KeyActions(  # `keys` is a traitlets name
            {k: v for k, v in ACTIONS.items() if k in NOTEBOOK_KEYS}
        )
        self.inspection = Inspection()
        self.error = ""  # one line: why the last edit, view or inspect was refused
        self.frames = 0  # frames drawn
        self._clock = time.perf_counter  # seconds; the tests set a clock of their own
        self._last_tick: float | None = None
        self._frame_ms = 0.0  # the last frame's cost in the kernel (render, encode, read back)
        self._last_frame: np.ndarray | None = None
        gpu_renderer = self._renderer.frame_renderer()
        from ..gpu.presenter import Presenter
        from ..gpu.srgb8 import Srgb8Pass

        self._presenter = Presenter(gpu_renderer.quad)
        self._srgb8 = Srgb8Pass(self._presenter)
        self.panel = None
        if controls:
            from .panel import ViewerPanel

            self.panel = ViewerPanel(self)

    # ---- state

    @property
    def camera(self) -> Camera:
        """The current camera as a raytracer.Camera (render(scene, camera=v.camera) draws this view)."""
        return camera_of(self._fly)

    @camera.setter
    def camera(self, camera: Camera) -> None:
        if not isinstance(camera, Camera):
            raise UserError(f"Viewer.camera: must be a raytracer.Camera, got {type(camera).__name__}")
        self._fly = FlyCamera.from_scene(camera)
        self.request_draw()

    @property
    def scene(self) -> Scene:
        """The scene as drawn now (edits included)."""
        return self._scene

    @property
    def inspected(self) -> RayTree | None:
        """The last inspected pixel's RayTree (right click or shift-click; inspect(x, y)), or None."""
        return self.inspection.tree

    @property
    def speed_level(self) -> int:
        return self.controls.speed_level

    @speed_level.setter
    def speed_level(self, level: int) -> None:  # the key table's faster / slower
        self.controls.speed_level = level

    @property
    def move_speed(self) -> float:
        from ..app.input_map import MOVE_SPEED, SPEED_STEP

        return MOVE_SPEED * SPEED_STEP**self.controls.speed_level

    @property
    def size(self) -> tuple[int, int]:
        """The full image size in physical pixels (the canvas's, once the browser has sent it)."""
        return self.controls.size or (self._scene.render.width, self._scene.render.height)

    @property
    def closed(self) -> bool:
        return self._closed

    # ---- changes (the panel's widgets call these too)

    def reset_camera(self) -> None:
        """Back to the scene's camera (a double click, R)."""
        self._fly = FlyCamera.from_scene(self._scene.camera)
        self.request_draw()

    def set_view(self, view: str) -> bool:
        """Switch the debug view; one that does not compile keeps the current view (False, `error` says why)."""
        if view not in VIEWS:
            raise UserError(f"Viewer.set_view: view: must be one of {', '.join(VIEWS)}, got {view!r}")
        if self._closed or view == self.view:
            return not self._closed
        gpu = self._renderer.frame_renderer()
        try:
            gpu.set_view(view)
        except (ShaderCompileError, UserError) as e:
            gpu.set_view(self.view)
            self.error = f"view {view} does not compile, staying in view {self.view}: {str(e).splitlines()[0]}"
            return False
        self.view = view
        self.request_draw()
        return True

    def edit(self, key: str, value: Any) -> None:
        """Change one scene value as the window's panel names it (`sphere[0].color`, `render.max_bounces`);
        a value the scene's rules refuse raises SceneError naming the key and leaves the scene as it was."""
        self.use_scene(apply_edit(self._scene, key, from_json(value)))

    def use_scene(self, scene: Scene) -> None:
        """Draw `scene` from now on (the camera stays)."""
        if not isinstance(scene, Scene):
            raise UserError(f"Viewer.use_scene: scene: must be a raytracer.Scene, got {type(scene).__name__}")
        if self._closed:
            return
        self._renderer.set_scene(scene)
        self._scene = self._renderer.scene
        self._centre = _scene_centre(self._scene)
        if not self.selection.valid_in(self._scene):
            self.selection = Selection()
        if self.panel is not None:
            self.panel.refresh()
        self.request_draw()

    def inspect(self, x: int, y: int) -> RayTree | None:
        """Inspect pixel (x, y) of the full image (row 0 at the top) at the current camera and light time;
        selects the object there for the material widgets."""
        if self._closed:
            return None
        w, h = self.size
        if not (0 <= x < w and 0 <= y < h):
            raise UserError(f"Viewer.inspect: pixel ({x}, {y}) is outside the {w}x{h} image")
        self._renderer.frame_renderer()  # the GPU value is read from this context's target
        self.inspection.apply(self, ["inspect", int(x), int(y), w, h])
        self.error = self.inspection.error
        hit = pick(self._scene, self.camera, w, h, x, y)
        if hit is not None and hit[0] != "light":
            self.selection = Selection(*hit)
            if self.panel is not None:
                self.panel.refresh()
        return self.inspection.tree

    # ---- jupyter_rfb

    def handle_event(self, event: dict) -> None:
        """A browser event (jupyter_rfb's dict); ignored once closed."""
        if self._closed:
            return
        kind = event.get("type")
        if kind == "close":  # the client closed the model, or close() below
            self._release()
            return
        if not self.controls.handle(event):
            if kind == "wheel" and self.panel is not None:
                self.panel.refresh_speed()
            return
        if self.controls.reset:
            self.controls.reset = False
            self.reset_camera()
        if self.controls.inspect_at is not None:
            x, y = self.controls.inspect_at
            self.controls.inspect_at = None
            r = self.controls.ratio
            w, h = self.size
            self.inspect(min(w - 1, max(0, int(x * r))), min(h - 1, max(0, int(y * r))))
        pressed = self.controls.take_pressed()
        for action in pressed:
            self._key_actions.act(self, action)
        if pressed and self.panel is not None:
            self.panel.show_state()  # the checkbox, the view and the speed as the keys left them
        if self.controls.moving:
            self._start_timer()
        self.request_draw()

    def get_frame(self) -> np.ndarray | None:
        """The next frame: uint8 (H, W, 3) sRGB, reduced while the view moves; None once closed."""
        if self._closed:
            return None
        start, cost = self._clock(), time.perf_counter()
        dt = 0.0 if self._last_tick is None else start - self._last_tick
        self._last_tick = start
        changed = self.controls.apply_motion(self._fly, dt, self.move_speed, self._centre)
        if self.controls.pointer is not None and not changed and self.paused:
            # a drag that paused: keep its last reduced frame on screen rather than start a full-size sample
            # that would hold the kernel (226-757 ms at 800x500 on llvmpipe, by load: docs/performance.md) while
            # the next pointer move waits
            return None
        self.progressive.adapt(self._frame_ms / 1000.0)  # the governor's input: what the last frame cost here
        if not self.paused:
            self.light_time += dt
        image = self._draw(self.size)
        moving = self.controls.moving or not self.paused
        self.quality = MOVING_QUALITY if moving or self.progressive.reduced_size else 100
        if moving or not self.progressive.converged:
            self.request_draw()  # keep refining (or moving) once this frame is confirmed
        else:
            self._last_tick = None  # idle: the next frame's elapsed time starts from it
        self._frame_ms = 1000.0 * (time.perf_counter() - cost)
        return image

    def _draw(self, size: tuple[int, int]) -> np.ndarray:
        gpu = self._renderer.frame_renderer()
        lights = self._scene.lights_at(self.light_time)
        context = (self._scene, self.view)  # besides camera and lights, what changes the image
        target = self.progressive.draw(gpu, self._fly, lights, size, context)
        image = self._srgb8.encode(target, exposure=self.exposure, tone_map=self.tone_map)
        self._last_frame = image
        self.frames += 1
        return image

    def frame(self) -> np.ndarray:
        """The current full-size image, uint8 (H, W, 3) sRGB: the refined mean as shown, or one full-size
        sample if the last frame was drawn reduced (the view was moving)."""
        if self._closed:
            raise UserError("Viewer.frame: the viewer is closed")
        p, size = self.progressive, self.size
        if p.target is not None and p.drawn is p.target and (p.target.width, p.target.height) == size:
            self._renderer.frame_renderer()
            return self._srgb8.encode(p.target, exposure=self.exposure, tone_map=self.tone_map)
        budget, p.motion_frame_ms = p.motion_frame_ms, None  # a full-size frame even if the view just moved
        try:
            return self._draw(size)
        finally:
            p.motion_frame_ms = budget

    def save_png(self, path: str | os.PathLike[str]) -> None:
        """Save the current image (full size, as shown once still) as an 8-bit sRGB PNG, atomically."""
        import io

        from PIL import Image as PILImage

        from ..core.image_io import check_output_path

        p = check_output_path(path_argument("Viewer.save_png", path), "Viewer.save_png")
        if p.suffix.lower() != ".png":
            raise UserError(f"Viewer.save_png: {p}: the file name must end in .png")
        buf = io.BytesIO()
        PILImage.fromarray(self.frame(), "RGB").save(buf, format="PNG")
        write_atomic(p, buf.getvalue(), "Viewer.save_png")

    def _start_timer(self) -> None:
        """Ask for a frame every TICK_S while a key is held or a drag goes on (the browser sends no
        repeats); only where an event loop runs (the kernel's)."""
        if self._timer is not None:
            return
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            return
        self._timer = loop.call_later(TICK_S, self._tick)

    def _tick(self) -> None:
        self._timer = None
        if self._closed or not self.controls.moving:
            return
        self.request_draw()
        self._start_timer()

    def _repr_mimebundle_(self, **kwargs: Any):
        """The canvas with its widgets beside it (an HBox), or the canvas alone without controls."""
        own = super()._repr_mimebundle_(**kwargs)  # anywidget's: on Colab it enables the custom widget manager
        if self.panel is None:
            return own
        metadata = own[1] if isinstance(own, tuple) else {}  # ... and names it in the metadata (Colab only)
        box = self.panel.box._repr_mimebundle_(**kwargs)
        return (box[0] if isinstance(box, tuple) else box), metadata

    # ---- closing

    def close(self, *args: Any, **kwargs: Any) -> None:
        """Close the widget's views and its widgets, and release the GL context (idempotent)."""
        if self.panel is not None and not self._closed:
            self.panel.close()
        super().close(*args, **kwargs)  # sends the close event to handle_event, which releases
        self._release()
        from .panel import close_widget

        output = getattr(self, "_output_context", None)  # jupyter_rfb's error output, never closed by it
        for widget in (output, self.layout):
            if widget is not None and widget.comm is not None:
                close_widget(widget)

    def _free_gl(self) -> None:
        """Delete this viewer's GL objects (targets, the sRGB pass, the presenter; the programs are the renderer's)."""
        if self._renderer is None:
            return
        self._renderer.frame_renderer()
        self.progressive.close()
        if self._srgb8 is not None:
            self._srgb8.delete()
        if self._presenter is not None:
            self._presenter.delete()

    def _release(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None
        try:
            self._free_gl()
        finally:
            if self._renderer is not None:
                self._renderer.close()  # the programs, the quad and the context
                self._renderer = None

    def __del__(self) -> None:
        if not getattr(self, "_closed", True) and getattr(self, "_renderer", None) is not None:
            try:
                self._release()
            except Exception:
                pass


def _scene_centre(scene: Scene) -> np.ndarray:
    """The mean of the spheres' and meshes' positions (the orbit's pivot lies ahead of the camera, nearest it)."""
    points = [s.position for s in scene.spheres] + [m.position for m in scene.meshes]
    return np.mean(np.asarray(points, float), axis=0) if points else np.zeros(3)
