"""Test helpers that restate the model independently of the code under test."""

from __future__ import annotations

import numpy as np


def primary_rays(position, yaw, pitch, fov, width, height):
    """Float64 ray directions straight from docs/model.md's camera formulas, (H, W, 3)."""
    y, p = np.radians(yaw), np.radians(pitch)
    f = np.array([np.cos(y) * np.cos(p), np.sin(p), np.sin(y) * np.cos(p)])
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    t = np.tan(np.radians(fov) / 2)
    i = np.arange(width) + 0.5
    j = np.arange(height) + 0.5
    x = (2 * i / width - 1) * (width / height) * t
    yy = (1 - 2 * j / height) * t
    d = f + x[None, :, None] * r + yy[:, None, None] * u
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def sphere_hits(origin, dirs, centre, radius):
    """Near and far roots (float64) of unit rays against one sphere; NaN where missed; and impact parameter."""
    f = np.asarray(origin, float) - np.asarray(centre, float)
    b = dirs @ f
    perp = f - b[..., None] * dirs
    impact2 = np.sum(perp * perp, axis=-1)
    disc = radius * radius - impact2
    s = np.sqrt(np.where(disc >= 0, disc, np.nan))
    return -b - s, -b + s, np.sqrt(impact2)


def assert_one_line_error(result, code: int, *needles: str) -> str:
    """A command that failed as promised: exit `code`, no traceback, one `error: ...` line on stderr
    holding every needle; returns that line."""
    stderr = result.stderr
    assert result.returncode == code, (result.returncode, stderr[-3000:])
    assert "Traceback" not in stderr, stderr[-3000:]
    lines = stderr.splitlines()
    assert len(lines) == 1 and "error: " in lines[0], stderr[-3000:]
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]
