"""Pixel rays of the pinhole camera, eq (1); the twin of shaders/lib/camera.glsl."""

from __future__ import annotations

import math

import numpy as np

from ..core.scene import Camera
from .vectors import normalize


def camera_basis(camera: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward, right, up of the model (pitch clamped to [-89, 89] degrees)."""
    yaw = math.radians(camera.yaw)
    pitch = math.radians(min(89.0, max(-89.0, camera.pitch)))
    f = np.array([math.cos(yaw) * math.cos(pitch), math.sin(pitch), math.sin(yaw) * math.cos(pitch)])
    r = normalize(np.cross(f, np.array([0.0, 1.0, 0.0])))
    u = np.cross(r, f)
    return f, r, u


def primary_rays(camera: Camera, width: int, height: int) -> np.ndarray:
    """Unit directions (H*W, 3) through the pixel centres, row 0 = top, eq (1)."""
    return jittered_rays(camera, width, height, np.full((width * height, 2), 0.5))


def jittered_rays(camera: Camera, width: int, height: int, xi: np.ndarray) -> np.ndarray:
    """Unit directions (H*W, 3) through (i + xi_1, j + xi_2) of each pixel; xi is (H*W, 2), row-major."""
    f, r, u = camera_basis(camera)
    focal = math.tan(math.radians(camera.fov) / 2.0)
    i = np.tile(np.arange(width), height)
    j = np.repeat(np.arange(height), width)
    x = (2.0 * (i + xi[:, 0]) / width - 1.0) * (width / height) * focal
    y = (1.0 - 2.0 * (j + xi[:, 1]) / height) * focal
    return normalize(f + x[:, None] * r + y[:, None] * u)
