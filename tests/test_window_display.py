"""The window's no-display message names what would give a display: X11, XWayland or pyGLFW's Wayland library.

The messages are checked as text (no Wayland compositor is opened here), and end to end for the two
Wayland cases that need none: GLFW's X11 build without DISPLAY, its Wayland build without a compositor.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from raytracer.gl.display import glfw_library_variant, no_display_message
from tests.util import assert_one_line_error

ROOT = Path(__file__).resolve().parent.parent


def test_wayland_without_xwayland_names_xwayland_and_the_wayland_library_not_display():
    line = no_display_message({"WAYLAND_DISPLAY": "wayland-0"}, "x11")
    assert "XWayland" in line and "PYGLFW_LIBRARY_VARIANT=wayland" in line and "--output FILE" in line
    assert "set DISPLAY" not in line and "\n" not in line


def test_wayland_library_messages_name_the_compositor_or_the_missing_variable():
    line = no_display_message({"WAYLAND_DISPLAY": "wayland-7", "DISPLAY": ":0"}, "wayland")
    assert "Wayland library" in line and "WAYLAND_DISPLAY=wayland-7" in line and "XWayland" not in line
    line = no_display_message({"DISPLAY": ":0"}, "wayland")
    assert "WAYLAND_DISPLAY is not set" in line and "PYGLFW_LIBRARY_VARIANT" in line


def test_x11_messages_keep_display():
    assert no_display_message({}, "x11") == (
        "cannot open a window: GLFW found no display (set DISPLAY, or render headless with --output FILE)"
    )
    assert "DISPLAY=:9" in no_display_message({"DISPLAY": ":9"}, "x11")
    # XWayland present: DISPLAY is set, so the X11 library is right and the X display is what failed
    assert "XWayland" not in no_display_message({"DISPLAY": ":1", "WAYLAND_DISPLAY": "wayland-0"}, "x11")


def test_the_loaded_glfw_build_is_recognised():
    assert glfw_library_variant() in ("x11", "wayland", None)
    import glfw.library

    if glfw.library.glfw is not None and not os.environ.get("PYGLFW_LIBRARY"):
        assert glfw_library_variant() is not None, glfw.library.glfw._name


def _window(env: dict[str, str], runtime_dir: Path) -> subprocess.CompletedProcess:
    drop = ("DISPLAY", "WAYLAND_DISPLAY", "XDG_SESSION_TYPE", "PYGLFW_LIBRARY_VARIANT", "PYGLFW_LIBRARY")
    base = {k: v for k, v in os.environ.items() if k not in drop}
    base["XDG_RUNTIME_DIR"] = str(runtime_dir)  # a session has one; without it libwayland prints its own line
    return subprocess.run(
        [sys.executable, str(ROOT / "main.py"), "--frames", "1"],
        cwd=ROOT,
        env={**base, **env},
        capture_output=True,
        text=True,
        timeout=60,
    )


@pytest.mark.parametrize(
    "env,words",
    [
        ({"WAYLAND_DISPLAY": "raytracer-test-none"}, ("XWayland", "PYGLFW_LIBRARY_VARIANT=wayland")),
        (
            {"WAYLAND_DISPLAY": "raytracer-test-none", "PYGLFW_LIBRARY_VARIANT": "wayland"},
            ("Wayland library", "WAYLAND_DISPLAY=raytracer-test-none"),
        ),
    ],
)
def test_the_window_says_it_end_to_end(env, words, tmp_path):
    assert_one_line_error(_window(env, tmp_path), 1, *words)
