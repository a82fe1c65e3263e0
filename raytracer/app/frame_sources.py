"""Where each frame's time step and input come from: the live window, the window with a recorder
around it (--record), or a recording replayed (--replay) in the window or headless."""

from __future__ import annotations

import json
import time
from typing import Any, TextIO

from .input_map import InputState
from .panel_model import EVENT_KINDS
from .protocols import Frame
from .record_file import FORMAT, VERSION, Record


class LiveFrames:
    """Frames as the window delivers them: events polled, dt from the window clock, framebuffer size."""

    def __init__(self, window) -> None:
        self.window = window
        self.last = 0.0

    def start(self) -> None:
        self.last = self.window.time()

    def next(self) -> Frame | None:
        self.window.poll()
        now = self.window.time()
        dt, self.last = now - self.last, now
        size = self.window.framebuffer_size()
        return Frame(dt, size, size)

    def close(self) -> None:
        pass


class Recorder:
    """Wraps a frame source and writes, per frame, its dt and the events the application will see."""

    def __init__(self, frames, input_state: InputState, file: TextIO, header: dict[str, Any]) -> None:
        self.frames, self.input, self.file = frames, input_state, file
        self.size: tuple[int, int] | None = None
        input_state.log = []
        file.write(json.dumps({"format": FORMAT, "version": VERSION, **header}) + "\n")

    def start(self) -> None:
        self.frames.start()

    def next(self) -> Frame | None:
        frame = self.frames.next()
        if frame is None:
            return None
        s = self.input
        events: list[list] = [list(e) for e in s.log]
        s.log.clear()
        if s.mouse_dx or s.mouse_dy:
            events.append(["mouse", s.mouse_dx, s.mouse_dy])
        if s.clicked:
            events.append(["click"])
        if frame.size != self.size:
            self.size = frame.size
            events.append(["resize", *frame.size])
        line: dict[str, Any] = {"dt": frame.dt}
        if events:
            line["events"] = events
        self.file.write(json.dumps(line) + "\n")
        return frame

    def close(self) -> None:
        self.frames.close()
        self.file.close()


class ReplayFrames:
    """Frames from a Record: each one's events applied to `input` exactly as the window's callbacks
    applied them, and its recorded dt.

    With a live `window` (replay in the window) its events are polled and dropped (Esc stops the
    replay), frames are paced to the recorded times, and each is shown at the window's own size.
    `size`, when given, replaces the recorded sizes (except 0 x 0) for a headless image sequence.
    """

    def __init__(self, record: Record, window=None, pace: bool = False, size: tuple[int, int] | None = None) -> None:
        self.record = record
        self.window = window
        self.pace = pace
        self.size_override = size
        self.input = InputState()
        h = record.header
        self.size = (int(h.get("width", 0)), int(h.get("height", 0)))
        self.index = 0
        self._elapsed = 0.0
        self._t0 = 0.0

    def start(self) -> None:
        self._t0 = time.monotonic()

    def next(self) -> Frame | None:
        present = None
        if self.window is not None:
            self.window.poll()
            pressed, *_ = self.window.input.take_events()
            if "escape" in pressed:
                return None
            present = self.window.framebuffer_size()
        if self.index >= len(self.record.frames):
            return None
        dt, events = self.record.frames[self.index]
        self.index += 1
        s = self.input
        for ev in events:
            kind = ev[0]
            if kind == "press":
                s.press(ev[1])
            elif kind == "release":
                s.release(ev[1])
            elif kind == "mouse":
                s.mouse_dx, s.mouse_dy = s.mouse_dx + ev[1], s.mouse_dy + ev[2]
            elif kind == "click":
                s.clicked = True
            elif kind == "resize":
                self.size = (ev[1], ev[2])
            elif kind in EVENT_KINDS:
                s.push_panel(list(ev))
        if self.pace:
            self._elapsed += dt
            ahead = self._elapsed - (time.monotonic() - self._t0)
            if ahead > 0:
                time.sleep(min(ahead, 1.0))
        size = self.size
        if self.size_override is not None and size[0] and size[1]:
            size = self.size_override
        return Frame(dt, size, present)

    def close(self) -> None:
        pass
