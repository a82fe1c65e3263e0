"""Probe shaders (shaders/probes/): the least code that does the work of one profile stage.

`python -m raytracer.bench --suite probes` times each probe against the tracer on the same scene,
interleaved frame by frame, and reports the ratio (docs/performance.md, "Stages against their probes").
"""

from __future__ import annotations

import numpy as np
from OpenGL import GL

from ..core.fly_camera import FlyCamera
from ..core.pruning import prune_weight
from ..core.scene import Scene, Vec3
from ..gpu.objects import FullscreenQuad, RenderTarget
from ..gpu.program import link_program
from ..gpu.scene_upload import SceneArrays
from ..gpu.shader_source import assemble

PROBES = ("sky", "closest_hit", "occlusion", "tree")


class ProbeProgram:
    """One compiled probe for one scene's counts; draws like the tracer (same camera-relative uniforms)."""

    def __init__(self, name: str, scene: Scene, quad: FullscreenQuad) -> None:
        if name not in PROBES:
            raise ValueError(f"unknown probe {name!r}; one of {', '.join(PROBES)}")
        counts = {"SPHERE": len(scene.spheres), "PLANE": len(scene.planes), "LIGHT": len(scene.lights)}
        defines = {f"{k}_COUNT": n for k, n in counts.items()} | {f"{k}_CAP": max(n, 1) for k, n in counts.items()}
        defines["MAX_BOUNCES"] = scene.render.max_bounces
        self.name, self.scene, self.quad = name, scene, quad
        self.arrays = SceneArrays.of(scene)
        self.program = link_program(assemble("fullscreen.vert"), assemble(f"probes/{name}.frag", defines))

    def _set(self, name: str, size: int, values) -> None:
        rows = np.asarray(values, dtype=np.float32).reshape(-1, size)
        loc = GL.glGetUniformLocation(self.program, name)
        if loc >= 0 and len(rows):
            getattr(GL, f"glUniform{size}fv")(loc, len(rows), rows)

    def draw(self, camera: FlyCamera, lights: tuple[Vec3, ...], target: RenderTarget) -> None:
        s, a, cam = self.scene, self.arrays, camera.position
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, target.fbo)
        GL.glViewport(0, 0, target.width, target.height)
        GL.glUseProgram(self.program)
        for name, v in zip(("uCamForward", "uCamRight", "uCamUp"), camera.basis(), strict=True):
            self._set(name, 3, v)
        self._set("uTanHalfFov", 1, [camera.tan_half_fov])
        self._set("uResolution", 2, [target.width, target.height])
        self._set("uSkyZenith", 3, s.sky.zenith)
        self._set("uSkyHorizon", 3, s.sky.horizon)
        self._set("uAmbient", 3, s.render.ambient)
        self._set("uPruneWeight", 1, [prune_weight(s, True)])
        self._set("uSphereGeom", 4, np.column_stack([a.sphere_centres - cam, a.sphere_radii]))
        self._set("uSphereColor", 4, [(*o.color, o.reflectivity) for o in s.spheres])
        self._set("uSphereMedium", 4, [(*o.absorption, o.ior) for o in s.spheres])
        self._set("uSphereTau", 1, [o.transparency for o in s.spheres])
        w = np.einsum("ij,ij->i", a.plane_normals, cam - a.plane_points)
        self._set("uPlaneGeom", 4, np.column_stack([a.plane_normals, w]))
        self._set("uPlaneColor", 4, [(*o.color, o.reflectivity) for o in s.planes])
        self._set("uLightPos", 3, np.array(lights, dtype=np.float64).reshape(-1, 3) - cam)
        self._set("uLightColor", 3, [o.color for o in s.lights])
        self.quad.draw()
        GL.glUseProgram(0)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)

    def delete(self) -> None:
        GL.glDeleteProgram(self.program)
