"""Hot reload notices edits of shader sources and the scene file, and nothing else (GL-free)."""

from __future__ import annotations

import os

from raytracer.app.hot_reload import Watcher


def _touch(path, text: str) -> None:
    path.write_text(text)
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))  # a new mtime even on a coarse clock


def test_a_shader_edit_counts_once_it_has_held_for_one_poll(tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "a.glsl").write_text("float f();")
    w = Watcher(tmp_path)
    _touch(tmp_path / "lib" / "a.glsl", "float f(); // edited")
    assert not w.changed(), "first poll: the edit may still be half-written"
    assert w.changed(), "second poll: the edit held"
    assert not w.changed(), "once per edit"


def test_backups_patches_and_editor_files_beside_the_shaders_are_not_watched(tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "surface.glsl").write_text("x")
    w = Watcher(tmp_path)
    for name in ("surface.glsl.orig", "surface.glsl.rej", "surface.glsl~", ".surface.glsl.swp", "notes.txt"):
        _touch(tmp_path / "lib" / name, "noise")
        assert not w.changed() and not w.changed(), name
    for name in ("raytrace.frag", "fullscreen.vert", "lib/new.glsl"):
        _touch(tmp_path / name, "void main() {}")
        w.changed()
        assert w.changed(), f"{name} is a shader source"
