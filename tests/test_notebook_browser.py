"""The viewer in a real browser: JupyterLab 4 on 127.0.0.1 with a token, Debian's chromium driven by
Python Playwright (executable_path=/usr/bin/chromium; `playwright install` is never run).  The test opens
a notebook, runs the viewer's cell, scrolls the widget into view (jupyter_rfb draws nothing off screen),
drags and holds W and checks that the kernel's camera moved, right clicks a sphere and checks what
`v.inspected` names, and compares a screenshot of the canvas with raytracer.render at the viewer's camera.

Deselected from the default run (marker `browser`); CI runs it as its own step (.ci/run), where
RAYTRACER_REQUIRE_BROWSER=1 turns a missing chromium or Playwright into a failure instead of a skip.
"""

from __future__ import annotations

import io
import json
import os
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

import raytracer

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = "/usr/bin/chromium"
WIDTH, HEIGHT = 320, 200  # the widget's CSS box; the canvas is 2 px smaller (its border)
pytestmark = [pytest.mark.browser, pytest.mark.gl]

# the browser's args from docs/notebook.md: no GPU in the browser, no network of its own
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]

STATE = """import json as _j
_c = v.camera
_t = v.inspected
print(_j.dumps({"frames": v.frames, "samples": v.progressive.samples, "quality": v.quality,
    "size": list(v.size), "ratio": v.controls.ratio, "held": sorted(v.controls.input.held),
    "camera": {"position": list(_c.position), "yaw": _c.yaw, "pitch": _c.pitch, "fov": _c.fov},
    "inspected": None if _t is None else {"pixel": list(_t.pixel), "object": _t.root.hit and _t.root.hit.object},
    "light_time": v.light_time}))
"""

RUN_IN_KERNEL = """async (code) => {
  const kernel = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
  const future = kernel.requestExecute({code, silent: false, store_history: false});
  let out = "";
  future.onIOPub = (msg) => {
    if (msg.header.msg_type === "stream") out += msg.content.text;
    if (msg.header.msg_type === "error") out += "ERROR " + msg.content.ename + ": " + msg.content.evalue;
  };
  await future.done;
  return out;
}"""


def _requirements() -> None:
    missing = []
    if not Path(CHROMIUM).exists():
        missing.append(f"Debian's chromium ({CHROMIUM}: apt-get install chromium)")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        missing.append("Playwright (pip install 'raytracer[browser]')")
    if shutil.which("jupyter-lab") is None and shutil.which("jupyter") is None:
        missing.append("JupyterLab (pip install 'raytracer[browser]')")
    if missing:
        message = "the browser test needs " + " and ".join(missing)
        if os.environ.get("RAYTRACER_REQUIRE_BROWSER") == "1":
            pytest.fail(message)
        pytest.skip(message)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _notebook(path: Path, code: str) -> None:
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(code)]
    nb.metadata = {"kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"}}
    nbformat.write(nb, path)


@contextmanager
def jupyter_lab(folder: Path, notebook_code: str):
    """A JupyterLab server on 127.0.0.1 with a fresh token and workspace, serving `folder`/viewer.ipynb
    (one cell of `notebook_code`); yields (url, token)."""
    port, token = _free_port(), secrets.token_hex(16)
    (folder / "root").mkdir()
    _notebook(folder / "root" / "viewer.ipynb", notebook_code)
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", "--allow-root", "--ServerApp.ip=127.0.0.1"]
    cmd += [f"--ServerApp.port={port}", "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}"]
    cmd += [f"--ServerApp.root_dir={folder / 'root'}", f"--LabApp.workspaces_dir={folder / 'ws'}"]
    cmd += ["--LabApp.expose_app_in_browser=True", "--LabApp.news_url=", "--ServerApp.open_browser=False"]
    cmd += ["--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate"]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    log = open(folder / "lab.log", "w")
    server = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 90
        while True:
            try:
                with urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=2) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if server.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"JupyterLab did not start: {(folder / 'lab.log').read_text()[-2000:]}")
            time.sleep(0.5)
        yield url, token
    finally:
        server.terminate()
        try:
            server.wait(20)
        except subprocess.TimeoutExpired:
            server.kill()
        log.close()


@contextmanager
def viewer_page(folder: Path, width: int, height: int, max_samples: int):
    """Chromium showing a notebook whose one cell shows a Viewer of the default scene, run and scrolled
    into view; yields (page, the canvas's img locator)."""
    from playwright.sync_api import sync_playwright

    code = (
        f"import sys\nsys.path.insert(0, {str(ROOT)!r})\nfrom raytracer.notebook import Viewer\n"
        f"v = Viewer({str(ROOT / 'scenes' / 'default.toml')!r}, width={width}, height={height}, "
        f"max_samples={max_samples})\nv"
    )
    with jupyter_lab(folder, code) as (url, token), sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": max(1100, width + 500), "height": max(800, height + 400)})
            page.goto(f"{url}/lab/tree/viewer.ipynb?token={token}")
            page.wait_for_function(
                "window.jupyterapp?.shell?.currentWidget?.sessionContext?.session?.kernel?.status === 'idle'",
                timeout=120_000,
            )
            page.evaluate("window.jupyterapp.commands.execute('notebook:run-all-cells')")
            img = page.locator("img.renderview-view").last
            img.wait_for(state="attached", timeout=120_000)
            img.scroll_into_view_if_needed()  # jupyter_rfb draws nothing while the widget is off screen
            img.wait_for(state="visible")
            yield page, img
        finally:
            browser.close()


def _state(page) -> dict:
    out = page.evaluate(RUN_IN_KERNEL, STATE)
    assert not out.startswith("ERROR"), out
    return json.loads(out.strip().splitlines()[-1])


def _wait(page, ok, what: str, seconds: float = 120.0) -> dict:
    deadline = time.monotonic() + seconds
    while True:
        state = _state(page)
        if ok(state):
            return state
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}: {state}")
        time.sleep(0.5)


def _camera(state: dict) -> raytracer.Camera:
    c = state["camera"]
    return raytracer.Camera(position=tuple(c["position"]), yaw=c["yaw"], pitch=c["pitch"], fov=c["fov"])


def test_the_viewer_in_jupyterlab_moves_inspects_and_shows_what_render_draws(tmp_path):
    from PIL import Image

    from raytracer.app.inspection import project

    _requirements()
    with viewer_page(tmp_path, WIDTH, HEIGHT, max_samples=1) as (page, img):
        first = _wait(page, lambda s: s["frames"] > 0 and s["samples"] >= 1 and s["quality"] == 100, "a frame")
        w, h = first["size"]
        assert (w, h) == (WIDTH - 2, HEIGHT - 2) and first["ratio"] == 1.0  # the canvas inside its border
        box = img.bounding_box()
        cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2

        page.mouse.move(cx, cy)  # drag right: look right (yaw grows)
        page.mouse.down()
        for i in range(1, 7):
            page.mouse.move(cx + 10 * i, cy)
            time.sleep(0.05)
        page.mouse.up()
        page.keyboard.down("w")
        time.sleep(0.8)
        page.keyboard.up("w")
        moved = _wait(page, lambda s: not s["held"] and s["quality"] == 100, "the still frame after moving")
        c0, c1 = first["camera"], moved["camera"]
        assert c1["yaw"] > c0["yaw"] + 1.0, (c0, c1)
        step = np.subtract(c1["position"], c0["position"])
        assert np.hypot(step[0], step[2]) > 0.3 and abs(step[1]) < 1e-9, (c0, c1)  # W: forward, level

        camera = _camera(moved)
        red = raytracer.load_scene(ROOT / "scenes" / "default.toml").spheres[0].position
        target = project(camera, w, h, red)  # where the red sphere's centre is on the canvas now
        assert target is not None and 0 <= target[0] < w and 0 <= target[1] < h, target
        page.mouse.click(box["x"] + 1 + target[0], box["y"] + 1 + target[1], button="right")
        inspected = _wait(page, lambda s: s["inspected"] is not None, "the inspected tree", 60)
        assert inspected["inspected"]["object"] == "sphere[0]", (inspected, target)
        px, py = inspected["inspected"]["pixel"]
        assert abs(px - target[0]) <= 1.5 and abs(py - target[1]) <= 1.5

        still = _wait(page, lambda s: s["quality"] == 100 and s["samples"] == 1, "the still frame")
        time.sleep(1.0)  # the PNG is on the page
        shot = np.asarray(Image.open(io.BytesIO(img.screenshot())).convert("RGB"))
    Image.fromarray(shot).save(tmp_path / "canvas.png")  # kept beside the test's tmp files for a look
    scene = raytracer.load_scene(ROOT / "scenes" / "default.toml")
    want = raytracer.to_srgb8(
        raytracer.render(scene, camera=_camera(still), width=w, height=h, time=still["light_time"])
    )
    # the canvas inside its 1 px border; the page may place it a pixel lower (a fractional layout offset)
    assert h + 2 <= shot.shape[0] <= h + 4 and w + 2 <= shot.shape[1] <= w + 4, shot.shape
    inner = 6  # past the border's rounded corners
    ref = want[inner : h - inner, inner : w - inner].astype(int)
    diffs = {}
    for dy in range(shot.shape[0] - h + 1):
        for dx in range(shot.shape[1] - w + 1):
            got = shot[dy + inner : dy + h - inner, dx + inner : dx + w - inner].astype(int)
            diffs[(dy, dx)] = np.abs(got - ref)
    (dy, dx), diff = min(diffs.items(), key=lambda kv: kv[1].mean())
    assert dy >= 1 and dx >= 1, f"the best match at ({dy}, {dx}) is not inside the border"
    assert diff.mean() < 1.5 and np.percentile(diff, 99) <= 8, (diff.mean(), np.percentile(diff, 99), diff.max())
