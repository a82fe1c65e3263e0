"""What the application does with the control panel's events: the one collaborator between the
panel (drawn by raytracer/window/panel.py, or replayed from a recording) and the Application.

Each event of panel_model is applied at the start of a frame, the same way live and in a replay:
an edit goes through the SceneEditor (the dataclasses' rules) and then to the renderer; a setting
changes the application or rebuilds the renderer (float64, general shader).  An edit whose scene
needs another shader variant compiles it once (then it is cached) and `status` says so.  No GL
here: the renderer and the host are duck-typed (tests/test_panel_control.py drives fakes).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any, Protocol

from ..core.scene import Scene
from ..errors import ShaderCompileError, UserError, one_line
from .inspection import INSPECT_KINDS, Inspection
from .panel_model import SceneEditor

INSTALL_HINT = "the control panel needs imgui-bundle: pip install imgui-bundle (or pip install '.[gui]')"


class PanelHost(Protocol):
    """The part of the Application the panel changes."""

    renderer: Any  # a FrameRenderer with compiles_for(scene) (renderer.GpuRenderer)
    paused: bool
    speed_level: int
    view: str
    progressive: Any  # max_samples, motion_frame_ms

    def use_scene(self, scene: Scene) -> None: ...  # raises what renderer.set_scene raises
    def set_view(self, view: str) -> None: ...
    def replace_renderer(self, renderer: Any) -> None: ...


RendererFactory = Callable[..., Any]  # (scene, view, *, double, general) -> renderer


class PanelControl:
    def __init__(
        self,
        editor: SceneEditor,
        make_renderer: RendererFactory | None = None,
        double: bool = False,
        general: bool = False,
        ui: Any = None,
        hint: bool = True,
    ) -> None:
        self.editor = editor
        self.make_renderer = make_renderer
        self.double, self.general = double, general  # the renderer's switches as the panel shows them
        self._started = (double, general)
        self.status = ""  # one line: the last compile or rejected setting
        self.ui = ui  # panel.Panel in a live window with imgui-bundle; None headless or without it
        self.hint = hint  # without a ui, the panel key says how to install imgui-bundle (not in a replay)
        self.mrays: float | None = None  # at the last read-back of the shaded view, for the status
        self.inspection = Inspection()  # the ray inspector's tree (inspect events, raytracer/app/inspection.py)

    # ---- the window's side ----------------------------------------------------------------------

    @property
    def shown(self) -> bool:
        return self.ui is not None and self.ui.visible

    def toggle(self, window: Any) -> None:
        """The panel key: show or hide the panel (freeing the mouse while shown), or say how to get it."""
        if self.ui is None:
            if self.hint:
                print(f"note: {INSTALL_HINT}", file=sys.stderr, flush=True)
            return
        self.ui.toggle()
        window.capture_mouse(not self.ui.visible)

    def hide(self) -> None:
        if self.shown:
            self.ui.toggle()

    def count_rays(self, rgba: Any, view: str, dt: float, fraction: float = 1.0) -> None:
        """Mrays/s from a read-back whose alpha holds the rays each pixel traced (the shaded view), of
        which the last frame traced `fraction` (the rest are earlier frames' rows)."""
        rays = fraction * float(rgba[..., 3].astype("float64").sum()) if view == "shaded" else None
        self.mrays = rays / (dt * 1e6) if rays is not None and dt > 0 else None

    def status_values(self, app: Any) -> dict:
        """What the panel's status shows."""
        return {
            "frame_ms": 1000.0 * app.frame_dt,
            "samples": app.progressive.samples,
            "render_size": app.render_size,
            "mrays": self.mrays,
            "nonfinite": app.nan.total,
            "nan_checks": app.nan.checks,
        }

    def log_fields(self) -> dict:
        """--log-state's panel fields."""
        sel = self.editor.selection
        return {
            "panel": self.shown,
            "selected": f"{sel.kind}[{sel.index}]" if sel.kind else None,
            "edited": self.editor.dirty,
            "inspected": self.inspection.log_field(),
        }

    def keeps_edits_over(self, scene: Scene) -> bool:
        """Hot reload found `scene` in the file: with unsaved edits they stay (True, and the editor's
        notice says so); without them the application loads it (False)."""
        if not self.editor.dirty:
            return False
        self.editor.disk_changed(scene)
        return True

    def screenshot_source(self, flags: tuple[str, ...]) -> tuple[tuple[str, ...] | None, Scene | None]:
        """The headless flags and the scene to save beside a screenshot, when the command line's
        `flags` no longer draw what the window draws; (None, None) when they do."""
        if not self.changed:
            return None, None
        naive = tuple(f for f in flags if f == "--naive-intersect")
        return self.headless_flags("") + naive, self.editor.scene

    def close(self) -> None:
        if self.ui is not None:
            self.ui.close()

    # ---- events ---------------------------------------------------------------------------------

    def apply(self, host: PanelHost, event: list) -> None:
        kind = event[0]
        if kind == "edit":
            before = self.editor.scene
            if self.editor.edit(event[1], event[2]):
                self._show(host, before)
        elif kind == "revert":
            before = self.editor.scene
            self.editor.revert()
            self._show(host, before)
        elif kind == "set":
            self._set(host, event[1], event[2])
        elif kind in INSPECT_KINDS:
            self.inspection.apply(host, event)

    def _show(self, host: PanelHost, before: Scene) -> None:
        """Give the renderer the edited scene; one whose program does not compile is taken back."""
        scene = self.editor.scene
        compiles = host.renderer.compiles_for(scene)
        start = time.perf_counter()
        try:
            host.use_scene(scene)
        except (ShaderCompileError, UserError) as e:
            self.editor.scene = before
            host.use_scene(before)  # its program is cached: nothing compiles
            self.editor.error = one_line(f"edit not applied: {_first_line(e)}", 200)
            return
        if compiles:
            self.status = f"compiled a new shader variant for this scene in {time.perf_counter() - start:.2f} s"

    def _set(self, host: PanelHost, name: str, value: Any) -> None:
        if name == "view":
            host.set_view(value)
        elif name == "paused":
            host.paused = value
        elif name == "speed_level":
            host.speed_level = value
        elif name == "max_samples":
            host.progressive.max_samples = value
        elif name == "motion_frame_ms":
            host.progressive.motion_frame_ms = float(value) if value > 0 else None
        elif name in ("double", "general_shader"):
            self._switch(
                host,
                double=value if name == "double" else self.double,
                general=value if name == "general_shader" else self.general,
            )

    def _switch(self, host: PanelHost, double: bool, general: bool) -> None:
        if (double, general) == (self.double, self.general) or self.make_renderer is None:
            return
        start = time.perf_counter()
        try:
            renderer = self.make_renderer(self.editor.scene, host.view, double=double, general=general)
        except (ShaderCompileError, UserError) as e:
            self.status = one_line(f"switch not applied: {_first_line(e)}", 200)
            return
        host.replace_renderer(renderer)
        self.double, self.general = double, general
        what = ", ".join(n for n, on in (("float64", double), ("general shader", general)) if on) or "float32"
        self.status = f"compiled the {what} shader in {time.perf_counter() - start:.2f} s"

    @property
    def changed(self) -> bool:
        """Whether the window draws something the command line alone no longer describes."""
        return self.editor.dirty or (self.double, self.general) != self._started

    def headless_flags(self, scene_path: str) -> tuple[str, ...]:
        """The flags of a headless render of what the window now draws: the scene (the file, or a saved
        copy of the edited scene) and the renderer's switches as the panel set them."""
        flags = ["--scene", scene_path]
        flags += [f for f, on in (("--general-shader", self.general), ("--double", self.double)) if on]
        return tuple(flags)


def _first_line(e: Exception) -> str:
    lines = [line for line in str(e).splitlines() if line.strip()]
    return lines[0] if lines else type(e).__name__
