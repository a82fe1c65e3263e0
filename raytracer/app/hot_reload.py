"""Notice edits of the scene file and of shaders/ while the window runs.

Polling, not inotify: every INTERVAL seconds one os.stat of the scene file and one per file
under shaders/ (about fifteen, ~50 us in all); a change of mtime, size or inode (an editor that
saves by renaming) counts once it has held for one poll, so a file caught half-written is not
loaded.  The application does the reloading (Application.reload_scene and reload_shaders) and
keeps the last good scene and program when an edit is broken.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Callable
from pathlib import Path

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
        for name in sorted(files):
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
            app.reload_scene(self.load_scene)
        if self.shaders is not None and self.shaders.changed():
            app.reload_shaders(self.make_renderer)
