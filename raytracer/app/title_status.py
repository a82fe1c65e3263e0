"""The window title: frame time, frame rate and samples, then the view, pause, speed and reduced
size; or the last failed reload's error until it is fixed (dm_control's viewer `Status`)."""

from __future__ import annotations

import sys
from typing import Any

from ..errors import ShaderCompileError, one_line
from .input_map import SPEED_STEP

TITLE = "Raytracer"


class FrameClock:
    """Frame time averaged over about half a second, for the title."""

    def __init__(self, now: float) -> None:
        self.start, self.frames = now, 0

    def tick(self, now: float, samples: int = 1) -> str | None:
        self.frames += 1
        elapsed = now - self.start
        if elapsed < 0.5:
            return None
        ms = 1000.0 * elapsed / self.frames
        self.start, self.frames = now, 0
        return f"{TITLE} - {ms:.1f} ms/frame ({1000.0 / ms:.0f} fps) - {samples} sample{'s' * (samples != 1)}"


def title_line(e: Exception) -> str:
    """One line for the title: the first line of a driver log that names an error, else the first."""
    lines = [line.strip() for line in str(e).splitlines() if line.strip()] or [type(e).__name__]
    return one_line(next((line for line in lines[1:] if "error" in line.lower()), lines[0]), 200)


class TitleStatus:
    def __init__(self) -> None:
        self.line = TITLE  # the frame clock's latest line
        self.errors: dict[str, str] = {}  # 'scene' / 'shaders' -> the failed reload's title line
        self._clock = FrameClock(0.0)

    def start(self, now: float) -> None:
        self._clock = FrameClock(now)

    def tick(self, now: float, samples: int) -> bool:
        """Count a drawn frame; True when the frame-time line changed (about twice a second)."""
        line = self._clock.tick(now, samples)
        if line:
            self.line = line
        return line is not None

    def failed(self, what: str, e: Exception) -> None:
        self.errors[what] = title_line(e)

    def recovered(self, what: str) -> None:
        self.errors.pop(what, None)

    def text(self, view: str, paused: bool, speed_level: int, reduced_size: tuple[int, int] | None) -> str:
        if self.errors:
            return f"{TITLE} - error: {next(iter(self.errors.values()))}"
        parts = [self.line]
        if view != "shaded":
            parts.append(f"view {view}")
        if paused:
            parts.append("lights paused")
        if speed_level:
            parts.append(f"speed x{SPEED_STEP**speed_level:g}")
        if reduced_size is not None:
            parts.append(f"moving: drawn at {reduced_size[0]}x{reduced_size[1]}")
        return " - ".join(parts)


class StatusReport:
    """Says on stderr and in the window title what failed (a scene or shader edit, a view) and what
    works again; a driver log keeps its lines."""

    def __init__(self, window: Any, title: TitleStatus) -> None:
        self.window, self.title = window, title

    def failed(self, app: Any, what: str, e: Exception, doing: str) -> None:
        self.title.failed(what, e)
        text = str(e) if isinstance(e, ShaderCompileError) else one_line(str(e))
        print(f"error: {doing}: {text}", file=sys.stderr, flush=True)
        self.show(app)

    def recovered(self, app: Any, what: str, message: str) -> None:
        self.title.recovered(what)
        print(message, file=sys.stderr, flush=True)
        self.show(app)

    def show(self, app: Any) -> None:
        self.window.set_title(self.title.text(app.view, app.paused, app.speed_level, app.progressive.reduced_size))
