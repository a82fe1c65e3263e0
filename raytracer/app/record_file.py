"""The --record file: its format, its reader, and the start settings a run takes from it.

`--record FILE` writes JSON lines: a header (the start state), then one line per frame with its
frame time `dt` and the input events that arrived before it, in order:

    {"format": "raytracer-record", "version": 1, "scene": "/abs/scene.toml", "time": 0.0, "view": "shaded", ...}
    {"dt": 0.0, "events": [["resize", 320, 200]]}
    {"dt": 0.0161, "events": [["press", "forward"], ["mouse", 12.0, -3.0]]}
    {"dt": 0.0158}

Events: ["press", ACTION] / ["release", ACTION] (action names of input_map.BINDINGS), ["mouse", DX, DY]
(the frame's summed motion while the mouse was captured), ["click"], ["resize", W, H] (the
framebuffer size from this frame on; 0 x 0 is minimised), and the control panel's ["edit", KEY,
VALUE], ["set", NAME, VALUE] and ["revert"] (raytracer/app/panel_model.py; version 2 added them, and a
version 1 recording replays as it did).  Floats are written with Python's
shortest round-trip repr, so a replay feeds Application.process_input the same InputState with
the same dt and reproduces every camera state bit for bit.  Changes to the scene or shader files
are not recorded: a replay uses the files as they are when it runs.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..core.rules import MAX_PIXELS, MAX_SEED, MAX_SPP, VIEWS
from ..errors import UserError, one_line
from .input_map import ACTIONS
from .panel_model import EVENT_KINDS
from .panel_model import check_event as check_panel_event
from .progressive import LIGHT_MOTIONS, MOTION_FRAME_MS

FORMAT = "raytracer-record"
VERSION = 2  # 2: panel events
READ_VERSIONS = (1, 2)
MAX_SIZE = MAX_PIXELS  # per side, the largest render the scene allows


@dataclass(frozen=True)
class Record:
    header: dict[str, Any]
    frames: list[tuple[float, list[list]]]  # (dt, events)

    @property
    def duration(self) -> float:
        return math.fsum(dt for dt, _ in self.frames)


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _size(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= MAX_SIZE


def _check_event(ev: Any) -> str | None:
    """What is wrong with one event, or None."""
    if not isinstance(ev, list) or not ev or not isinstance(ev[0], str):
        return "an event must be a list starting with its kind"
    kind, args = ev[0], ev[1:]
    if kind in ("press", "release"):
        if len(args) != 1 or args[0] not in ACTIONS:
            return f"'{kind}' needs one known action name, got {one_line(json.dumps(args), 80)}"
    elif kind == "mouse":
        if len(args) != 2 or not all(_number(a) for a in args):
            return "'mouse' needs two finite numbers"
    elif kind == "click":
        if args:
            return "'click' takes no arguments"
    elif kind == "resize":
        if len(args) != 2 or not all(_size(a) for a in args):
            return f"'resize' needs two integers in [0, {MAX_SIZE}]"
    elif kind in EVENT_KINDS:
        return check_panel_event(ev)
    else:
        return f"unknown event '{one_line(kind, 40)}'"
    return None


def read_record(path: str | Path) -> Record:
    """Read and check a --record file; any problem is a one-line UserError naming the line."""
    name = one_line(str(path))
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except FileNotFoundError:
        raise UserError(f"{name}: --replay: no such file") from None
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise UserError(f"{name}: --replay: cannot read: {one_line(str(getattr(e, 'strerror', None) or e))}") from None
    if not lines:
        raise UserError(f"{name}: --replay: empty file, not a recording")

    def fail(number: int, problem: str):
        raise UserError(f"{name}:{number}: --replay: {problem}")

    def parse(number: int, text: str) -> dict[str, Any]:
        try:
            value = json.loads(text)
        except (ValueError, RecursionError):
            fail(number, "not a JSON line")
        if not isinstance(value, dict):
            fail(number, "each line must be a JSON object")
        return value

    header = parse(1, lines[0])
    if header.get("format") != FORMAT or header.get("version") not in READ_VERSIONS:
        versions = " or ".join(map(str, READ_VERSIONS))
        fail(1, f"not a recording of this program (the first line must hold format '{FORMAT}', version {versions})")
    if "time" in header and not (_number(header["time"]) and abs(header["time"]) <= 1e9):
        fail(1, "'time' must be a finite number")
    if "view" in header and header["view"] not in VIEWS:
        fail(1, f"'view' must be one of {', '.join(VIEWS)}")
    if "light_motion" in header and header["light_motion"] not in LIGHT_MOTIONS:
        fail(1, f"'light_motion' must be one of {', '.join(LIGHT_MOTIONS)}")
    for key, lo, hi in (
        ("seed", 0, MAX_SEED),
        ("max_samples", 1, MAX_SPP),
        ("width", 1, MAX_SIZE),
        ("height", 1, MAX_SIZE),
    ):
        v = header.get(key, lo)
        if not (isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi):
            fail(1, f"'{key}' must be an integer in [{lo}, {hi}]")
    frames = []
    for number, text in enumerate(lines[1:], start=2):
        if not text.strip():
            continue
        line = parse(number, text)
        dt, events = line.get("dt"), line.get("events", [])
        if not (_number(dt) and 0 <= dt <= 1e6):
            fail(number, "'dt' must be a finite number of seconds >= 0")
        if not isinstance(events, list):
            fail(number, "'events' must be a list")
        for ev in events:
            problem = _check_event(ev)
            if problem:
                fail(number, problem)
        frames.append((float(dt), events))
    return Record(header, frames)


@dataclass(frozen=True)
class StartSettings:
    """How a run starts: light time, view, seed, sample cap (None: the default), the motion frame
    budget (None: always full resolution) and how frames are drawn while only the lights move."""

    time: float
    view: str
    seed: int
    max_samples: int | None
    motion_frame_ms: float | None
    light_motion: str = LIGHT_MOTIONS[0]


def start_settings(
    record: Record | None,
    scene: str,
    start_time: float | None = None,
    view: str | None = None,
    seed: int | None = None,
    max_samples: int | None = None,
    motion_frame_ms: float | None = None,
    light_motion: str | None = None,
) -> StartSettings:
    """The flags (None: not given) win; a replay takes the recorded run's value for every flag not
    given, so it starts as the recording did; then the defaults.  The motion budget follows from the
    frame times alone, so a replay reproduces the reduced frames frame by frame; a recording without
    'light_motion' was made when the bands were the only way, so it replays with them.  A replay on another
    scene file than the recorded one is allowed, with a warning."""
    h = record.header if record is not None else {}
    recorded_scene = h.get("scene")
    if isinstance(recorded_scene, str) and Path(recorded_scene).resolve() != Path(scene).resolve():
        print(
            f"warning: --replay: recorded with --scene {one_line(recorded_scene)}, replaying on {one_line(scene)}",
            file=sys.stderr,
        )

    def pick(flag: Any, key: str, default: Any) -> Any:
        return flag if flag is not None else h.get(key, default)

    ms = pick(motion_frame_ms, "motion_frame_ms", MOTION_FRAME_MS)
    return StartSettings(
        time=float(pick(start_time, "time", 0.0)),
        view=pick(view, "view", "shaded"),
        seed=pick(seed, "seed", 0),
        max_samples=pick(max_samples, "max_samples", None),
        motion_frame_ms=float(ms) if isinstance(ms, (int, float)) and ms > 0 else None,
        light_motion=pick(light_motion, "light_motion", "bands" if record is not None else LIGHT_MOTIONS[0]),
    )


def header_for(scene: str, start: StartSettings, max_samples: int, size: tuple[int, int]) -> dict[str, Any]:
    """The header a --record file starts with: the start state a replay needs (the format and version
    are added by the recorder)."""
    return {
        "scene": str(Path(scene).resolve()),
        "time": start.time,
        "view": start.view,
        "seed": start.seed,
        "max_samples": max_samples,
        "width": size[0],
        "height": size[1],
        "motion_frame_ms": start.motion_frame_ms or 0,
        "light_motion": start.light_motion,
    }
