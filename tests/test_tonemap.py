"""Exposure and tone curves (core/tonemap.py and its GLSL twin shaders/lib/tonemap.glsl in present.frag).

Truth: float64 values transcribed from the cited formulas by hand (three.js tonemapping_pars_fragment, Khronos
PBR Neutral) in /work/shared/notes/realworld.md section 1.7 (not produced by this code), the closed-form
properties of each curve, and today's 8-bit encoder for "clamp".
"""

from __future__ import annotations

import numpy as np
import pytest

from raytracer.core import tonemap
from raytracer.core.image_io import srgb_encode, to_srgb8
from raytracer.core.rules import TONE_MAPS

# input -> (aces, agx, neutral, reinhard), exposure 1 (0 EV), linear output before the sRGB OETF
TABLE = {
    (0.18, 0.18, 0.18): ((0.21311,) * 3, (0.21450,) * 3, (0.14000,) * 3, (0.15254,) * 3),
    (1.0, 1.0, 1.0): ((0.76340,) * 3, (0.59014,) * 3, (0.86909,) * 3, (0.5,) * 3),
    (10.0, 10.0, 10.0): ((0.99101,) * 3, (0.95526,) * 3, (0.99390,) * 3, (0.90909,) * 3),
    (1.0, 0.5, 0.1): (
        (0.79828, 0.56879, 0.18346),
        (0.61416, 0.41901, 0.20858),
        (0.86909, 0.42253, 0.06528),
        (0.5, 0.33333, 0.09091),
    ),
}


@pytest.mark.parametrize("rgb", list(TABLE))
def test_curves_match_the_values_of_the_cited_formulas(rgb):
    c = np.array(rgb)
    for name, expected in zip(("aces", "agx", "neutral", "reinhard"), TABLE[rgb], strict=True):
        got = tonemap.tone_map(c, name)
        if rgb[0] == rgb[1] and name in ("aces", "agx"):
            # their matrices do not keep white exactly: greys differ across channels by up to 1e-4, and
            # the table quotes the green channel
            np.testing.assert_allclose(got[1], expected[1], atol=1e-5, err_msg=name)
            np.testing.assert_allclose(got, expected, atol=1.2e-4, err_msg=name)
        else:
            np.testing.assert_allclose(got, expected, atol=1e-5, err_msg=name)


def test_reinhard_and_neutral_closed_forms():
    x = np.linspace(0.0, 50.0, 1001)
    c = np.stack([x, x, x], axis=1)
    np.testing.assert_allclose(tonemap.tone_map(c, "reinhard")[:, 0], x / (1.0 + x), rtol=0, atol=1e-15)
    # PBR Neutral: out = in - 0.04 for every channel in [0.08, 0.8) (its README's guarantee, below the knee)
    rgb = np.array([[0.08, 0.3, 0.7], [0.2, 0.2, 0.79], [0.5, 0.1, 0.09]])
    np.testing.assert_allclose(tonemap.tone_map(rgb, "neutral"), rgb - 0.04, atol=1e-15)


@pytest.mark.parametrize("name", TONE_MAPS)
def test_monotonic_black_stays_black_and_in_unit_range(name):
    x = np.concatenate([[0.0], np.geomspace(1e-6, 1e4, 4000)])
    out = tonemap.tone_map(np.stack([x, x, x], axis=1), name)
    lum = out @ np.array([0.2126, 0.7152, 0.0722])
    assert np.all(np.diff(lum) >= -1e-12), name
    assert np.all((out >= 0.0) & (out <= 1.0)), name
    assert np.all(tonemap.tone_map(np.zeros((1, 3)), name) <= 1e-4)  # AgX's sigmoid ends at 0.00232^2.2


def test_exposure_scales_before_the_curve():
    c = np.array([[0.3, 0.2, 0.1]])
    for name in TONE_MAPS:
        np.testing.assert_allclose(tonemap.display(c, 2.0, name), tonemap.tone_map(4.0 * c, name), atol=0)
    assert tonemap.display(c, -1.0, "clamp")[0, 0] == 0.15


def _old_to_srgb8(linear):
    """The 8-bit encoder before exposure and tone curves existed (image_io at main)."""
    finite = np.nan_to_num(linear.astype(np.float64), nan=0.0)
    return np.floor(srgb_encode(finite) * 255.0 + 0.5).astype(np.uint8)


def test_clamp_at_zero_ev_is_bit_identical_to_the_old_encoder():
    rng = np.random.default_rng(3)
    img = (rng.standard_normal((40, 30, 3)) * 2.0).astype(np.float32)
    img[0, 0] = (np.nan, np.inf, -np.inf)
    np.testing.assert_array_equal(to_srgb8(img), _old_to_srgb8(img))
    np.testing.assert_array_equal(to_srgb8(img, 0.0, "clamp"), _old_to_srgb8(img))


def test_api_checks_exposure_and_tone_map():
    import raytracer
    from raytracer.errors import UserError

    img = np.full((2, 2, 3), 0.5, np.float32)
    assert raytracer.to_srgb8(img, exposure=1.0)[0, 0, 0] == 255
    with pytest.raises(UserError, match="exposure"):
        raytracer.to_srgb8(img, exposure=21.0)
    with pytest.raises(UserError, match="tone_map"):
        raytracer.to_srgb8(img, tone_map="filmic")


def test_png_gets_the_curve_and_the_linear_formats_do_not(tmp_path):
    from PIL import Image

    import raytracer

    img = np.array([[[0.18, 1.0, 10.0]]], np.float32)
    raytracer.save_image(img, tmp_path / "a.png", exposure=1.0, tone_map="aces")
    raytracer.save_image(img, tmp_path / "a.npy", exposure=1.0, tone_map="aces")
    png = np.asarray(Image.open(tmp_path / "a.png"))
    expected = np.floor(srgb_encode(tonemap.aces_filmic(img.astype(np.float64) * 2.0)) * 255 + 0.5)
    np.testing.assert_array_equal(png, expected.astype(np.uint8))
    np.testing.assert_array_equal(np.load(tmp_path / "a.npy"), img)


def _present(presenter, texture_target, out_target, exposure, tone_map):
    """Presenter.draw itself, into an RGBA32F target's framebuffer instead of the window's."""
    w, h = out_target.width, out_target.height
    presenter.draw(texture_target, w, h, exposure=exposure, tone_map=tone_map, framebuffer=out_target.fbo)
    return out_target.read()


@pytest.mark.parametrize("exposure", [0.0, 1.5])
def test_present_shader_matches_the_numpy_twin(gl, exposure):
    from OpenGL import GL

    from raytracer.gpu.objects import FullscreenQuad, RenderTarget
    from raytracer.gpu.presenter import Presenter

    w, h = 64, 8
    rng = np.random.default_rng(5)
    values = np.concatenate([np.geomspace(1e-4, 100.0, w * h // 2), rng.uniform(0, 4, w * h // 2)])
    img = np.stack([values, rng.permutation(values), values[::-1]], axis=1).reshape(h, w, 3).astype(np.float32)
    img[0, :3] = 0.0
    quad = FullscreenQuad()
    src, dst = RenderTarget(w, h), RenderTarget(w, h)
    presenter = Presenter(quad)
    try:
        GL.glBindTexture(GL.GL_TEXTURE_2D, src.texture)
        rgba = np.concatenate([img[::-1], np.ones((h, w, 1), np.float32)], axis=2)  # GL rows bottom-up
        GL.glTexSubImage2D(GL.GL_TEXTURE_2D, 0, 0, 0, w, h, GL.GL_RGBA, GL.GL_FLOAT, np.ascontiguousarray(rgba))
        for name in TONE_MAPS:
            got = _present(presenter, src, dst, exposure, name)
            want = srgb_encode(tonemap.tone_map(img.astype(np.float64) * 2.0**exposure, name))
            # float32 GLSL against float64: far inside the half step of an 8-bit output (1/510)
            np.testing.assert_allclose(got, want, atol=2e-4, err_msg=name)
    finally:
        presenter.delete()
        src.delete()
        dst.delete()
        quad.delete()
