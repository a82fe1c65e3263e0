"""A damaged .exr map is one line naming the scene file and sky.image, and nothing else on stderr: the OpenEXR
library prints its own diagnostics to the process's stderr and stdout (file descriptors 2 and 1) before it
raises, which the
reader must keep out of the user's terminal (HELPERS: one clear line, never more)."""

from __future__ import annotations

import numpy as np
import pytest

from raytracer.core.hdr_io import exr_bytes
from raytracer.core.loader import load_scene
from raytracer.errors import SceneError
from tests.test_cli import run
from tests.util import assert_one_line_error


def _damaged(tmp_path):
    rng = np.random.default_rng(1)
    whole = exr_bytes(rng.random((64, 96, 3), dtype=np.float32))  # noise: ZIP leaves it several chunks long
    (tmp_path / "cut.exr").write_bytes(whole[: len(whole) // 2])
    scene = tmp_path / "s.toml"
    scene.write_text('[sky]\nimage = "cut.exr"\n')
    return scene


def test_a_truncated_exr_prints_nothing_from_the_library(tmp_path, capfd):
    scene = _damaged(tmp_path)
    with pytest.raises(SceneError, match="sky.image: .*cut.exr: cannot read the OpenEXR file"):
        load_scene(scene)
    printed = capfd.readouterr()
    assert (printed.out, printed.err) == ("", "")


def test_a_truncated_exr_is_one_line_exit_2_and_no_output(tmp_path):
    scene, out = _damaged(tmp_path), tmp_path / "x.png"
    r = run("--scene", str(scene), "--output", str(out))
    assert_one_line_error(r, 2, "s.toml", "sky.image", "cut.exr", "EXR_ERR_BAD_CHUNK_LEADER")
    assert r.stdout == ""  # the library's "Warning: ..." to std::cout too
    assert not out.exists()


def _claims(tmp_path, width: int, height: int):
    """A valid 2 x 2 float EXR whose header says width x height: the size must be refused from the header, before
    the reader allocates the pixels (here 56 GiB)."""
    import struct

    b = bytearray(exr_bytes(np.ones((2, 2, 3), np.float32)))
    for name in (b"dataWindow\0box2i\0", b"displayWindow\0box2i\0"):
        at = b.index(name) + len(name) + 4  # after the attribute's byte size: xmin, ymin, xmax, ymax
        struct.pack_into("<4i", b, at, 0, 0, width - 1, height - 1)
    (tmp_path / "big.exr").write_bytes(bytes(b))
    scene = tmp_path / "s.toml"
    scene.write_text('[sky]\nimage = "big.exr"\n')
    return scene


def test_an_exr_claiming_a_huge_size_is_refused_from_its_header(tmp_path, capfd):
    with pytest.raises(SceneError, match=r"sky.image: .*big.exr: 100000 x 50000 texels is over the map limit"):
        load_scene(_claims(tmp_path, 100000, 50000))
    printed = capfd.readouterr()
    assert (printed.out, printed.err) == ("", "")
