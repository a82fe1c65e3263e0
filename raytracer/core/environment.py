"""The environment map (docs/model.md, "The environment map"): an equirectangular HDR image as the sky, and
its importance-sampling tables for image-based lighting.  GL-free; read by the GPU upload and the reference.

Conventions (three.js and the glTF sample viewers'):
    d' = Ry(-rotation) d,   u = 0.5 + atan2(d'.z, d'.x) / 2pi,   v = acos(clamp(d'.y, -1, 1)) / pi
row 0 = the file's top row (v = 0 straight up), REPEAT in u, CLAMP in v, no mirror; E(d) bilinear in linear
float (raytracer/reference/texture.py).  Ry(a) is the right-handed rotation about +Y (counter-clockwise seen
from above, as a light's orbit): Ry(-r) d = (cos r d.x - sin r d.z, d.y, sin r d.x + cos r d.z).

Importance sampling (pbrt-v3's InfiniteAreaLight recipe, with the pdf from the stored function): the weight of
texel (i, j) is f_ij = lum'(E)_ij sin(theta_j), theta_j = pi (j + 0.5) / H at the row centre, lum = Rec. 709
luminance, lum' its [1/8, 3/4, 1/8] tent filter (the bilinear lookup's footprint integral, SamplingTables.of);
the marginal over rows and the conditional of each row are piecewise constant in (u, v), sampled by inverting
their CDFs exactly, so p(u, v) = f_ij / mean(f) on texel (i, j) and p(omega) = p(u, v) / (2 pi^2 sin theta)
with theta of the sampled direction.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709 / sRGB primaries

# Image-based lighting's samples (ShaderConfig.env_strategy, env_light.glsl's ENV_*, reference/env_light.py)
STRATEGY_MIS = 0  # both samples, power heuristic (the default)
STRATEGY_MAP = 1  # the map's sample alone
STRATEGY_COSINE = 2  # the cosine sample alone


def rotation_cos_sin(rotation: float) -> tuple[float, float]:
    """(cos r, sin r) of [sky] rotation r in degrees, in float64: what Ry(-r) is formed from, on the host for the
    shader's uEnvRotation and in the reference alike."""
    r = math.radians(rotation)
    return math.cos(r), math.sin(r)


class EnvironmentMap:
    """The texels (H, W, 3) float32 of one map, row 0 = top, and where they came from (`source`, not compared)."""

    __slots__ = ("texels", "source", "_digest", "_tables", "_max")

    def __init__(self, texels: np.ndarray, source: str | None = None) -> None:
        t = np.ascontiguousarray(texels, dtype=np.float32)
        if t.ndim != 3 or t.shape[2] != 3 or t.shape[0] < 1 or t.shape[1] < 1:
            raise ValueError(f"an environment map is (H, W, 3) texels, got shape {t.shape}")
        t.setflags(write=False)
        self.texels, self.source = t, source
        self._digest: bytes | None = None
        self._tables: SamplingTables | None = None
        self._max: float | None = None

    @property
    def width(self) -> int:
        return int(self.texels.shape[1])

    @property
    def height(self) -> int:
        return int(self.texels.shape[0])

    def digest(self) -> bytes:
        if self._digest is None:
            self._digest = hashlib.sha1(self.texels.tobytes() + str(self.texels.shape).encode()).digest()
        return self._digest

    def __eq__(self, other: object) -> bool:
        return isinstance(other, EnvironmentMap) and self.digest() == other.digest()

    def __hash__(self) -> int:
        return hash(self.digest())

    def __repr__(self) -> str:
        return f"EnvironmentMap({self.width}x{self.height}, source={self.source!r})"

    def max_value(self) -> float:
        if self._max is None:
            self._max = float(self.texels.max())
        return self._max

    def tables(self) -> SamplingTables:
        """The importance-sampling tables (built once)."""
        if self._tables is None:
            self._tables = SamplingTables.of(self.texels)
        return self._tables


class SamplingTables:
    """The piecewise-constant 2D distribution of a map from weights f (H, W) = lum x sin(theta_row): the
    marginal CDF over rows (H + 1,) and each row's conditional CDF (H, W + 1), all float64; `total` = sum of
    f. The weights themselves are not kept (an H x W float64 array: 1 GiB at the size limit)."""

    __slots__ = ("marginal_cdf", "conditional_cdf", "total")

    def __init__(self, func: np.ndarray) -> None:
        h, w = func.shape
        row_sum = func.sum(axis=1)
        self.total = float(row_sum.sum())
        cond = np.zeros((h, w + 1))
        cond[:, 1:] = np.cumsum(func, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cond = np.where(row_sum[:, None] > 0, cond / row_sum[:, None], np.linspace(0, 1, w + 1))
        cond[:, -1] = 1.0
        self.conditional_cdf = cond
        marg = np.zeros(h + 1)
        marg[1:] = np.cumsum(row_sum)
        self.marginal_cdf = marg / self.total if self.total > 0 else np.linspace(0, 1, h + 1)
        self.marginal_cdf[-1] = 1.0

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of the map the tables sample."""
        h, w1 = self.conditional_cdf.shape
        return h, w1 - 1

    @classmethod
    def of(cls, texels: np.ndarray) -> SamplingTables:
        """f = (tent-filtered luminance) x sin(theta_row).  The filter [1/8, 3/4, 1/8] along each axis (REPEAT in
        u, CLAMP in v) is the integral of the bilinear lookup over a texel's footprint, so f > 0 wherever the
        bilinear E can be > 0: the map-only estimator is unbiased too (a plain luminance would give pdf 0 where
        a bright texel bleeds into a black neighbour)."""
        h = texels.shape[0]
        lum = np.asarray(texels, np.float64) @ LUMINANCE
        lum = 0.75 * lum + 0.125 * (np.roll(lum, 1, axis=1) + np.roll(lum, -1, axis=1))
        up, down = np.vstack([lum[:1], lum[:-1]]), np.vstack([lum[1:], lum[-1:]])
        lum = 0.75 * lum + 0.125 * (up + down)
        sin_theta = np.sin(math.pi * (np.arange(h) + 0.5) / h)
        return cls(lum * sin_theta[:, None])
