"""Notice edits of the scene file and of shaders/ while the window runs.

Polling, not inotify: every INTERVAL seconds one os.stat of the scene file and one per file
under shaders/ (about fifteen, ~50 us in all); a change of mtime, size or inode (an editor that
saves by renaming) counts once it has held for one poll, so a file caught half-written is not
loaded.  Only shader sources (.glsl, .frag, .vert) count, so an editor's backup or swap file
reloads nothing.  reload_scene and reload_shaders keep the last good scene and program when an
edit is broken.
"""

from __future__ import annotations

import os
import stat
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..core.fly_camera import FlyCamera
from ..errors import ShaderCompileError, UserError

SHADER_SUFFIXES = (".glsl", ".frag", ".vert")  # what a shader folder's stamp covers
INTERVAL = 0.25  # seconds between polls; an edit is picked up 0.25 to 0.5 s after it is saved

Stamp = tuple | None


def stamp(path: str | os.PathLike[str]) -> Stamp:
    """mtime, size and inode of a file, or of every file in a folder tree; None when missing."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    if not stat.S_ISDIR(st.st_mode):
        return (st.st_mtime_ns, st.st_size, st.st_ino)
    entries = []
    for root, dirs, files in os.walk(path):
        dirs.sort()
        for name in sorted(f for f in files if f.endswith(SHADER_SUFFIXES)):
            full = os.path.join(root, name)
            try:
                s = os.stat(full)
            except OSError:
                continue
            entries.append((full, s.st_mtime_ns, s.st_size, s.st_ino))
    return tuple(entries)


class Watcher:
    """One file or folder; changed() is True once for each change, when two polls in a row saw it."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.loaded = self._seen = stamp(self.path)

    def changed(self) -> bool:
        now = stamp(self.path)
        settled, self._seen = now == self._seen, now
        if settled and now != self.loaded:
            self.loaded = now
            return True
        return False


class Reloader:
    """Polls a scene file and the shader folder; on a change asks the application to reload.

    `load_scene()` returns the scene as the command line would load it (overrides applied);
    `make_renderer(scene, view)` builds a renderer with fresh programs.
    """

    def __init__(
        self, scene_path, shader_dir, load_scene: Callable, make_renderer: Callable, interval: float = INTERVAL
    ) -> None:
        self.scene = Watcher(scene_path)
        self.shaders = Watcher(shader_dir) if shader_dir is not None else None  # None: an installed package
        self.load_scene = load_scene
        self.make_renderer = make_renderer
        self.interval = interval
        self._next = interval

    def poll(self, app, now: float) -> None:
        if now < self._next:
            return
        self._next = now + self.interval
        if self.scene.changed():
            reload_scene(app, self.load_scene)
        if self.shaders is not None and self.shaders.changed():
            reload_shaders(app, self.make_renderer)


def reload_scene(app: Any, load: Callable[[], Any]) -> None:
    """Load the scene again; a broken file keeps the last good scene.  The camera jumps only
    when the file's [camera] changed."""
    old = app.scene
    try:
        scene = load()
        if app.panel is not None and app.panel.keeps_edits_over(scene):
            print(f"note: {app.panel.editor.notice}", file=sys.stderr, flush=True)
            return
        app.renderer.set_scene(scene)
    except (UserError, ShaderCompileError) as e:
        if getattr(app.renderer, "scene", old) is not old:
            app.renderer.set_scene(old)  # its program is cached: nothing compiles
        app.status.failed(app, "scene", e, "scene edit not applied, keeping the last good scene")
        return
    if scene.camera != old.camera:
        app.camera = FlyCamera.from_scene(scene.camera)
    app.scene = scene
    if app.panel is not None:
        app.panel.editor.disk_changed(scene)
    app.status.recovered(app, "scene", f"scene reloaded: {scene.source}")


def reload_shaders(app: Any, make_renderer: Callable[[Any, str], Any]) -> None:
    """Compile the shaders again into a new renderer; a broken edit keeps the current one."""
    renderer = None
    target = app.progressive.target
    try:
        renderer = make_renderer(app.scene, app.view)
        if target is not None and app.options.present:
            # present.frag compiles on first use: do it now, not half-way through a frame
            renderer.present(target, target.width, target.height)
    except (ShaderCompileError, UserError) as e:
        if renderer is not None:
            renderer.delete()
        app.status.failed(app, "shaders", e, "shader edit not applied, keeping the last good shaders")
        return
    app.replace_renderer(renderer)
    app.status.recovered(app, "shaders", "shaders reloaded")
