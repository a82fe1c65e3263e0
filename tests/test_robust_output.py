"""Output files are written atomically: a failed write (full disk, read-only folder, Ctrl-C) leaves
the earlier file as it was and no temporary file; main.py says so in one line with exit code 2.

tests/test_cli.py covers the flag-level cases (unknown suffix, missing folder, a directory,
os.access saying no, os.replace failing); these add failures in the middle of the write.
"""

from __future__ import annotations

import errno
import os
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

from raytracer.core import image_io
from raytracer.errors import UserError
from tests.cli_runs import run_cli, run_process
from tests.util import assert_one_line_error

ROOT = Path(__file__).resolve().parent.parent
OLD = b"an earlier, good image"
IMAGE = np.full((4, 5, 3), 0.25, np.float32)


@pytest.fixture
def folder(tmp_path):
    """A folder holding one earlier output, img.npy."""
    (tmp_path / "img.npy").write_bytes(OLD)
    return tmp_path


def assert_untouched(folder: Path, name: str = "img.npy") -> None:
    assert (folder / name).read_bytes() == OLD, "the earlier file must survive"
    assert sorted(p.name for p in folder.iterdir()) == [name], "no temporary file may remain"


class _FillsUp:
    """A file object that takes `room` bytes, then fails the way a full disk does."""

    def __init__(self, real, room: int) -> None:
        self.real, self.room = real, room

    def write(self, data):
        self.real.write(bytes(data)[: self.room])
        self.real.flush()
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    def __getattr__(self, name):
        return getattr(self.real, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.real.close()


@pytest.mark.parametrize("suffix", [".npy", ".png", ".pfm"])
def test_disk_full_half_way_through_the_write(tmp_path, monkeypatch, suffix):
    target = tmp_path / f"img{suffix}"
    target.write_bytes(OLD)
    real_fdopen = os.fdopen
    monkeypatch.setattr(image_io.os, "fdopen", lambda fd, mode: _FillsUp(real_fdopen(fd, mode), 7))
    with pytest.raises(UserError, match="No space left on device") as e:
        image_io.write_image(target, IMAGE)
    assert "\n" not in str(e.value) and str(target) in str(e.value)
    assert_untouched(tmp_path, target.name)


def test_disk_full_reported_only_at_fsync(folder, monkeypatch):
    def fsync(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))  # delayed allocation, NFS

    monkeypatch.setattr(image_io.os, "fsync", fsync)
    with pytest.raises(UserError, match="No space left on device"):
        image_io.write_image(folder / "img.npy", IMAGE)
    assert_untouched(folder)


@pytest.mark.parametrize("code", [errno.EROFS, errno.EACCES, errno.EDQUOT, errno.ENOENT])
def test_folder_refusing_the_temporary_file(folder, monkeypatch, code):
    # os.access can say yes and the file system still refuse: a read-only bind mount, /proc, a quota.
    def mkstemp(**kwargs):
        raise OSError(code, os.strerror(code))

    monkeypatch.setattr(image_io.tempfile, "mkstemp", mkstemp)
    with pytest.raises(UserError, match=os.strerror(code)):
        image_io.write_image(folder / "img.npy", IMAGE)
    assert_untouched(folder)


def test_interrupt_during_the_write_leaves_no_temporary_file(folder, monkeypatch):
    real_fdopen = os.fdopen

    class Interrupted(_FillsUp):
        def write(self, data):
            self.real.write(bytes(data)[:3])
            raise KeyboardInterrupt

    monkeypatch.setattr(image_io.os, "fdopen", lambda fd, mode: Interrupted(real_fdopen(fd, mode), 3))
    with pytest.raises(KeyboardInterrupt):
        image_io.write_image(folder / "img.npy", IMAGE)
    assert_untouched(folder)


@pytest.mark.parametrize("what", ["--json", "--out", "screenshot"])
def test_every_text_output_shares_the_atomic_write(folder, monkeypatch, what):
    """bench --json, the report's files and screenshot sidecars go through image_io.write_atomic: a
    full disk names the file and the flag in one line and leaves the earlier file whole."""
    real_fdopen = os.fdopen
    monkeypatch.setattr(image_io.os, "fdopen", lambda fd, mode: _FillsUp(real_fdopen(fd, mode), 4))
    with pytest.raises(UserError) as e:
        image_io.write_atomic(folder / "img.npy", b'{"rows": []}\n', what)
    message = str(e.value)
    assert "\n" not in message and f"img.npy: {what}: cannot write: No space left on device" in message
    assert_untouched(folder)


def test_a_good_write_replaces_the_file_whole(folder):
    before = (folder / "img.npy").stat().st_ino
    image_io.write_image(folder / "img.npy", IMAGE)
    assert np.array_equal(np.load(folder / "img.npy"), IMAGE)
    assert (folder / "img.npy").stat().st_ino != before, "renamed into place, not rewritten in place"
    mask = os.umask(0)
    os.umask(mask)
    assert (folder / "img.npy").stat().st_mode & 0o777 == 0o666 & ~mask
    assert sorted(p.name for p in folder.iterdir()) == ["img.npy"]


def test_longest_names_work_and_longer_ones_are_refused_before_rendering(tmp_path):
    longest = tmp_path / ("n" * 251 + ".png")  # 255 bytes: the temporary name must still fit
    image_io.write_image(longest, IMAGE)
    assert longest.exists() and sorted(p.name for p in tmp_path.iterdir()) == [longest.name]
    with pytest.raises(UserError, match="file name longer than 255 bytes"):
        image_io.check_output_path(tmp_path / ("n" * 252 + ".png"))


def test_nan_and_inf_encode_to_png_without_warnings(tmp_path):
    image = np.array([[[np.nan, np.inf, -np.inf]]], np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a numpy RuntimeWarning would be a second line on stderr
        image_io.write_image(tmp_path / "x.png", image)
    assert list(image_io.to_srgb8(image).ravel()) == [0, 255, 0]


# --- end to end ----------------------------------------------------------------------------------

SMALL = ["--width", "24", "--height", "16"]


def run_main(*args: str, env: dict | None = None, code: str | None = None) -> subprocess.CompletedProcess:
    """`python main.py ARGS` without a display: in this process (tests/cli_runs.py) unless a variable of
    `env` or a patch (`code`) has to be in place before the package is imported."""
    return run_cli(*args) if env is None and code is None else run_process(*args, env=env, code=code)


_FULL_DISK = """
import errno, os, sys
sys.path.insert(0, os.getcwd())
from raytracer import cli
from raytracer.core import image_io
def fsync(fd):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
image_io.os.fsync = fsync
sys.exit(cli.main(sys.argv[1:]))
"""


@pytest.mark.gl
def test_main_full_disk_exits_2_and_keeps_the_earlier_file(folder):
    r = run_main("--output", str(folder / "img.npy"), *SMALL, code=_FULL_DISK)
    assert_one_line_error(r, 2, "img.npy", "--output", "No space left on device")
    assert_untouched(folder)


@pytest.mark.gl
@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs Linux /proc")
def test_main_unwritable_place_exits_2():
    # /proc passes os.access for root, yet refuses to create files: caught at mkstemp.
    assert_one_line_error(
        run_main("--output", "/proc/raytracer-test.png", *SMALL), 2, "/proc/raytracer-test.png", "cannot write"
    )


def test_main_failed_runs_never_touch_an_existing_file(folder):
    bad = folder.parent / f"{folder.name}-bad.toml"
    bad.write_text("[camera]\nfov = 200\n")
    try:
        assert_one_line_error(run_main("--scene", str(bad), "--output", str(folder / "img.npy")), 2, "camera.fov")
    finally:
        bad.unlink()
    assert_one_line_error(run_main("--output", str(folder / "img.npy"), "--width", "0"), 2, "--width")
    no_driver = {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent.json"}
    r = run_main("--output", str(folder / "img.npy"), *SMALL, env=no_driver)
    assert r.returncode in (0, 1), r.stderr  # 0 only where libEGL is not libglvnd (then the render succeeded)
    if r.returncode == 1:
        assert_one_line_error(r, 1, "EGL")
        assert_untouched(folder)


@pytest.fixture
def tiny_disk(tmp_path):
    """A 64 KiB tmpfs: a real full disk.  Needs root and mount rights; skipped elsewhere."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    if os.geteuid() != 0 or not shutil.which("mount"):
        pytest.skip("mounting a tmpfs needs root")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)], capture_output=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode(errors='replace').strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=False)


@pytest.mark.gl
def test_main_on_a_really_full_disk(tiny_disk):
    old = os.urandom(40_000)
    (tiny_disk / "img.npy").write_bytes(old)  # 40 KB of 64: the 200x150 float image (360 KB) cannot fit
    r = run_main("--output", str(tiny_disk / "img.npy"), "--width", "200", "--height", "150")
    assert_one_line_error(r, 2, "No space left on device")
    assert (tiny_disk / "img.npy").read_bytes() == old
    assert sorted(p.name for p in tiny_disk.iterdir()) == ["img.npy"]
