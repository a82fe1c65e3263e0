"""A private X server for the window tests and the soak: Xvfb picks a free display itself."""

from __future__ import annotations

import os
import shutil
import subprocess


def start_xvfb() -> tuple[subprocess.Popen, str]:
    """(server, ':N'); the caller terminates the server."""
    if not (shutil.which("Xvfb") and shutil.which("xdotool")):
        raise RuntimeError("Xvfb and xdotool are needed (apt-get install xvfb xdotool; .ci/run installs them)")
    read, write = os.pipe()
    # -noreset: by default Xvfb resets when its last client leaves, and a client connecting during the
    # reset fails XOpenDisplay (the known race fixed this way in openscad PR 3037 and pyvista PR 9188)
    server = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x1024x24", "-nolisten", "tcp", "-noreset"],
        pass_fds=(write,),
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()
    if not number:
        server.kill()
        raise RuntimeError("Xvfb did not start")
    return server, f":{number}"


def xdotool(display: str, *args: str) -> str:
    env = {**os.environ, "DISPLAY": display}
    return subprocess.run(["xdotool", *args], env=env, capture_output=True, text=True, timeout=30).stdout.strip()
