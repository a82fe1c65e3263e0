"""A real window under Xvfb: `python main.py` opens, draws frames, survives resize and minimise, quits on Esc Esc."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.xvfb import xdotool

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.window


def wait_for(predicate, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    pytest.fail(f"timed out waiting for {what}")


def test_window_draws_frames_and_quits_on_escape(display):
    env = {**os.environ, "DISPLAY": display}
    app = subprocess.Popen(
        [sys.executable, str(ROOT / "main.py"), "--width", "320", "--height", "200"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        window = wait_for(lambda: xdotool(display, "search", "--name", "^Raytracer").split(), 60, "the window")[0]
        # The title switches to 'ms/frame (fps)' once frames are being drawn.
        wait_for(lambda: "fps" in xdotool(display, "getwindowname", window), 60, "frames to be drawn")
        xdotool(display, "windowsize", "--sync", window, "400", "300")
        time.sleep(0.5)
        xdotool(display, "windowminimize", "--sync", window)
        time.sleep(0.5)
        assert app.poll() is None, "the app must survive a minimise"
        xdotool(display, "windowmap", "--sync", window)
        xdotool(display, "windowfocus", "--sync", window)
        xdotool(display, "mousemove", "--window", window, "100", "100")
        xdotool(display, "key", "Escape")  # releases the mouse
        time.sleep(1.0)
        assert app.poll() is None, "the first Esc only releases the mouse"
        xdotool(display, "key", "Escape")  # quits
        assert app.wait(60) == 0, app.stderr.read()
    finally:
        if app.poll() is None:
            app.kill()
            app.wait()
    assert "Traceback" not in app.stderr.read()
