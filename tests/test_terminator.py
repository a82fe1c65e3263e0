"""The shadow terminator fix (issue #27): Hanika, "Hacking the Shadow Terminator" (Ray Tracing Gems II, ch. 4).
A smooth low-poly sphere under one light: every pixel whose shading normal faces the light is lit on the true
(convex) surface, so a shadow ray that its own neighbouring triangles block darkens it wrongly.  Counted before
(shadow rays from the flat triangle) and after (from the offset point); the GPU's image against the reference."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import trimesh

from raytracer.core.scene import Camera, Light, Mesh, Render, Scene, Sky
from raytracer.reference import primary_rays, render_reference
from raytracer.reference.query import Batch, closest_hit, shadow_transmittance
from raytracer.reference.surface import spawn_origin, surface_at
from raytracer.reference.terminator import terminator_point
from raytracer.reference.vectors import dot
from raytracer.reference.world import NO_PRIMITIVE, world_at
from raytracer.tools.compare import image_metrics

LIGHT = (4.0, 0.3, 0.2)  # beside the sphere: the shadow line runs across the camera's view


def sphere_scene(smooth: bool = True, w: int = 96, h: int = 72) -> Scene:
    ico = trimesh.creation.icosphere(subdivisions=1)  # 80 faces: low-poly
    mesh = Mesh.from_arrays(ico.vertices, ico.faces, smooth=smooth, color=(0.9, 0.9, 0.9))
    return Scene(camera=Camera(position=(0.0, 0.0, 3.2), fov=45.0), render=Render(width=w, height=h, max_bounces=0,
                 ambient=(0.0, 0.0, 0.0)), sky=Sky(zenith=(0.0, 0.0, 0.0), horizon=(0.0, 0.0, 0.0)),
                 meshes=(mesh,), lights=(Light(position=LIGHT),))


def wrongly_dark(scene: Scene) -> tuple[int, int, int]:
    """(pixels lit by their shading normal, of them blocked from the flat point, blocked from the offset point)."""
    world = world_at(scene, 0.0)
    d = primary_rays(scene.camera, scene.render.width, scene.render.height)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    b = Batch.primary(np.broadcast_to(np.asarray(scene.camera.position, float), d.shape), d)
    prim, t = closest_hit(world, b)
    hit = prim != NO_PRIMITIVE
    h = surface_at(world, b.take(hit), prim[hit], t[hit])
    counts = []
    for start in (h.point, h.shadow_point):
        to_light = np.asarray(LIGHT) - start
        dist = np.linalg.norm(to_light, axis=1)
        omega = to_light / dist[:, None]
        lit = dot(h.normal, omega) > 0.0  # the shading normal faces the light: lit on the true surface
        origin = spawn_origin(replace(h, point=start), omega)
        trans = shadow_transmittance(world, origin, omega, dist, h.prim, np.zeros(len(dist), bool))
        counts.append((int(lit.sum()), int((lit & (trans[:, 0] == 0.0)).sum())))
    return counts[0][0], counts[0][1], counts[1][1]


def test_the_offset_removes_the_wrongly_shadowed_pixels():
    lit, before, after = wrongly_dark(sphere_scene())
    assert lit > 500
    assert before > 50, before  # the problem: saw-tooth patches along the shadow line
    assert after == 0, (before, after)


def test_the_offset_point_is_p_on_a_flat_triangle_and_above_it_on_a_convex_one():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(3, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)  # on the unit sphere: vertex normals = vertices (convex)
    bary = rng.dirichlet((1.0, 1.0, 1.0), 50)
    p = bary @ v
    n_flat = np.cross(v[1] - v[0], v[2] - v[0])
    n_flat /= np.linalg.norm(n_flat)
    flat = terminator_point(p, bary, *(np.broadcast_to(x, p.shape) for x in v),
                            *(np.broadcast_to(n_flat, p.shape) for _ in range(3)))
    np.testing.assert_allclose(flat, p, rtol=0, atol=1e-15)  # flat: every vertex plane is the triangle's plane
    concave = terminator_point(p, bary, *(np.broadcast_to(x, p.shape) for x in v),
                               *(np.broadcast_to(-x, p.shape) for x in v))
    np.testing.assert_array_equal(concave, p)  # above every vertex plane: P itself, bit for bit
    lifted = terminator_point(p, bary, *(np.broadcast_to(x, p.shape) for x in v),
                              *(np.broadcast_to(x, p.shape) for x in v))
    assert np.all((lifted - p) @ n_flat > 0.0)  # lifted off the flat triangle toward the outside


def test_a_flat_mesh_compiles_without_the_offset():
    from raytracer.gpu.shader_source import ShaderConfig

    assert ShaderConfig.for_scene(sphere_scene(smooth=False)).defines()["HAS_TERMINATOR"] == 0
    assert ShaderConfig.for_scene(sphere_scene(smooth=True)).defines()["HAS_TERMINATOR"] == 1


def test_the_gpu_offsets_as_the_reference_does(gl):
    from tests.test_mesh_gpu import gpu_image

    scene = sphere_scene(w=64, h=48)
    ref = render_reference(scene)
    for general in (False, True):
        m = image_metrics(gpu_image(scene, general=general), ref)
        assert m["p99_abs"] <= 2e-3 and m["mean_abs"] <= 5e-4, (general, m)
