"""Progressive refinement: one more sample into the running mean per frame while nothing changes;
while the camera or the lights move, frames traced at reduced resolution so that a frame takes about
`motion_frame_ms`, each an image of one state (or, with light_motion "bands", while only the lights
move, frames that trace 1/k of the rows at full resolution over the last lights' image;
docs/performance.md, "The window").  No GL here: targets come from the renderer."""

from __future__ import annotations

import math

from ..core.fly_camera import FlyCamera
from ..core.scene import Vec3
from ..core.schedule import Bands, Sampling, window_sampling
from .frame_budget import ScaleGovernor
from .protocols import FrameRenderer, Target

MAX_SAMPLES = 4096  # progressive refinement stops here; the converged image is shown as it is
MOTION_FRAME_MS = 25.0  # while the view moves, render at 1/s of the size so a frame takes about this long
MAX_MOTION_SCALE = 8  # light_motion "bands" (and the recordings made with it): 1/8 at the coarsest
MAX_SCALED_MOTION_SCALE = 16  # "scaled": down to 1/16 (75x50 of 1200x800) where 1/8 is over budget (a 100k glass mesh)
MAX_LIGHT_PHASES = 12  # light_motion "bands": while only the lights move, a frame traces at least 1/12 of the rows
LIGHT_MOTIONS = ("scaled", "bands")  # how frames are drawn while only the lights move; the first is the default


class Progressive:
    """The accumulation target, its sample count and the view state it belongs to, and the
    reduced-resolution governor with its own small target."""

    def __init__(
        self,
        max_samples: int = MAX_SAMPLES,
        seed: int = 0,
        motion_frame_ms: float | None = None,
        light_motion: str = LIGHT_MOTIONS[0],
    ) -> None:
        if light_motion not in LIGHT_MOTIONS:
            raise ValueError(f"light motion '{light_motion}' is not one of {', '.join(LIGHT_MOTIONS)}")
        self.max_samples = max_samples
        self.seed = seed
        self.motion_frame_ms = motion_frame_ms  # None: always full resolution
        self.light_motion = light_motion  # scaled: moving lights are drawn like a moving camera; bands: see draw()
        self.samples = 0  # in `target`, for the current view state
        self.target: Target | None = None
        self.drawn: Target | None = None  # what the last frame drew into (the motion target or `target`)
        self.scale = 1  # 1/s resolution for frames drawn while the view moves
        self.last_scale = 1  # the scale the last frame was drawn at
        self.phases = 1  # while only the lights move: a frame traces the bands of one phase in `phases`
        self.bands: Bands | None = None  # the rows the last frame traced, if not all
        self.governor = ScaleGovernor(MAX_SCALED_MOTION_SCALE)  # "scaled": the scale from measured frame times
        self._traced = False  # the last frame traced something (a converged one does not)
        self._phase = 0
        self._view: tuple | None = None  # camera and context that every pixel of `target` was traced for
        self._mixed = False  # target holds rows traced for different light positions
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

    @property
    def last_fraction(self) -> float:
        """The fraction of the full image's pixels that the last frame traced."""
        if self.last_scale > 1:
            return 1.0 / self.last_scale**2
        return 1.0 / self.bands.count if self.bands is not None else 1.0

    def adapt(self, dt: float) -> None:
        """From the last frame's time, the scale at which a moving frame takes about motion_frame_ms
        (frame_budget.ScaleGovernor); with light_motion "bands", as before it, the scale and the number
        of band phases for frames where only the lights move from the assumption that a full-size frame
        costs dt / f when the last frame traced the fraction f of its pixels."""
        if self.motion_frame_ms is None or dt <= 0.0:
            return
        if self.light_motion == "scaled":
            drawn = self.last_scale if self._traced else None
            self.scale = self.governor.update(1000.0 * dt, drawn, self.motion_frame_ms)
            return
        full_ms = 1000.0 * dt / self.last_fraction
        self.scale = min(MAX_MOTION_SCALE, max(1, math.ceil(math.sqrt(full_ms / self.motion_frame_ms))))
        self.phases = min(MAX_LIGHT_PHASES, max(1, math.ceil(full_ms / self.motion_frame_ms)))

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
        state, view = (cam, lights, context), (cam, context)
        camera_moved = self._state is None or cam != self._state[0]  # not just the lights
        lights_moved = self._state is not None and lights != self._state[1]
        lights_only = state != self._state and view == self._view  # every pixel shows this view
        if state != self._state or self._mixed:
            self._state, self.samples = state, 0
        scaled = self.light_motion == "scaled"
        moving = camera_moved or (scaled and lights_moved)  # a frame of one state, small enough for the budget
        reduced = moving and self.motion_frame_ms is not None and self.scale > 1 and not full
        banded = not scaled and lights_only and self.motion_frame_ms is not None and self.phases > 1 and not full
        self.last_scale = self.scale if reduced else 1
        self.bands = Bands(self._phase % self.phases, self.phases) if banded else None
        self._traced = True
        if reduced:
            small = self.drawn = self._motion_target_for(renderer, width, height)
            renderer.draw(camera, lights, small, Sampling(0, seed=self.seed))
            return small
        target = self.drawn = self._target_for(renderer, width, height)
        if banded:  # the other rows keep the last lights' image: at most phases - 1 frames old
            renderer.draw(camera, lights, target, Sampling(0, seed=self.seed), self.bands)
            self._phase += 1
            self._mixed = True
            return target
        self._view, self._mixed = view, False
        if not self.converged:
            renderer.draw(camera, lights, target, window_sampling(self.samples, self.seed))
            self.samples += 1
        else:
            self._traced = False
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
