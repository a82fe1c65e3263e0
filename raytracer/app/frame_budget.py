"""The reduced-resolution governor of light_motion "scaled": the scale 1/s at which a moving frame
(camera or lights) takes about the motion budget, from the frame times alone, so a replay fed the
recorded times makes the same choices.  No GL here.

A frame's time is a part that does not shrink with the traced size (presenting and swapping the
whole window, the Python frame: about 19 ms of a 1200x800 window under Xvfb on llvmpipe) plus the
tracing.  Assuming that all of it shrinks with the pixel count (the bands mode's governor) drives
such a window down to 1/8 of its size, 150x100, where the tracing is under 1 ms.  So this governor
keeps the recent mean frame time of each scale it drew, goes finer only to a scale measured within
the budget, and tries one step finer now and then to measure it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

EMA_WEIGHT = 0.3  # of a new frame time in a scale's running mean
RECENT_FRAMES = 60  # a scale's mean older than this many frames is forgotten (the view or the load changed)
PROBE_EVERY = 15  # frames between tries of an unmeasured finer scale (a try may be one slow frame)
OVER = 1.15  # a scale's mean above OVER x budget makes the governor go coarser (no flicker around the budget)


@dataclass
class ScaleGovernor:
    max_scale: int = 8
    scale: int = 1  # what the next moving frame is traced at: 1/scale of the window's width and height
    _frame: int = 0
    _means: dict[int, tuple[float, int]] = field(default_factory=dict)  # scale -> (mean ms, frame last drawn)
    _probed: int = -PROBE_EVERY

    def mean(self, scale: int) -> float | None:
        """The recent mean frame time at `scale`, if it was drawn within RECENT_FRAMES frames."""
        m = self._means.get(scale)
        return m[0] if m is not None and self._frame - m[1] <= RECENT_FRAMES else None

    def update(self, ms: float, drawn_scale: int | None, budget_ms: float) -> int:
        """Count the last frame (`ms` long, traced at `drawn_scale`; None: it traced nothing) and return
        the scale for the next moving frame."""
        self._frame += 1
        if drawn_scale is not None:
            old = self.mean(drawn_scale)
            self._means[drawn_scale] = (ms if old is None else old + EMA_WEIGHT * (ms - old), self._frame)
        s = self.scale
        now = self.mean(s)
        if now is None:  # nothing recent drawn at this scale (the frames were still, at full size)
            return s
        if now > OVER * budget_ms:
            # as if the whole frame shrank with the pixels: at least one step, too coarse rather than too slow
            jump = math.ceil(s * math.sqrt(now / budget_ms))
            self.scale = min(self.max_scale, max(s + 1, jump))
        elif s > 1 and now <= budget_ms:
            finer = self.mean(s - 1)
            if finer is not None and finer <= budget_ms:
                self.scale = s - 1
            elif finer is None and self._frame - self._probed >= PROBE_EVERY:
                self.scale, self._probed = s - 1, self._frame
        return self.scale
