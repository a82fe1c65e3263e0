"""The interfaces the application is written against.  No GL here: the window, the frame sources
and the GPU renderer satisfy them structurally, and so do the tests' fakes."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    import numpy as np

    from ..core.fly_camera import FlyCamera
    from ..core.scene import Scene, Vec3
    from ..core.schedule import Bands, Sampling
    from .input_map import InputState


@dataclass(frozen=True)
class Frame:
    """One frame's input: its time step, the size to draw at (0 x 0: nothing), where to show it."""

    dt: float
    size: tuple[int, int]
    present_size: tuple[int, int] | None  # None: nowhere (headless)


@runtime_checkable
class WindowLike(Protocol):
    """What the application needs of a window: window.glfw_window.Window, window.null.NullWindow (headless)."""

    input: InputState
    mouse_captured: bool

    def capture_mouse(self, captured: bool) -> None: ...
    def request_close(self) -> None: ...
    def should_close(self) -> bool: ...
    def poll(self) -> None: ...
    def wait(self, seconds: float) -> None: ...
    def swap(self) -> None: ...
    def set_title(self, title: str) -> None: ...
    def toggle_fullscreen(self) -> None: ...
    def time(self) -> float: ...
    def framebuffer_size(self) -> tuple[int, int]: ...
    def close(self) -> None: ...


@runtime_checkable
class FrameSource(Protocol):
    """Where each frame's time step and input come from: frame_sources.LiveFrames, Recorder, ReplayFrames."""

    def start(self) -> None: ...
    def next(self) -> Frame | None: ...  # None: no more frames (the replay is over)
    def close(self) -> None: ...


class Target(Protocol):
    """A float render target: renderer.GpuRenderer.new_target makes gl_objects.RenderTarget."""

    width: int
    height: int

    def read(self) -> np.ndarray: ...
    def delete(self) -> None: ...


class FrameRenderer(Protocol):
    """What the application asks of the renderer (renderer.GpuRenderer)."""

    def draw(
        self,
        camera: FlyCamera,
        lights: tuple[Vec3, ...],
        target: Target,
        sampling: Sampling,
        bands: Bands | None = None,
    ) -> None: ...
    def present(self, target: Target, width: int, height: int) -> None: ...
    def new_target(self, width: int, height: int) -> Target: ...
    def set_scene(self, scene: Scene) -> None: ...
    def set_view(self, view: str) -> None: ...
    def delete(self) -> None: ...


class Overlay(Protocol):
    """Drawn over each presented frame, before the buffers swap (e.g. a control panel)."""

    def draw(self, size: tuple[int, int]) -> None: ...
