"""The ray inspector in the window: the inspect events, the inspected tree, the "Inspector" tab and the
overlay's geometry.  No GL here (raytracer/window/ray_overlay.py draws the geometry).

A right click on the image (panel open) pushes ["inspect", X, Y, W, H]: pixel (X, Y), row 0 at the top,
of the W x H framebuffer.  Like a panel edit it is applied at the start of the next frame, live and in
a replay alike, and recorded; the tree is computed there by raytracer/inspector/ for the camera and
light time of that frame.  ["inspect_clear"] removes it (the tab's Clear button).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.scene import Camera, Scene
from ..errors import UserError, one_line
from ..inspector import RayNode, RayTree, inspect_scene

INSPECT_KINDS = ("inspect", "inspect_clear")
SKY_LENGTH = 100.0  # scene units drawn of a ray that leaves the scene
# Overlay colours (linear RGB as the framebuffer takes them): the ray kinds, then the shadow rays.
COLOURS = {
    "primary": (1.0, 1.0, 1.0),
    "reflected": (0.2, 0.75, 1.0),
    "refracted": (1.0, 0.3, 0.9),
    "indirect": (0.6, 0.6, 0.6),
    "unblocked": (1.0, 0.9, 0.1),
    "attenuated": (1.0, 0.5, 0.0),
    "blocked": (1.0, 0.1, 0.1),
    "hit": (0.1, 1.0, 0.2),
}
MAX_SIZE = 1 << 15  # as a recording's window sizes


def _pixel(v: Any, limit: int) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and 0 <= v < limit


def check_inspect_event(ev: list) -> str | None:
    """What is wrong with an inspect event read from a recording, or None."""
    kind, args = ev[0], ev[1:]
    if kind == "inspect_clear":
        return "'inspect_clear' takes no arguments" if args else None
    ok = len(args) == 4 and all(_pixel(a, MAX_SIZE + 1) for a in args)
    if not ok or not (args[0] < args[2] and args[1] < args[3]):
        return "'inspect' needs X, Y, W, H: a pixel (X, Y) inside a W x H framebuffer"
    return None


@dataclass(frozen=True)
class Segment:
    """One line of the overlay, world space, and what it is (a key of COLOURS)."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    kind: str


def shadow_kind(transmittance: tuple[float, float, float]) -> str:
    """unblocked (T = 1), blocked (T = 0) or attenuated (anything between), per the local term's T_l."""
    if all(c == 1.0 for c in transmittance):
        return "unblocked"
    if all(c == 0.0 for c in transmittance):
        return "blocked"
    return "attenuated"


def overlay_geometry(tree: RayTree) -> tuple[list[Segment], list[tuple[float, float, float]]]:
    """The tree's segments (each ray to its hit or SKY_LENGTH along it; each traced shadow ray to its
    light point) and its hit points, in world space."""
    segments: list[Segment] = []
    points: list[tuple[float, float, float]] = []

    def walk(node: RayNode) -> None:
        if node.hit is None:
            end = tuple(float(o + SKY_LENGTH * d) for o, d in zip(node.origin, node.direction, strict=True))
            segments.append(Segment(node.origin, end, node.kind))  # type: ignore[arg-type]
        else:
            segments.append(Segment(node.origin, node.hit.point, node.kind))
            points.append(node.hit.point)
            for light in node.hit.local.lights:
                if light.transmittance is not None:  # n_f.l <= 0: no shadow ray
                    segments.append(Segment(node.hit.point, light.point, shadow_kind(light.transmittance)))
        for child in node.children:
            walk(child)

    walk(tree.root)
    return segments, points


def camera_of(fly: Any) -> Camera:
    """The scene Camera of the window's FlyCamera."""
    return Camera(tuple(float(c) for c in fly.position), float(fly.yaw), float(fly.pitch), float(fly.fov))


def project(camera: Camera, width: int, height: int, point: Any) -> tuple[float, float] | None:
    """Where a world point appears in a width x height image (pixel coordinates, row 0 at the top, the
    pixel centre at +0.5), the inverse of eq. (1)'s pixel ray; None behind the camera."""
    from ..reference.camera import camera_basis

    f, r, u = camera_basis(camera)
    v = np.asarray(point, float) - np.asarray(camera.position, float)
    z = float(v @ f)
    if z <= 0.0:
        return None
    focal = np.tan(np.radians(camera.fov) / 2.0)
    x_ndc = float(v @ r) / (z * focal * width / height)
    y_ndc = float(v @ u) / (z * focal)
    return (x_ndc + 1.0) * width / 2.0, (1.0 - y_ndc) * height / 2.0


class Inspection:
    """The inspected pixel's tree, as the last inspect event left it (None after a clear)."""

    def __init__(self) -> None:
        self.tree: RayTree | None = None
        self.camera: Camera | None = None  # the camera it was traced from
        self.gpu_note = ""  # how the GPU value was read back
        self.error = ""  # one line: why the last inspect event gave no tree
        self.geometry: tuple[list[Segment], list[tuple[float, float, float]]] | None = None
        self.serial = 0  # counts the trees, so the overlay knows when to upload again

    def apply(self, host: Any, event: list) -> None:
        """An inspect event at the start of a frame: the tree at the host's camera and light time, or clear."""
        if event[0] == "inspect_clear":
            self.tree = self.camera = self.geometry = None
            self.error = ""
            self.serial += 1
            return
        x, y, width, height = event[1:]
        camera = camera_of(host.camera)
        scene: Scene = host.scene
        scene = dataclasses.replace(scene, camera=camera).with_overrides(width, height)
        try:
            tree = inspect_scene(scene, x, y, host.light_time)
        except UserError as e:
            self.error = one_line(str(e), 200)
            return
        tree, self.gpu_note = _with_gpu_value(tree, host, x, y, width, height)
        self.tree, self.camera, self.error = tree, camera, ""
        self.geometry = overlay_geometry(tree)
        self.serial += 1

    def log_field(self) -> list[int] | None:
        """--log-state's "inspected": the pixel whose tree is shown."""
        return None if self.tree is None else list(self.tree.pixel)


def _with_gpu_value(tree: RayTree, host: Any, x: int, y: int, width: int, height: int) -> tuple[RayTree, str]:
    """The GPU's value of the pixel, read back from the frame on the screen (the running mean of its samples)."""
    progressive = getattr(host, "progressive", None)
    target = getattr(progressive, "target", None)
    if target is None or (target.width, target.height) != (width, height):
        return tree, "GPU: the frame on the screen was drawn at another size"
    value = target.read()[y, x]
    samples = progressive.samples
    return tree.with_gpu_radiance(value), f"GPU: the frame's running mean of {samples} sample(s)"
