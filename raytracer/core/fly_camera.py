"""The fly camera: position, yaw and pitch in degrees, and the basis of docs/model.md. No GL here."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .scene import Camera

PITCH_LIMIT = 89.0  # degrees; keeps forward away from the world up axis
WORLD_UP = np.array([0.0, 1.0, 0.0])


@dataclass
class FlyCamera:
    position: np.ndarray  # float64, world space
    yaw: float = -90.0
    pitch: float = 0.0
    fov: float = 60.0

    @classmethod
    def from_scene(cls, spec: Camera) -> FlyCamera:
        cam = cls(np.array(spec.position, dtype=np.float64), spec.yaw, 0.0, spec.fov)
        cam.rotate(0.0, spec.pitch)
        return cam

    def rotate(self, d_yaw: float, d_pitch: float) -> None:
        """Turn by degrees; yaw wraps into [-180, 180), pitch is clamped to +-89."""
        self.yaw = (self.yaw + d_yaw + 180.0) % 360.0 - 180.0
        self.pitch = min(PITCH_LIMIT, max(-PITCH_LIMIT, self.pitch + d_pitch))

    def forward(self) -> np.ndarray:
        y, p = math.radians(self.yaw), math.radians(self.pitch)
        return np.array([math.cos(y) * math.cos(p), math.sin(p), math.sin(y) * math.cos(p)])

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(forward, right, up): r = normalize(f x Y), u = r x f."""
        f = self.forward()
        r = np.cross(f, WORLD_UP)
        r /= np.linalg.norm(r)
        return f, r, np.cross(r, f)

    def move(self, forward: float, right: float, up: float) -> None:
        """Move by distances along the horizontal view direction, its right, and world up."""
        y = math.radians(self.yaw)
        ahead = np.array([math.cos(y), 0.0, math.sin(y)])
        side = np.array([-math.sin(y), 0.0, math.cos(y)])  # = normalize(ahead x Y)
        self.position = self.position + forward * ahead + right * side + up * WORLD_UP

    @property
    def tan_half_fov(self) -> float:
        return math.tan(math.radians(self.fov) / 2.0)

    def ray_direction(self, i: float, j: float, width: int, height: int) -> np.ndarray:
        """Unit direction through pixel (i, j) (i from the left, j from the top), at its centre."""
        f, r, u = self.basis()
        t = self.tan_half_fov
        x = (2.0 * (i + 0.5) / width - 1.0) * (width / height) * t
        y = (1.0 - 2.0 * (j + 0.5) / height) * t
        d = f + x * r + y * u
        return d / np.linalg.norm(d)
