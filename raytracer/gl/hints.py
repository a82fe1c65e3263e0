"""What to install, said for the system the user is on (no Debian `apt-get` line on Windows or macOS).

`system()` reads sys.platform at call time, so tests reach the Windows and macOS texts by setting it.
"""

from __future__ import annotations

import sys

# Kept word for word: tests and users grep for it (Linux, EGL missing or broken).
LINUX_EGL = "install Mesa's EGL and OpenGL drivers (Debian: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri)"


def system() -> str:
    """'linux', 'windows', 'macos' or sys.platform itself for anything else (treated like Linux)."""
    p = sys.platform
    return (
        "windows"
        if p.startswith(("win", "cygwin"))
        else "macos"
        if p == "darwin"
        else "linux"
        if p.startswith("linux")
        else p
    )


_NOT_HERE = "{name} is not available on {os}: use --gl-backend glfw (auto chooses it there)"

_HINTS = {
    "linux": {
        "egl": LINUX_EGL,
        "osmesa": "install Mesa's OSMesa library (Debian: apt-get install libosmesa6); Mesa 25.1 and later have no "
        "OSMesa, use --gl-backend egl-device there",
        "glfw": "GLFW needs a display (DISPLAY or WAYLAND_DISPLAY; on a server: xvfb-run) and "
        "Mesa's or the GPU vendor's OpenGL (Debian: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri); "
        "pip install glfw",
        "gpu": "NVIDIA: install the driver's EGL library (Debian: apt-get install libegl-nvidia0, or the .run "
        "driver's libEGL_nvidia); AMD and Intel: apt-get install libegl-mesa0 libgl1-mesa-dri and add "
        "the user to the 'render' group so /dev/dri/renderD* opens",
    },
    "windows": {
        "egl": _NOT_HERE.format(name="EGL", os="Windows"),
        "osmesa": _NOT_HERE.format(name="OSMesa", os="Windows"),
        "glfw": "install the current graphics driver from NVIDIA, AMD or Intel (OpenGL 3.3 or newer); without a "
        "GPU (a VM, a server) put Mesa's llvmpipe opengl32.dll for Windows beside python.exe; pip install glfw",
        "gpu": "install the GPU vendor's own driver (nvidia.com, amd.com, intel.com): the driver that Windows "
        "Update, a VM or a Remote Desktop session provides has no hardware OpenGL",
    },
    "macos": {
        "egl": _NOT_HERE.format(name="EGL", os="macOS"),
        "osmesa": _NOT_HERE.format(name="OSMesa", os="macOS"),
        "glfw": "macOS provides OpenGL 4.1 itself; pip install glfw (its wheel bundles libglfw) and run in a "
        "logged-in desktop session",
        "gpu": "macOS chose Apple's software renderer: run in a logged-in desktop session, not over ssh alone",
    },
}


def install_hint(what: str) -> str:
    """The install advice for `what` ('egl', 'osmesa', 'glfw', 'gpu') on this system."""
    return _HINTS.get(system(), _HINTS["linux"])[what]
