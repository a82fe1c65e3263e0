"""The camera states of a recorded flight, without GL: the recording replayed through the real
Application with a renderer that draws nothing, so each frame's camera, light time, size and view
are exactly those `--replay F --output-dir` draws (raytracer/app/record_file.py)."""

from __future__ import annotations

from dataclasses import dataclass

from ..app import Application, AppOptions
from ..app.frame_sources import ReplayFrames
from ..app.inspection import camera_of
from ..app.panel_model import EVENT_KINDS
from ..app.record_file import Record, start_settings
from ..core.scene import Camera, Scene
from ..errors import UserError, one_line


@dataclass(frozen=True)
class FlightFrame:
    """One drawn frame of a replay: its recorded index (frame-NNNNNN), camera, light time, size, view."""

    index: int
    camera: Camera
    time: float
    size: tuple[int, int]
    view: str


class _Target:
    def __init__(self, width: int, height: int) -> None:
        self.width, self.height = width, height

    def read(self):  # never read: the planner draws nothing
        raise RuntimeError("the flight planner draws no pixels")

    def delete(self) -> None:
        pass


class _NoRenderer:
    """A FrameRenderer that draws nothing: the application's camera logic runs, no GL does."""

    def draw(self, camera, lights, target, sampling, bands=None) -> None:
        pass

    def present(self, target, width: int, height: int) -> None:
        pass

    def new_target(self, width: int, height: int) -> _Target:
        return _Target(width, height)

    def set_scene(self, scene) -> None:
        pass

    def set_view(self, view: str) -> None:
        pass

    def delete(self) -> None:
        pass


def flight_frames(record: Record, scene: Scene, source: str, size: tuple[int, int] | None = None) -> list[FlightFrame]:
    """Every drawn frame of `record` on `scene` (size: every frame at this size instead of the recorded
    ones).  Panel edits change the scene mid-flight and are not planned: a recording with them is a
    UserError naming `source`."""
    for number, (_, events) in enumerate(record.frames, start=2):
        for ev in events:
            if ev and ev[0] in EVENT_KINDS:
                raise UserError(
                    f"{one_line(source)}:{number}: a recording with control-panel events ('{ev[0]}') "
                    "changes the scene mid-flight; plan its frames with --replay --output-dir instead"
                )
    start = start_settings(record, scene.source)
    options = AppOptions(seed=start.seed, view=start.view, present=False, motion_frame_ms=None)
    frames = ReplayFrames(record, size=size)
    from ..window.null import NullWindow

    window = NullWindow(frames.input)
    app = Application(scene, window, _NoRenderer(), start.time, options=options, frames=frames)
    app.output.after_draw = lambda app, target: None  # no screenshot (F12), frame file or NaN read-back
    out: list[FlightFrame] = []
    window.capture_mouse(True)  # as Application.run starts
    frames.start()
    while not window.should_close() and (frame := frames.next()) is not None:
        index = app.frame_index
        if app.step(frame):
            out.append(FlightFrame(index, camera_of(app.camera), float(app.light_time), tuple(frame.size), app.view))
    app.close()
    return out
