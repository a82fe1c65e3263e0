"""The control panel in the window: Dear ImGui (imgui-bundle) drawn over the presented image.

It is drawn into the window's framebuffer after the traced image has been presented and is never
part of the image: F12 screenshots, --output-dir frames and the NaN counter read the float target,
which the panel never touches.  Every change it makes is a panel event (raytracer/app/panel_model.py)
pushed into the window's InputState; the Application applies it at the start of the next frame, so
it shows on the next frame and a recording replays it.  Saving is a file operation and acts at once.

imgui-bundle is optional (`pip install imgui-bundle`, the extra `gui`); `available()` says whether
it imports, and without it the window works and the panel key says how to install it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from ..app.fresnel_plot import fresnel_curves
from ..app.panel_model import FIELDS, SETTINGS, Selection, key_of, to_json
from ..app.picking import pick
from ..core.rules import MAX_EXPOSURE, TONE_MAPS, VIEWS
from ..core.scene import Camera
from .inspector_tab import draw_tab

WIDTH = 380  # the panel's width in screen coordinates

_COLOURS = {"color", "checker_color", "zenith", "horizon", "dusk", "ambient"}  # edited with a colour picker
_UNIT = {"reflectivity", "transparency", "night"}  # in [0, 1]: a slider
_SPEED = {
    "position": 0.02,
    "rotation": 0.5,  # degrees
    "scale": 0.01,
    "radius": 0.01,
    "ior": 0.005,
    "absorption": 0.01,
    "orbit_speed": 0.5,
    "checker_size": 0.01,
    "orbit_center": 0.02,
    "glow_size": 0.2,
    "dusk_elevation": 0.2,
}
# drag bounds (the scene's rules still apply)
_MIN = {"radius": 1e-3, "ior": 1e-3, "checker_size": 1e-3, "absorption": 0.0, "glow_size": 0.1, "dusk_elevation": 0.1}


def available() -> bool:
    try:
        import imgui_bundle  # noqa: F401
    except ImportError:
        return False
    return True


class Panel:
    """The ImGui context, its GLFW backend (fed by raytracer/window/glfw_window.py's callbacks) and the panel."""

    def __init__(self, window) -> None:
        from imgui_bundle import imgui, implot
        from imgui_bundle.python_backends.glfw_backend import GlfwRenderer
        from OpenGL import GL

        from ..gl.base import is_software

        self.imgui, self.implot = imgui, implot
        self.window = window
        self.context = imgui.create_context()
        self.plot_context = implot.create_context()
        imgui.get_io().set_ini_filename("")  # no imgui.ini in the user's folder
        imgui.style_colors_dark()
        self.backend = GlfwRenderer(window.handle, attach_callbacks=False)
        self.visible = False
        self.gl_renderer = (GL.glGetString(GL.GL_RENDERER) or b"?").decode(errors="replace")
        self.cpu = is_software(self.gl_renderer)  # the headless backends' own test
        self._pick_at: tuple[float, float] | None = None
        self._inspect_at: tuple[float, float] | None = None
        self._show_inspector = False  # a right click selects the Inspector tab on the next frame
        self._save_path = ""
        self._save_message = ""
        self._ask_overwrite = False
        self._curves: tuple[float, Any] | None = None  # (ior, FresnelCurves) of the last plot
        self.app = None  # the Application it shows and edits (bind)

    def bind(self, app) -> None:
        self.app = app

    # ---- input, from the window's callbacks ---------------------------------------------------

    @property
    def wants_keyboard(self) -> bool:
        return self.visible and self.imgui.get_io().want_text_input

    def on_key(self, *args) -> None:
        if self.visible:
            self.backend.keyboard_callback(*args)

    def on_char(self, window, char: int) -> None:
        if self.visible:
            self.backend.char_callback(window, char)

    def on_cursor(self, _window, x: float, y: float) -> None:
        if self.visible:  # the backend's own callback reports (-1, -1) unless GLFW says focused (no WM: never)
            self.imgui.get_io().add_mouse_pos_event(x, y)

    def on_scroll(self, *args) -> None:
        if self.visible:
            self.backend.scroll_callback(*args)

    def on_button(self, window, button: int, action: int, mods: int) -> bool:
        """Feed ImGui; True if the click was the panel's (over the panel, or a pick on the image)."""
        if not self.visible:
            return False
        x, y = self.window.cursor_pos()
        self.imgui.get_io().add_mouse_pos_event(x, y)
        self.backend.mouse_button_callback(window, button, action, mods)
        over_panel = x < WIDTH or self.imgui.get_io().want_capture_mouse  # the panel's column, or a popup
        if button == 0 and action == 1 and not over_panel:  # GLFW_MOUSE_BUTTON_LEFT, GLFW_PRESS
            self._pick_at = self.window.cursor_in_pixels()
        if button == 1 and action == 1 and not over_panel:  # GLFW_MOUSE_BUTTON_RIGHT: the ray inspector
            self._inspect_at = self.window.cursor_in_pixels()
            self._show_inspector = True  # the tree appears in the Inspector tab: switch to it
        return True

    def toggle(self) -> None:
        self.visible = not self.visible

    # ---- drawing ------------------------------------------------------------------------------

    def draw(self, size: tuple[int, int]) -> None:
        """Build and draw the panel over what the window shows (framebuffer 0 of `size`), an Overlay."""
        app = self.app
        if not self.visible or app is None:
            return
        width, height = size
        imgui = self.imgui
        self.backend.process_inputs()
        imgui.new_frame()
        if self._pick_at is not None:
            self._pick(app, width, height, *self._pick_at)
            self._pick_at = None
        if self._inspect_at is not None:  # an event, applied next frame (and recorded) like an edit
            x, y = (int(c) for c in self._inspect_at)
            if 0 <= x < width and 0 <= y < height:
                self._push(app, "inspect", x, y, width, height)
            self._inspect_at = None
        imgui.set_next_window_pos(imgui.ImVec2(0, 0), imgui.Cond_.always)
        imgui.set_next_window_size(imgui.ImVec2(WIDTH, imgui.get_io().display_size.y), imgui.Cond_.always)
        flags = imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse
        imgui.begin("Raytracer (Tab hides)", None, flags)
        self._status(app)
        if imgui.begin_tab_bar("sections"):
            sections = (("Scene", self._scene), ("Render", self._render), ("Fresnel", self._plot))
            for title, section in (*sections, ("Inspector", self._inspector)):
                select = title == "Inspector" and self._show_inspector
                if imgui.begin_tab_item(title, None, imgui.TabItemFlags_.set_selected if select else 0)[0]:
                    section(app)
                    imgui.end_tab_item()
            imgui.end_tab_bar()
            self._show_inspector = False
        imgui.end()
        imgui.render()
        self.backend.render(imgui.get_draw_data())

    def _push(self, app, *event: Any) -> None:
        app.input.push_panel(list(event))

    def _pick(self, app, width: int, height: int, x: float, y: float) -> None:
        cam = app.camera
        camera = Camera(tuple(float(c) for c in cam.position), cam.yaw, cam.pitch, cam.fov)
        hit = pick(app.scene, camera, width, height, x, y)
        app.panel.editor.selection = Selection(*hit) if hit else Selection()

    def _status(self, app) -> None:
        imgui = self.imgui
        s = app.panel.status_values(app)
        ms = s["frame_ms"]
        imgui.text(f"frame {ms:.1f} ms ({1000.0 / ms:.0f} fps)" if ms else "frame -")
        imgui.text(f"samples {s['samples']}   traced at {s['render_size'][0]}x{s['render_size'][1]}")
        imgui.text(f"{s['mrays']:.1f} Mrays/s" if s["mrays"] is not None else "Mrays/s -")
        imgui.text_wrapped(f"GL: {self.gl_renderer}" + (" (a CPU rasteriser)" if self.cpu else ""))
        bad = s["nonfinite"]
        colour = imgui.ImVec4(1.0, 0.35, 0.3, 1.0) if bad else imgui.ImVec4(0.6, 0.9, 0.6, 1.0)
        imgui.text_colored(colour, f"NaN/Inf pixels: {bad} in {s['nan_checks']} checks")
        imgui.spacing()

    def _scene(self, app) -> None:
        imgui = self.imgui
        control, editor = app.panel, app.panel.editor
        name = editor.path.name if editor.path is not None else "(no file)"
        imgui.text(f"{name}{' - unsaved edits' if editor.dirty else ''}")
        for line, colour in (
            (editor.notice, (1.0, 0.8, 0.3)),
            (editor.error, (1.0, 0.35, 0.3)),
            (control.status, (0.6, 0.8, 1.0)),
        ):
            if line:
                imgui.push_text_wrap_pos(WIDTH - 10)
                imgui.text_colored(imgui.ImVec4(*colour, 1.0), line)
                imgui.pop_text_wrap_pos()
        self._save_row(app, editor)
        scene = editor.scene
        imgui.separator_text("objects (or click the image)")
        objects = (("sphere", scene.spheres), ("plane", scene.planes), ("mesh", scene.meshes), ("light", scene.lights))
        for kind, items in objects:
            for i, item in enumerate(items):
                label = f"{kind} {i}" + _describe(kind, item)
                chosen = editor.selection == Selection(kind, i)
                if imgui.selectable(f"{label}##{kind}{i}", chosen)[0]:
                    editor.selection = Selection(kind, i)
        sel = editor.selection
        if sel.valid_in(scene):
            imgui.separator_text(f"{sel.kind} {sel.index}")
            obj = getattr(scene, f"{sel.kind}s" if sel.kind != "mesh" else "meshes")[sel.index]
            for name in FIELDS[sel.kind]:
                self._field(app, key_of(sel.kind, sel.index, name), name, getattr(obj, name))
            if sel.kind == "mesh":  # the file's materials, as the keys above leave or override them
                from ..core.mesh_materials import MATERIAL_KEYS, material_lines, mesh_materials, uses_file

                for line in material_lines(obj):
                    imgui.text_wrapped(line)
                if uses_file(obj):  # each file material's values, edited as [mesh.material.NAME] keys
                    for k, m in enumerate(mesh_materials(obj)):
                        imgui.separator_text(f"material {k} {m.name}")
                        for name in MATERIAL_KEYS:
                            self._field(app, f"mesh[{sel.index}].material[{k}].{name}", name, getattr(m, name))
        imgui.separator_text("sky and ambient")
        for f in dataclasses.fields(scene.sky):
            self._field(app, key_of("sky", None, f.name), f.name, getattr(scene.sky, f.name))
        self._field(app, "render.ambient", "ambient", scene.render.ambient)

    def _save_row(self, app, editor) -> None:
        imgui = self.imgui
        if not self._save_path and editor.path is not None:
            self._save_path = str(editor.path.with_name(editor.path.stem + "-edited.toml"))
        imgui.set_next_item_width(WIDTH - 150)
        changed, self._save_path = imgui.input_text("##save path", self._save_path)
        if changed:
            self._ask_overwrite = False
        imgui.same_line()
        if imgui.button("Save as"):
            self._save(editor, overwrite=False)
        imgui.same_line()
        imgui.begin_disabled(not editor.dirty)
        if imgui.button("Revert"):
            self._push(app, "revert")
        imgui.end_disabled()
        if self._ask_overwrite:
            if imgui.button("Overwrite"):
                self._save(editor, overwrite=True)
            imgui.same_line()
            if imgui.button("Keep the file"):
                self._ask_overwrite, self._save_message = False, "not saved"
        if self._save_message:
            imgui.text_wrapped(self._save_message)

    def _save(self, editor, overwrite: bool) -> None:
        result = editor.save_as(Path(self._save_path).expanduser(), overwrite=overwrite)
        self._save_message, self._ask_overwrite = result.message, result.exists

    def _field(self, app, key: str, name: str, value: Any) -> None:
        """One scene value's widget; a change becomes an ["edit", key, value] event."""
        imgui = self.imgui
        label = f"{name}##{key}"
        changed, new = False, value
        if name == "checker_color":
            on = value is not None
            toggled, on = imgui.checkbox(f"checker##{key}", on)
            if toggled:
                self._push(app, "edit", key, [0.18, 0.18, 0.2] if on else None)
            if not on:
                return
            imgui.same_line()
            changed, new = imgui.color_edit3(label, list(value), imgui.ColorEditFlags_.float)
        elif isinstance(value, bool):
            changed, new = imgui.checkbox(label, value)
        elif isinstance(value, int):
            changed, new = imgui.input_int(label, value)
        elif isinstance(value, float):
            if name in _UNIT:
                changed, new = imgui.slider_float(label, value, 0.0, 1.0)
            else:
                changed, new = imgui.drag_float(label, value, _SPEED.get(name, 0.01), _MIN.get(name, 0.0), 0.0, "%.4g")
        elif isinstance(value, tuple) and len(value) == 3:
            if name in _COLOURS or name.endswith("color"):
                changed, new = imgui.color_edit3(label, list(value), imgui.ColorEditFlags_.float)
            else:
                changed, new = imgui.drag_float3(
                    label, list(value), _SPEED.get(name, 0.01), _MIN.get(name, 0.0), 0.0, "%.4g"
                )
        else:
            imgui.text(f"{name}: {value}")
        if changed and new != value:
            self._push(app, "edit", key, to_json(_tidy(new)))

    def _render(self, app) -> None:
        imgui = self.imgui
        scene = app.panel.editor.scene
        changed, v = imgui.slider_int("max bounces", scene.render.max_bounces, 0, 32)
        if changed:
            self._push(app, "edit", "render.max_bounces", v)
        self._display(app, scene)
        changed, v = imgui.input_int("sample cap", app.progressive.max_samples, 1, 64)
        if changed and SETTINGS["max_samples"][0](v):
            self._push(app, "set", "max_samples", v)
        changed, v = imgui.combo("view", VIEWS.index(app.view), list(VIEWS))
        if changed:
            self._push(app, "set", "view", VIEWS[v])
        changed, v = imgui.checkbox("pause lights", app.paused)
        if changed:
            self._push(app, "set", "paused", v)
        changed, v = imgui.slider_int("speed (x2 steps)", app.speed_level, -5, 5)
        if changed:
            self._push(app, "set", "speed_level", v)
        ms = app.progressive.motion_frame_ms or 0.0
        changed, v = imgui.drag_float("motion frame ms", ms, 0.5, 0.0, 1000.0, "%.1f (0: off)")
        if changed:
            self._push(app, "set", "motion_frame_ms", float(v))
        changed, v = imgui.checkbox("float64 shader", app.panel.double)
        if changed:
            self._push(app, "set", "double", v)
        imgui.same_line()
        changed, v = imgui.checkbox("general shader", app.panel.general)
        if changed:
            self._push(app, "set", "general_shader", v)

    def _display(self, app, scene) -> None:
        """[render] exposure and tone_map (display only: the window, .png, F12; docs/model.md)."""
        imgui = self.imgui
        changed, v = imgui.slider_float("exposure (EV)", scene.render.exposure, -MAX_EXPOSURE, MAX_EXPOSURE, "%.2f")
        if changed:
            self._push(app, "edit", "render.exposure", float(v))
        names = list(TONE_MAPS)
        changed, v = imgui.combo("tone map", names.index(scene.render.tone_map), names)
        if changed:
            self._push(app, "edit", "render.tone_map", names[v])
        if scene.sky.environment is not None:  # [sky] image: the map's intensity, rotation and light switch
            changed, v = imgui.drag_float("sky intensity", scene.sky.intensity, 0.01, 0.0, 1e6, "%.3g")
            if changed:
                self._push(app, "edit", "sky.intensity", float(v))
            changed, v = imgui.slider_float("sky rotation", scene.sky.rotation, -360.0, 360.0, "%.1f deg")
            if changed:
                self._push(app, "edit", "sky.rotation", float(v))
            changed, v = imgui.checkbox("sky lights the scene (IBL)", scene.sky.light)
            if changed:
                self._push(app, "edit", "sky.light", bool(v))

    def _plot(self, app) -> None:
        imgui, implot = self.imgui, self.implot
        editor = app.panel.editor
        sel, scene = editor.selection, editor.scene
        glass = glass_list(scene)  # glass spheres and glass meshes (each transparent material of a mesh)
        chosen = [g for g in glass if (g[0], g[1]) == (sel.kind, sel.index)]
        if not glass:
            imgui.text_wrapped("no glass sphere or mesh (transparency > 0) to plot")
            return
        kind, index, label, ior = (chosen or glass)[0]
        if self._curves is None or self._curves[0] != ior:
            self._curves = (ior, fresnel_curves(ior))
        c = self._curves[1]
        imgui.text_wrapped(", ".join(g[2] for g in glass))
        imgui.text(
            f"{label}, ior {ior:.4g}"
            + (f": critical angle {c.critical_angle:.2f} deg (11)" if c.critical_angle is not None else "")
        )
        if implot.begin_plot("##fresnel", imgui.ImVec2(-1, 300)):
            implot.setup_axes("incidence (deg)", "R")
            implot.setup_axes_limits(0.0, 90.0, 0.0, 1.02, implot.Cond_.always)
            implot.setup_legend(implot.Location_.west)
            for label, ys in (
                ("exact, outside (8)-(10)", c.exact_outside),
                ("exact, inside", c.exact_inside),
                ("Schlick, outside", c.schlick_outside),
                ("Schlick, inside", c.schlick_inside),
            ):
                implot.plot_line(label, c.angle, np.ascontiguousarray(ys, dtype=np.float64))
            if c.critical_angle is not None:
                implot.plot_inf_lines("critical angle (11)", np.array([c.critical_angle]))
            implot.end_plot()

    def _inspector(self, app) -> None:
        draw_tab(self.imgui, app, app.panel.inspection, lambda *event: self._push(app, *event))

    def close(self) -> None:
        self.backend.shutdown()
        self.implot.destroy_context(self.plot_context)
        self.imgui.destroy_context(self.context)


def _tidy(value: Any) -> Any:
    """ImGui edits float32: keep the shortest decimal that float32 value prints as (0.783, not
    0.7829999923706055), so a saved scene reads as a person would write it."""
    if isinstance(value, (list, tuple)):
        return tuple(_tidy(v) for v in value)
    if isinstance(value, float):
        return float(str(np.float32(value)))
    return value


def _describe(kind: str, item) -> str:
    if kind == "sphere":
        return " (glass)" if item.transparency > 0 else " (mirror)" if item.reflectivity > 0 else ""
    if kind == "mesh":
        name = f" {Path(item.file).name}" if item.file else ""
        return f"{name} ({len(item.geometry.faces)} triangles{', glass' if item.transparency > 0 else ''})"
    if kind == "light":
        return f" (orbits {item.orbit_speed:g} deg/s)" if item.orbit_speed else ""
    return " (checker)" if getattr(item, "checker_color", None) is not None else ""


def glass_list(scene) -> list[tuple[str, int, str, float]]:
    """(kind, index, label, ior) of every glass sphere and every transparent material of a mesh."""
    from ..core.mesh_materials import mesh_materials

    out = [("sphere", i, f"sphere {i}", s.ior) for i, s in enumerate(scene.spheres) if s.transparency > 0.0]
    for i, m in enumerate(scene.meshes):
        for k, mat in enumerate(mesh_materials(m)):
            if mat.transparency > 0.0:
                name = f"mesh {i}" + (f" material {k} {mat.name!r}" if mat.name != "scene" else "")
                out.append(("mesh", i, name, mat.ior))
    return out
