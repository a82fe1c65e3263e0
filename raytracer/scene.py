"""The scene: one frozen description that the loader fills, the GPU uploads and the CPU reference reads.

Units are arbitrary scene units; colours are linear RGB; angles are degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Camera:
    position: Vec3 = (0.0, 1.0, 5.0)
    yaw: float = -90.0  # degrees; -90 looks down -Z
    pitch: float = 0.0  # degrees, clamped to [-89, 89] by the camera
    fov: float = 60.0  # vertical field of view in degrees, 0 < fov < 180


@dataclass(frozen=True)
class Render:
    width: int = 1200
    height: int = 800
    max_bounces: int = 5
    ambient: Vec3 = (0.1, 0.1, 0.1)
    indirect: bool = False  # one-bounce diffuse indirect light (Monte Carlo, docs/model.md)


@dataclass(frozen=True)
class Sky:
    zenith: Vec3 = (0.25, 0.45, 0.85)
    horizon: Vec3 = (0.85, 0.9, 1.0)


@dataclass(frozen=True)
class Sphere:
    position: Vec3
    radius: float
    color: Vec3 = (0.8, 0.8, 0.8)
    reflectivity: float = 0.0  # Schlick F0, k_r
    transparency: float = 0.0  # tau
    absorption: Vec3 = (0.0, 0.0, 0.0)  # sigma_a per unit length (Beer-Lambert)
    ior: float = 1.5  # eta


@dataclass(frozen=True)
class Plane:
    position: Vec3
    normal: Vec3 = (0.0, 1.0, 0.0)  # any non-zero length; see unit_normal
    color: Vec3 = (0.8, 0.8, 0.8)
    reflectivity: float = 0.0
    checker_color: Vec3 | None = None  # second colour of a checkerboard, or plain
    checker_size: float = 1.0  # edge length of one checker square

    @property
    def unit_normal(self) -> Vec3:
        n = math.sqrt(sum(c * c for c in self.normal))
        return (self.normal[0] / n, self.normal[1] / n, self.normal[2] / n)

    def tangent_frame(self) -> tuple[Vec3, Vec3]:
        """Checker axes (t, b): t = x-axis (z-axis for normals near x) made orthogonal to n, b = n x t."""
        n = self.unit_normal
        a = (0.0, 0.0, 1.0) if abs(n[0]) > 0.9 else (1.0, 0.0, 0.0)
        an = sum(x * y for x, y in zip(a, n, strict=False))
        t = tuple(x - an * y for x, y in zip(a, n, strict=False))
        tl = math.sqrt(sum(c * c for c in t))
        t = (t[0] / tl, t[1] / tl, t[2] / tl)
        b = (n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0])
        return t, b


@dataclass(frozen=True)
class Light:
    position: Vec3
    color: Vec3 = (1.0, 1.0, 1.0)
    orbit_speed: float = 0.0  # degrees per second about the vertical axis through orbit_center
    orbit_center: Vec3 = (0.0, 0.0, 0.0)
    radius: float = 0.0  # > 0: a spherical light sampled stochastically (soft shadows)

    def position_at(self, time: float) -> Vec3:
        """Position after `time` seconds of orbiting (counter-clockwise seen from +Y)."""
        if self.orbit_speed == 0.0:
            return self.position
        angle = math.radians(self.orbit_speed * time)
        c, s = math.cos(angle), math.sin(angle)
        dx = self.position[0] - self.orbit_center[0]
        dz = self.position[2] - self.orbit_center[2]
        return (self.orbit_center[0] + c * dx + s * dz, self.position[1], self.orbit_center[2] - s * dx + c * dz)


@dataclass(frozen=True)
class Scene:
    camera: Camera = field(default_factory=Camera)
    render: Render = field(default_factory=Render)
    sky: Sky = field(default_factory=Sky)
    spheres: tuple[Sphere, ...] = ()
    planes: tuple[Plane, ...] = ()
    lights: tuple[Light, ...] = ()
    source: str = "<scene>"  # the file it came from, for messages

    def with_overrides(
        self, width: int | None = None, height: int | None = None, max_bounces: int | None = None
    ) -> Scene:
        """The scene with command-line overrides of [render] applied."""
        changes = {
            k: v for k, v in (("width", width), ("height", height), ("max_bounces", max_bounces)) if v is not None
        }
        return replace(self, render=replace(self.render, **changes)) if changes else self

    def lights_at(self, time: float) -> tuple[Vec3, ...]:
        return tuple(light.position_at(time) for light in self.lights)
