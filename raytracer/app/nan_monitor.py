"""Counts non-finite pixels on read-backs of the float target, and warns once per frame that has any.

Checked once per `interval` seconds, on every screenshot and on every frame a replay writes;
never every frame (a read-back of a 1200x800 float target costs milliseconds).  A NaN in any
sample stays in the running mean, so an occasional check finds it.
"""

from __future__ import annotations

import sys

import numpy as np

NAN_CHECK_INTERVAL = 1.0


def count_nonfinite(image: np.ndarray) -> int:
    """Pixels with a NaN or an infinity in any channel (1 ms for 1200x800 when there are none)."""
    finite = np.isfinite(image)
    if finite.all():
        return 0
    return int(image.size // image.shape[-1] - np.count_nonzero(finite.all(axis=-1)))


class NanMonitor:
    def __init__(self, interval: float = NAN_CHECK_INTERVAL) -> None:
        self.interval = interval
        self.total = 0  # non-finite pixels found, summed over all checks
        self.checks = 0
        self._next = 0.0

    def due(self, clock: float) -> bool:
        return clock >= self._next

    def check(self, image: np.ndarray, clock: float, frame: int, context: str) -> int:
        """Count `image`'s non-finite pixels (and warn, naming the frame and `context`); the next
        periodic check is due `interval` seconds after `clock`."""
        bad = count_nonfinite(image)
        self.checks += 1
        self._next = clock + self.interval
        if bad:
            self.total += bad
            print(f"warning: frame {frame}: {bad} pixels are NaN or Inf ({context})", file=sys.stderr, flush=True)
        return bad
