"""[sky] image against the buffer texture limit of the driver that renders it (GL_MAX_TEXTURE_BUFFER_SIZE, queried
at run time), not a constant: a small limit is simulated by answering that one query with 128 texels (every other
query is the driver's), so a 32 x 16 map is over it and, with light = true, so is a 16 x 8 map (its conditional CDFs
hold 17 x 8 = 136 entries), while a 16 x 8 map alone (128 texels) is not."""

from __future__ import annotations

import numpy as np
import pytest

from raytracer.core.hdr_io import write_hdr_bytes
from tests.test_robust_gl import SMALL, run
from tests.util import assert_one_line_error

_SMALL_LIMIT = """
import os, sys
sys.path.insert(0, os.getcwd())
from OpenGL import GL
from raytracer import cli
_real = GL.glGetIntegerv
def limited(name, *rest):
    return 128 if name == GL.GL_MAX_TEXTURE_BUFFER_SIZE else _real(name, *rest)
GL.glGetIntegerv = limited
sys.exit(cli.main(sys.argv[1:]))
"""


def _scene(tmp_path, w: int, h: int, light: bool):
    (tmp_path / "m.hdr").write_bytes(write_hdr_bytes(np.full((h, w, 3), 0.5, np.float32)))
    scene = tmp_path / "s.toml"
    scene.write_text(f'[sky]\nimage = "m.hdr"\nlight = {str(light).lower()}\n')
    return scene


@pytest.mark.gl
@pytest.mark.parametrize("w, h, light", [(32, 16, False), (16, 8, True)])
def test_a_map_over_the_drivers_limit_is_one_line_exit_2_and_no_output(tmp_path, w, h, light):
    scene, out = _scene(tmp_path, w, h, light), tmp_path / "x.png"
    r = run("--scene", str(scene), "--output", str(out), *SMALL, code=_SMALL_LIMIT)
    assert_one_line_error(r, 2, "s.toml", "sky.image", f"{w} x {h}", "GL_MAX_TEXTURE_BUFFER_SIZE 128")
    assert not out.exists()


@pytest.mark.gl
def test_a_map_within_the_drivers_limit_renders(tmp_path):
    scene, out = _scene(tmp_path, 16, 8, False), tmp_path / "x.npy"
    r = run("--scene", str(scene), "--output", str(out), *SMALL, code=_SMALL_LIMIT)
    assert r.returncode == 0, r.stderr
    # the background is the map: RGBE holds 0.5 exactly and the bilinear weights of a constant sum to 1 (float32)
    assert np.allclose(np.load(out), 0.5, rtol=1e-6, atol=0.0)
