"""The ipywidgets beside the viewer: orbit, max_bounces, pause lights, view, exposure and tone map
(display only, as [render]'s), and the selected object's material, whose edits go through
app/panel_model.apply_edit (the scene's own rules; a refused value leaves the scene and shows why)."""

from __future__ import annotations

import html
from typing import Any

import ipywidgets as w

from ..app.panel_model import FIELDS, key_of, value_of
from ..core import rules
from ..core.rules import MAX_BOUNCES, MAX_EXPOSURE, VIEWS
from ..errors import UserError, one_line

MATERIAL = ("color", "checker_color", "reflectivity", "transparency", "ior")  # shown of FIELDS, in this order
_RANGES = {"reflectivity": (0.0, 1.0), "transparency": (0.0, 1.0), "ior": (1.0, 3.0)}


def to_hex(rgb: tuple[float, float, float]) -> str:
    """A linear colour in [0, 1] as the colour picker's #rrggbb (each channel x 255, no curve)."""
    return "#" + "".join(f"{round(min(1.0, max(0.0, c)) * 255):02x}" for c in rgb)


def from_hex(text: str) -> tuple[float, float, float]:
    return tuple(int(text[i : i + 2], 16) / 255.0 for i in (1, 3, 5))  # type: ignore[return-value]


class ViewerPanel:
    """The widgets of one Viewer; `box` is the canvas with them beside it."""

    def __init__(self, viewer: Any) -> None:  # a viewer.Viewer (not imported: viewer.py imports this module)
        self.viewer = viewer
        scene = viewer.scene
        self.orbit = w.Checkbox(value=viewer.controls.orbit, description="Orbit (drag)")
        self.bounces = w.IntSlider(value=scene.render.max_bounces, min=0, max=MAX_BOUNCES, description="max_bounces")
        self.paused = w.Checkbox(value=viewer.paused, description="Pause lights")
        self.view = w.Dropdown(options=list(VIEWS), value=viewer.view, description="View")
        self.speed = w.HTML()
        tone = [self.orbit, self.bounces, self.paused, self.view]
        self.exposure = w.FloatSlider(
            value=viewer.exposure, min=-MAX_EXPOSURE, max=MAX_EXPOSURE, step=0.25, description="Exposure"
        )
        self.exposure.observe(self._on_exposure, names="value")
        self.tone_map = w.Dropdown(options=list(rules.TONE_MAPS), value=viewer.tone_map, description="Tone map")
        self.tone_map.observe(self._on_tone_map, names="value")
        tone += [self.exposure, self.tone_map]
        self.material_title = w.HTML()
        self.material = w.VBox()
        self.status = w.HTML()
        self._rows: list[tuple[str, Any]] = []  # (scene key, widget) of the material widgets shown
        self._shown: tuple | None = None  # the selection they belong to
        self._updating = False  # widget values being set from the scene: not an edit
        self.orbit.observe(self._on_orbit, names="value")
        self.bounces.observe(self._on_bounces, names="value")
        self.paused.observe(self._on_paused, names="value")
        self.view.observe(self._on_view, names="value")
        side = w.VBox([*tone, self.speed, self.material_title, self.material, self.status])
        self.box = w.HBox([viewer, side])
        self.refresh()

    # ---- widget -> viewer

    def _on_orbit(self, change: dict) -> None:
        self.viewer.controls.orbit = bool(change["new"])

    def _on_bounces(self, change: dict) -> None:
        if not self._updating:
            self._edit("render.max_bounces", int(change["new"]))

    def _on_paused(self, change: dict) -> None:
        if self._updating:
            return
        self.viewer.paused = bool(change["new"])
        self.viewer.request_draw()

    def _on_view(self, change: dict) -> None:
        if self._updating:
            return
        if not self.viewer.set_view(change["new"]):
            self.view.value = self.viewer.view
        self._show_status()

    def _on_exposure(self, change: dict) -> None:
        self.viewer.exposure = float(change["new"])
        self.viewer.request_draw()

    def _on_tone_map(self, change: dict) -> None:
        self.viewer.tone_map = change["new"]
        self.viewer.request_draw()

    def _edit(self, key: str, value: Any) -> None:
        try:
            self.viewer.edit(key, value)
            self.viewer.error = ""
        except UserError as e:
            self.viewer.error = one_line(str(e), 200)
            self.refresh()  # the widgets back to the scene's values: a refused edit must not stay shown
        self._show_status()

    # ---- viewer -> widgets

    def show_state(self) -> None:
        """Pause, view and speed as the viewer holds them (after a key changed them)."""
        self._updating = True
        try:
            self.paused.value = self.viewer.paused
            self.view.value = self.viewer.view
        finally:
            self._updating = False
        self.refresh_speed()
        self._show_status()

    def refresh_speed(self) -> None:
        self.speed.value = f"speed {self.viewer.move_speed:g} units/s (wheel)"

    def _show_status(self) -> None:
        tree = self.viewer.inspected
        lines = []
        if tree is not None:
            hit = tree.root.hit
            what = hit.object if hit is not None else "the sky"
            lines.append(f"inspected ({tree.pixel[0]}, {tree.pixel[1]}): {what}, {tree.rays} rays")
        if self.viewer.error:
            lines.append(f"<span style='color:#b00'>{html.escape(self.viewer.error, quote=False)}</span>")
        self.status.value = "<br>".join(lines)

    def refresh(self) -> None:
        """The widgets from the viewer's scene and selection (after an edit, an inspect, a revert)."""
        self.refresh_speed()
        self._show_status()
        sel, scene = self.viewer.selection, self.viewer.scene
        self._updating = True
        try:
            self.bounces.value = scene.render.max_bounces
            if (sel.kind, sel.index) == self._shown and sel.valid_in(scene):
                for key, widget in self._rows:  # the same object: its values, in place
                    value = value_of(scene, key)
                    widget.value = to_hex(value) if isinstance(widget, w.ColorPicker) else float(value)
                return
            self._rebuild(sel, scene)
        finally:
            self._updating = False

    def _rebuild(self, sel: Any, scene: Any) -> None:
        self._shown, self._rows = (sel.kind, sel.index), []
        for child in self.material.children:
            child.close()
        if not sel.valid_in(scene):
            self.material_title.value = "<b>Material</b>: right click an object"
            self.material.children = ()
            return
        self.material_title.value = f"<b>Material of {sel.kind}[{sel.index}]</b>"
        rows = []
        for name in MATERIAL:
            if name not in FIELDS.get(sel.kind, ()):
                continue
            key = key_of(sel.kind, sel.index, name)
            value = value_of(scene, key)
            if name in _RANGES:
                lo, hi = _RANGES[name]
                widget = w.FloatSlider(value=float(value), min=lo, max=hi, step=0.01, description=name)
            elif value is None:
                continue  # no colour (a plane without a checker)
            else:
                widget = w.ColorPicker(value=to_hex(value), description=name, concise=False)
            widget.observe(self._material_handler(key), names="value")
            rows.append(widget)
            self._rows.append((key, widget))
        self.material.children = tuple(rows)

    def _material_handler(self, key: str):
        def handle(change: dict) -> None:
            if self._updating:
                return
            value = change["new"]
            self._edit(key, from_hex(value) if isinstance(value, str) else float(value))

        return handle

    def close(self) -> None:
        """Close every widget of the panel with its Layout and Style (ipywidgets keeps those registered)."""
        for child in (*self.material.children, *self.box.children[1].children, self.box.children[1], self.box):
            close_widget(child)


def close_widget(widget: Any) -> None:
    """Close `widget` and the Layout and Style widgets it holds: Widget.close leaves those in the
    registry, a few kB each, for the life of the kernel."""
    for part in (getattr(widget, "layout", None), getattr(widget, "style", None)):
        if isinstance(part, w.Widget):
            part.close()
    widget.close()

