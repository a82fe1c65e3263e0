"""How the application runs: sample cap and seed, where screenshots and frames go, headless or not."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from .nan_monitor import NAN_CHECK_INTERVAL
from .progressive import LIGHT_MOTIONS, MAX_SAMPLES


@dataclass
class AppOptions:
    max_samples: int = MAX_SAMPLES
    seed: int = 0  # of the Monte Carlo samples (sample 0 is unjittered, later ones jittered)
    view: str = "shaded"  # the renderer's view at the start
    screenshot_dir: Path = Path(".")
    headless_flags: tuple[str, ...] = ()  # main.py flags that make a headless render draw what this draws
    log_state: TextIO | None = None  # one JSON line per frame goes here
    present: bool = True  # False: headless, nothing is shown
    output_dir: Path | None = None  # write frame-NNNNNN.png of every `every`-th frame here
    video: Any = None  # video.VideoWriter: every `every`-th frame goes into it too (--video)
    every: int = 1
    nan_check_interval: float = NAN_CHECK_INTERVAL
    motion_frame_ms: float | None = None  # live window: reduced resolution while moving (None: never)
    light_motion: str = LIGHT_MOTIONS[0]  # progressive.LIGHT_MOTIONS: how frames are drawn while only the lights move
