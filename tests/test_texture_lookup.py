"""The float64 texture lookup (raytracer/reference/texture.py) against closed forms: exact bilinear values,
texel centres, wrap modes at the seams. GL-free; the GLSL twin is checked against it where it is used."""

from __future__ import annotations

import numpy as np
import pytest

from raytracer.reference.texture import (
    WRAP_CLAMP,
    WRAP_MIRROR,
    WRAP_REPEAT,
    bilinear,
    bilinear_layer,
    wrap_texel,
)

# a 2x3 (H x W) texture with one channel: value = 10 * row + column
TEX = np.array([[[0.0], [1.0], [2.0]], [[10.0], [11.0], [12.0]]])


def at(u: float, v: float, wu: int = WRAP_REPEAT, wv: int = WRAP_REPEAT) -> float:
    return float(bilinear(TEX, np.array([u]), np.array([v]), wu, wv)[0, 0])


def test_texel_centres_return_the_texel() -> None:
    for row in range(2):
        for col in range(3):
            assert at((col + 0.5) / 3, (row + 0.5) / 2) == 10 * row + col


def test_between_centres_is_the_bilinear_mix() -> None:
    # halfway between columns 0 and 1, a quarter of the way from row 0's centre to row 1's
    u, v = 1.0 / 3.0, 0.25 + 0.25 * 0.5
    assert at(u, v) == pytest.approx(0.75 * 0.5 + 0.25 * 10.5, abs=1e-12)


def test_repeat_wraps_the_seam() -> None:
    # u = 0 sits halfway between the last column's centre (wrapped) and the first's
    assert at(0.0, 0.25) == pytest.approx(0.5 * (2.0 + 0.0), abs=1e-12)
    assert at(1.0, 0.25) == pytest.approx(at(0.0, 0.25), abs=1e-12)
    assert at(0.1 + 3.0, 0.25) == pytest.approx(at(0.1, 0.25), abs=1e-12)
    assert at(0.1 - 2.0, 0.25) == pytest.approx(at(0.1, 0.25), abs=1e-12)


def test_clamp_holds_the_edge_texel() -> None:
    assert at(0.0, 0.25, WRAP_CLAMP, WRAP_CLAMP) == 0.0
    assert at(1.0, 0.25, WRAP_CLAMP, WRAP_CLAMP) == 2.0
    assert at(0.5, -5.0, WRAP_CLAMP, WRAP_CLAMP) == 1.0
    assert at(0.5, 7.0, WRAP_CLAMP, WRAP_CLAMP) == 11.0


def test_wrap_texel_modes() -> None:
    i = np.arange(-6, 7)
    assert list(wrap_texel(i, 3, WRAP_REPEAT)) == [0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0]
    assert list(wrap_texel(i, 3, WRAP_CLAMP)) == [0, 0, 0, 0, 0, 0, 0, 1, 2, 2, 2, 2, 2]
    # mirrored repeat: ... 2 1 0 | 0 1 2 | 2 1 0 | 0 1 2 ...
    assert list(wrap_texel(i, 3, WRAP_MIRROR)) == [0, 1, 2, 2, 1, 0, 0, 1, 2, 2, 1, 0, 0]


def test_layers_and_per_ray_wrap() -> None:
    layers = np.stack([TEX, TEX + 100.0])
    u = np.array([0.0, 0.0])
    v = np.array([0.25, 0.25])
    got = bilinear_layer(layers, np.array([1, 0]), u, v, np.array([WRAP_REPEAT, WRAP_CLAMP]), WRAP_CLAMP)
    assert got[:, 0].tolist() == [pytest.approx(101.0, abs=1e-12), 0.0]
