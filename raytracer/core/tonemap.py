"""Exposure and tone curves for display (docs/model.md, "Exposure and tone mapping"); the NumPy twin of
shaders/lib/tonemap.glsl, function for function (snake_case names of the GLSL ones).

They turn the mean linear radiance of the samples into display-referred linear values in [0, 1], which the
sRGB encoding then writes: exposure first (c * 2^EV), then the curve.  Only what is shown or written as
8-bit sRGB passes through here (the window, .png, --output-dir and --video frames, F12); .npy, .pfm and
.exr stay linear radiance.

Sources, quoted in each function:
- three.js r17x `src/renderers/shaders/ShaderChunk/tonemapping_pars_fragment.glsl.js` (ReinhardToneMapping,
  ACESFilmicToneMapping, AgXToneMapping, NeutralToneMapping);
- ACES fit: Stephen Hill's RRT+ODT fit (BakingLab `ACES.hlsl`), as three.js writes it;
- AgX: Troy Sobotka's AgX, via Filament PR 7236 and Blender, as three.js writes it;
- Khronos PBR Neutral: KhronosGroup/ToneMapping `PBR_Neutral/README.md` (F90 = 0.04, Ks = 0.76, Kd = 0.15).
GLSL's mat3(a, b, c) takes columns; the matrices here are written as rows (M @ c), transposed where
three.js gives columns.
"""

from __future__ import annotations

import numpy as np

from .rules import TONE_MAPS  # index = the shader's TONE_* value (uToneMap)

# ACESFilmicToneMapping: sRGB => AP1-ish input matrix and back (three.js ACESInputMat / ACESOutputMat, rows).
ACES_INPUT = np.array([[0.59719, 0.35458, 0.04823], [0.07600, 0.90834, 0.01566], [0.02840, 0.13383, 0.83777]])
ACES_OUTPUT = np.array([[1.60475, -0.53108, -0.07367], [-0.10208, 1.10813, -0.00605], [-0.00327, -0.07276, 1.07602]])

# AgXToneMapping (three.js): linear sRGB -> linear Rec.2020 (rows), the inset and outset matrices (three.js gives
# columns; transposed here to rows), and back to sRGB (rows).
AGX_SRGB_TO_REC2020 = np.array([[0.6274, 0.3293, 0.0433], [0.0691, 0.9195, 0.0113], [0.0164, 0.0880, 0.8956]])
AGX_INSET = np.array(
    [
        [0.856627153315983, 0.137318972929847, 0.11189821299995],
        [0.0951212405381588, 0.761241990602591, 0.0767994186031903],
        [0.0482516061458583, 0.101439036467562, 0.811302368396859],
    ]
).T
AGX_OUTSET = np.array(
    [
        [1.1271005818144368, -0.1413297634984383, -0.14132976349843826],
        [-0.11060664309660323, 1.157823702216272, -0.11060664309660294],
        [-0.016493938717834573, -0.016493938717834257, 1.2519364065950405],
    ]
).T
AGX_REC2020_TO_SRGB = np.array([[1.6605, -0.5876, -0.0728], [-0.1246, 1.1329, -0.0083], [-0.0182, -0.1006, 1.1187]])
AGX_MIN_EV = -12.47393  # log2 range of the AgX log encoding
AGX_MAX_EV = 4.026069


def exposure_scale(exposure: float) -> float:
    """2^EV: the factor the radiance is multiplied by before the curve."""
    return float(2.0**exposure)


def _mat(m: np.ndarray, c: np.ndarray) -> np.ndarray:
    """M c for every pixel of c (..., 3)."""
    return c @ m.T


def reinhard(c: np.ndarray) -> np.ndarray:
    """three.js ReinhardToneMapping: saturate(c / (1 + c)) per channel (exposure applied before)."""
    return np.clip(c / (1.0 + c), 0.0, 1.0)


def rrt_and_odt_fit(v: np.ndarray) -> np.ndarray:
    """three.js RRTAndODTFit: (v (v + 0.0245786) - 0.000090537) / (v (0.983729 v + 0.4329510) + 0.238081)."""
    a = v * (v + 0.0245786) - 0.000090537
    b = v * (0.983729 * v + 0.4329510) + 0.238081
    return a / b


def aces_filmic(c: np.ndarray) -> np.ndarray:
    """three.js ACESFilmicToneMapping: c / 0.6 ("a brighter viewing environment", three.js #19621), the input
    matrix, RRTAndODTFit, the output matrix, saturate."""
    c = _mat(ACES_INPUT, c / 0.6)
    c = _mat(ACES_OUTPUT, rrt_and_odt_fit(c))
    return np.clip(c, 0.0, 1.0)


def agx_default_contrast_approx(x: np.ndarray) -> np.ndarray:
    """three.js agxDefaultContrastApprox: 15.5x^6 - 40.14x^5 + 31.96x^4 - 6.868x^3 + 0.4298x^2 + 0.1191x - 0.00232."""
    x2 = x * x
    x4 = x2 * x2
    return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232


def agx(c: np.ndarray) -> np.ndarray:
    """three.js AgXToneMapping: to Rec.2020, inset, log2 encoding over [AGX_MIN_EV, AGX_MAX_EV], the sigmoid,
    outset, pow 2.2, back to sRGB, clamp."""
    c = _mat(AGX_INSET, _mat(AGX_SRGB_TO_REC2020, c))
    c = np.clip((np.log2(np.maximum(c, 1e-10)) - AGX_MIN_EV) / (AGX_MAX_EV - AGX_MIN_EV), 0.0, 1.0)
    c = _mat(AGX_OUTSET, agx_default_contrast_approx(c))
    c = np.power(np.maximum(c, 0.0), 2.2)
    return np.clip(_mat(AGX_REC2020_TO_SRGB, c), 0.0, 1.0)


def pbr_neutral(c: np.ndarray) -> np.ndarray:
    """Khronos PBR Neutral (KhronosGroup/ToneMapping PBR_Neutral, as three.js NeutralToneMapping writes it):
    x = min(r, g, b); offset = x < 0.08 ? x - 6.25 x^2 : 0.04; c -= offset; p = max(c); below Ks = 0.76 that
    is all, else d = 0.24, p_n = 1 - d^2 / (p + d - Ks), c *= p_n / p, g = 1 - 1 / (Kd (p - p_n) + 1),
    c = mix(c, p_n (1, 1, 1), g)."""
    start, desaturation = 0.8 - 0.04, 0.15
    x = np.min(c, axis=-1, keepdims=True)
    offset = np.where(x < 0.08, x - 6.25 * x * x, 0.04)
    c = c - offset
    peak = np.max(c, axis=-1, keepdims=True)
    d = 1.0 - start
    with np.errstate(divide="ignore", invalid="ignore"):
        new_peak = 1.0 - d * d / (peak + d - start)
        scaled = c * (new_peak / peak)
        g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0)
        rolled = scaled * (1.0 - g) + new_peak * g
    return np.where(peak < start, c, rolled)


def tone_map(c: np.ndarray, name: str) -> np.ndarray:
    """The curve `name` (TONE_MAPS) of exposed linear radiance c (..., 3); "clamp" is clip to [0, 1]."""
    c = np.asarray(c, np.float64)
    if name == "clamp":
        return np.clip(c, 0.0, 1.0)
    if name == "reinhard":
        return reinhard(c)
    if name == "aces":
        return aces_filmic(c)
    if name == "agx":
        return agx(c)
    if name == "neutral":
        return pbr_neutral(c)
    raise ValueError(f"unknown tone map {name!r} (use {', '.join(TONE_MAPS)})")


def display(linear: np.ndarray, exposure: float = 0.0, tone_map_name: str = "clamp") -> np.ndarray:
    """Display-referred linear values in [0, 1] of linear radiance: tone_map(c * 2^EV).  With the defaults
    the input is returned as it is (the sRGB encoder clamps, as it always did: bit-identical)."""
    if exposure == 0.0 and tone_map_name == "clamp":
        return linear
    return tone_map(np.asarray(linear, np.float64) * exposure_scale(exposure), tone_map_name)
