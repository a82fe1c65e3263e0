"""Progressive refinement: one more sample into the running mean per frame while nothing changes,
and, while the camera moves, frames traced at reduced resolution so that one takes about
`motion_frame_ms` (docs/performance.md).  No GL here: targets come from the renderer."""

from __future__ import annotations

import math

from .camera import FlyCamera
from .protocols import FrameRenderer, Target
from .sampling import Sampling, window_sampling
from .scene import Vec3

MAX_SAMPLES = 4096  # progressive refinement stops here; the converged image is shown as it is
MOTION_FRAME_MS = 25.0  # while the view moves, render at 1/s of the size so a frame takes about this long
MAX_MOTION_SCALE = 8


class Progressive:
    """The accumulation target, its sample count and the view state it belongs to, and the
    reduced-resolution governor with its own small target."""

    def __init__(self, max_samples: int = MAX_SAMPLES, seed: int = 0, motion_frame_ms: float | None = None) -> None:
        self.max_samples = max_samples
        self.seed = seed
        self.motion_frame_ms = motion_frame_ms  # None: always full resolution
        self.samples = 0  # in `target`, for the current view state
        self.target: Target | None = None
        self.drawn: Target | None = None  # what the last frame drew into (the motion target or `target`)
        self.scale = 1  # 1/s resolution for frames drawn while the view moves
        self.last_scale = 1  # the scale the last frame was drawn at
        self._motion_target: Target | None = None
        self._state: tuple | None = None

    @property
    def converged(self) -> bool:
        return self.samples >= self.max_samples

    @property
    def reduced_size(self) -> tuple[int, int] | None:
        """The size the last frame was traced at, if it was reduced."""
        if self.last_scale > 1 and self.drawn is not None:
            return (self.drawn.width, self.drawn.height)
        return None

    def adapt(self, dt: float) -> None:
        """From the last frame's time, the scale at which a moving frame takes about motion_frame_ms:
        the cost of a full-size frame is about dt * s^2 when it was drawn at 1/s of the size."""
        if self.motion_frame_ms is None or dt <= 0.0:
            return
        full_ms = 1000.0 * dt * self.last_scale**2
        self.scale = min(MAX_MOTION_SCALE, max(1, math.ceil(math.sqrt(full_ms / self.motion_frame_ms))))

    def draw(
        self,
        renderer: FrameRenderer,
        camera: FlyCamera,
        lights: tuple[Vec3, ...],
        size: tuple[int, int],
        context: tuple,
        full: bool = False,
    ) -> Target:
        """Trace this frame's sample and return the target it went into.  `context` is whatever else
        changes the image (scene, view, program); any change starts the mean over.  `full` forbids
        a reduced frame (a screenshot is being taken)."""
        width, height = size
        cam = (width, height, tuple(camera.position), camera.yaw, camera.pitch, camera.fov)
        state = (cam, lights, context)
        camera_moved = self._state is None or cam != self._state[0]  # not just the lights
        if state != self._state:
            self._state, self.samples = state, 0
        reduced = camera_moved and self.motion_frame_ms is not None and self.scale > 1 and not full
        self.last_scale = self.scale if reduced else 1
        if reduced:
            small = self.drawn = self._motion_target_for(renderer, width, height)
            renderer.draw(camera, lights, small, Sampling(0, seed=self.seed))
            return small
        target = self.drawn = self._target_for(renderer, width, height)
        if not self.converged:
            renderer.draw(camera, lights, target, window_sampling(self.samples, self.seed))
            self.samples += 1
        return target

    def _target_for(self, renderer: FrameRenderer, width: int, height: int) -> Target:
        if self.target is None or (self.target.width, self.target.height) != (width, height):
            if self.target is not None:
                self.target.delete()
            self.target = renderer.new_target(width, height)
        return self.target

    def _motion_target_for(self, renderer: FrameRenderer, width: int, height: int) -> Target:
        size = (max(1, width // self.scale), max(1, height // self.scale))
        t = self._motion_target
        if t is None or (t.width, t.height) != size:
            if t is not None:
                t.delete()
            t = self._motion_target = renderer.new_target(*size)
        return t

    def close(self) -> None:
        for t in (self.target, self._motion_target):
            if t is not None:
                t.delete()
        self.target = self._motion_target = self.drawn = None
