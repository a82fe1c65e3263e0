"""Meshes in the GPU tracer (issue #24): its closest hits against float64 brute force, its images against the
float64 reference, a glass box's shadow against the closed form tau exp(-sigma w), no holes where triangles
share edges, and screen tiles that never leave a mesh to a tracer that does not test meshes."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from raytracer.core.fly_camera import FlyCamera
from raytracer.core.scene import Camera, Light, Mesh, Plane, Render, Scene, Sky, Sphere
from raytracer.reference import camera_basis, primary_rays, render_reference
from raytracer.tools.compare import image_metrics

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "scenes" / "models"
SKY = Sky(zenith=(0.3, 0.5, 0.9), horizon=(0.8, 0.85, 0.9))
CUBE_V = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)], float)
# outward winding: (v1 - v0) x (v2 - v0) points away from the centre (checked in test_the_cube_is_outward)
CUBE_F = np.array(
    [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4]]
    + [[1, 5, 7], [1, 7, 3]]
)
OCTA_V = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
OCTA_F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])


def scene_of(meshes, camera: Camera, w: int, h: int, bounces: int = 3, **kw) -> Scene:
    values = dict(
        camera=camera,
        render=Render(width=w, height=h, max_bounces=bounces, ambient=(0.08, 0.08, 0.08)),
        sky=SKY,
        meshes=tuple(meshes),
        lights=(Light(position=(3.0, 6.0, 4.0), color=(0.8, 0.75, 0.7)), Light(position=(-4.0, 5.0, 2.0))),
    )
    return Scene(**{**values, **kw})


def gpu_image(scene: Scene, view: str = "shaded", channels: int = 3, **options) -> np.ndarray:
    """(H, W, channels) from the full tracer over every pixel, row 0 at the top (alpha: the view's raw value)."""
    from raytracer.gpu.renderer import GpuRenderer

    renderer = GpuRenderer(scene, view=view, **options)
    target = renderer.new_target(scene.render.width, scene.render.height)
    try:
        renderer.active.draw(FlyCamera.from_scene(scene.camera), scene.lights_at(0.0), target)
        return target.read(channels)
    finally:
        target.delete()
        renderer.delete()


def brute_force(o: np.ndarray, d: np.ndarray, v0: np.ndarray, v1: np.ndarray, v2: np.ndarray):
    """Möller-Trumbore in float64 of rays o + t d (d: (R, 3)) against every triangle: (t, margin) per
    (ray, triangle), t = inf where it misses; margin = the least barycentric over the triangle's size,
    negative outside (how far the ray passes from an edge, relative). `o` is one origin (3,) or one per
    ray (R, 3)."""
    e1, e2 = v1 - v0, v2 - v0
    if np.ndim(o) == 2:  # the same formulas with s = o - v0 per (ray, triangle)
        p = np.cross(d[:, None, :], e2[None])
        det = np.einsum("tk,rtk->rt", e1, p)
        s = o[:, None, :] - v0[None]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.einsum("rtk,rtk->rt", s, p) / det
            q = np.cross(s, e1[None])
            v = np.einsum("rk,rtk->rt", d, q) / det
            t = np.einsum("tk,rtk->rt", e2, q) / det
            margin = np.minimum(np.minimum(u, v), 1.0 - u - v)
        return np.where((margin >= 0.0) & (t > 0.0), t, np.inf), np.nan_to_num(margin, nan=-1.0)
    p = np.cross(d[:, None, :], e2[None])
    det = np.einsum("tk,rtk->rt", e1, p)
    s = o - v0
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.einsum("tk,rtk->rt", s, p) / det
        q = np.cross(s, e1)
        v = (d @ q.T) / det
        t = np.einsum("tk,tk->t", e2, q)[None] / det
        margin = np.minimum(np.minimum(u, v), 1.0 - u - v)
    return np.where((margin >= 0.0) & (t > 0.0), t, np.inf), np.nan_to_num(margin, nan=-1.0)


def triangles(mesh: Mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v = mesh.world_vertices()[mesh.world_faces()]
    return v[:, 0], v[:, 1], v[:, 2]


def soup(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """n random small triangles in the unit cube (an open, self-intersecting mesh)."""
    centres = rng.uniform(-1.0, 1.0, (n, 1, 3))
    return (centres + rng.normal(0.0, 0.25, (n, 3, 3))).reshape(-1, 3), np.arange(3 * n).reshape(n, 3)


def test_the_cube_is_outward():
    v = CUBE_V[CUBE_F]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    assert np.all(np.einsum("ij,ij->i", n, v.mean(axis=1)) > 0.0)
    assert Mesh.from_arrays(CUBE_V, CUBE_F).geometry.closed_defect() is None


def test_closest_hits_match_brute_force(gl):
    """id and distance views of three random meshes (one mirrored, all rotated) against every triangle in
    float64: where the nearest hit is clear of edges and of the next hit, the GPU hits the same mesh at the
    same t; where every triangle is clearly missed, it sees the sky."""
    rng = np.random.default_rng(24)
    meshes = [
        Mesh.from_arrays(*soup(rng, 300), position=tuple(p), rotation=tuple(rng.uniform(-90, 90, 3)), scale=s)
        for p, s in (((-1.2, 0.2, 0.0), (1.0, 1.0, 1.0)), ((1.1, -0.1, -0.5), (0.8, -1.1, 1.0)), ((0, 1.3, -2), 1.5))
    ]
    camera = Camera(position=(0.3, 0.4, 4.5), yaw=-92.0, pitch=-3.0, fov=55.0)
    scene = scene_of(meshes, camera, 64, 48)
    ids = gpu_image(scene, "id", 4)[..., 3].ravel()
    dist = gpu_image(scene, "distance", 4)[..., 3].ravel()
    d = primary_rays(camera, 64, 48)
    o = np.array(camera.position)
    t_all, margins, owner = [], [], []
    for k, m in enumerate(meshes):
        t, margin = brute_force(o, d, *triangles(m))
        t_all.append(t)
        margins.append(margin)
        owner.append(np.full(t.shape[1], k))
    t, margin, owner = np.hstack(t_all), np.hstack(margins), np.concatenate(owner)
    order = np.argsort(t, axis=1)
    first, second = order[:, 0], order[:, 1]
    rows = np.arange(len(d))
    t1, t2 = t[rows, first], t[rows, second]
    clear = np.isfinite(t1) & (margin[rows, first] > 1e-4) & (t2 > t1 * (1.0 + 1e-4))
    assert clear.sum() > 300, "the view must see the meshes"
    np.testing.assert_array_equal(ids[clear], owner[first[clear]])  # id view: S + P + mesh index, S = P = 0
    np.testing.assert_allclose(dist[clear], t1[clear], rtol=1e-5)
    missed = np.all(margin < -1e-4, axis=1)
    assert missed.sum() > 300
    assert np.all(ids[missed] == -1.0)


REFERENCE_CASES = {
    "opaque": lambda: [
        Mesh(file=str(MODELS / "icosphere.ply"), position=(0.0, 1.0, 0.0), color=(0.8, 0.3, 0.2), reflectivity=0.2)
    ],
    "glass absorbing": lambda: [
        Mesh.from_arrays(
            CUBE_V, CUBE_F, position=(0.0, 0.8, 0.0), scale=1.4, rotation=(10.0, 35.0, 0.0),
            transparency=1.0, ior=1.5, absorption=(0.9, 0.2, 0.5), color=(1.0, 1.0, 1.0),
        )
    ],
    "rotated smooth": lambda: [
        Mesh(file=str(MODELS / "torus.ply"), position=(0.0, 1.2, 0.0), rotation=(60.0, 20.0, 10.0), smooth=True,
             color=(0.3, 0.6, 0.9), reflectivity=0.5)
    ],
    "open opaque absorbing": lambda: [  # seen inside through its open top: no Beer-Lambert on opaque meshes
        Mesh.from_arrays(CUBE_V, np.delete(CUBE_F, [6, 7], axis=0), position=(-0.3, 0.7, 0.0), scale=1.3,
                         rotation=(0.0, 25.0, 0.0), absorption=2.0, reflectivity=0.3, color=(0.9, 0.8, 0.3))
    ],
    "obj": lambda: [Mesh(file=str(MODELS / "capsule.obj"), position=(-0.8, 1.0, 0.0), rotation=(90.0, 0.0, 0.0))],
    "ply glass": lambda: [
        Mesh(file=str(MODELS / "capsule.ply"), position=(0.8, 1.0, 0.0), rotation=(90.0, 0.0, 30.0),
             transparency=0.8, absorption=0.4, smooth=True)
    ],
}  # fmt: skip


@pytest.mark.parametrize("case", REFERENCE_CASES)
def test_images_match_the_reference(gl, case):
    """docs/accuracy.md's bounds (p99 <= 2e-3, mean <= 5e-4), specialised and general shader."""
    camera = Camera(position=(0.0, 1.6, 4.0), yaw=-90.0, pitch=-10.0, fov=60.0)
    ground = Plane(position=(0.0, 0.0, 0.0), normal=(0.0, 1.0, 0.0), checker_color=(0.2, 0.2, 0.25), reflectivity=0.1)
    ball = Sphere(position=(1.6, 0.5, -1.0), radius=0.5, color=(0.2, 0.7, 0.3))
    scene = scene_of(REFERENCE_CASES[case](), camera, 64, 48, bounces=4, planes=(ground,), spheres=(ball,))
    ref = render_reference(scene)
    for general in (False, True):
        image = gpu_image(scene, general=general)
        assert np.isfinite(image).all()
        m = image_metrics(image, ref)
        assert m["p99_abs"] <= 2e-3 and m["mean_abs"] <= 5e-4, f"{case}, general={general}: {m}"


def test_a_glass_box_casts_tau_exp_minus_sigma_w(gl):
    """A floating glass cube (side w = 1 at heights 1..2, tau, sigma) under a light straight above, the eye
    below the cube's bottom, so every primary ray passes under it to the ground. Where the shadow ray
    crosses the top and bottom faces the radiance is rho (ambient + tau exp(-sigma w / cos) c cos), path w / cos
    with cos its y component; beside the shadow rho (ambient + c cos)."""
    tau, sigma = 0.7, np.array([0.9, 0.3, 0.05])
    box = Mesh.from_arrays(CUBE_V, CUBE_F, position=(0.0, 1.5, 0.0), transparency=tau, absorption=tuple(sigma))
    rho, c, ambient = np.array([0.8, 0.7, 0.6]), np.array([0.9, 0.85, 0.8]), 0.05
    camera = Camera(position=(0.0, 0.4, 3.0), yaw=-90.0, pitch=-7.0, fov=40.0)
    ground = Plane(position=(0.0, 0.0, 0.0), normal=(0.0, 1.0, 0.0), color=tuple(rho))
    w, h = 33, 25
    scene = Scene(
        camera=camera,
        render=Render(width=w, height=h, max_bounces=0, ambient=(ambient,) * 3),
        sky=SKY,
        planes=(ground,),
        meshes=(box,),
        lights=(Light(position=(0.0, 20.0, 0.0), color=tuple(c)),),
    )
    image = gpu_image(scene).reshape(-1, 3)
    d = primary_rays(camera, w, h)
    o = np.array(camera.position)
    t = -o[1] / d[:, 1]
    p = o + t[:, None] * d  # the ground point of each pixel (rays below the horizon)
    wl = np.array([0.0, 20.0, 0.0]) - p
    cos = wl[:, 1] / np.linalg.norm(wl, axis=1)
    s = 1.0 / wl[:, 1]  # the shadow ray's parameter per unit height
    x1, z1 = p[:, 0] + wl[:, 0] * 1.0 * s, p[:, 2] + wl[:, 2] * 1.0 * s  # where it meets y = 1 and y = 2
    x2, z2 = p[:, 0] + wl[:, 0] * 2.0 * s, p[:, 2] + wl[:, 2] * 2.0 * s
    through = np.all(np.abs(np.stack([x1, z1, x2, z2])) < 0.49, axis=0)  # top and bottom faces, clear of edges
    seen = d[:, 1] < 0.0  # rays going down from y = 0.4 reach the ground and stay below the cube
    pick = through & seen
    assert pick.sum() >= 20, "the view must see the ground in the box's shadow"
    expected = rho * (ambient + tau * np.exp(-sigma[None] * (1.0 / cos[pick, None])) * c * cos[pick, None])
    np.testing.assert_allclose(image[pick], expected, rtol=2e-5, atol=1e-6)
    outside = (np.minimum(np.abs(x1), np.abs(x2)) > 0.52) | (np.minimum(np.abs(z1), np.abs(z2)) > 0.52)
    lit = seen & outside  # the shadow ray passes beside the cube: the full light
    assert lit.sum() >= 20
    np.testing.assert_allclose(image[lit], rho * (ambient + c * cos[lit, None]), rtol=2e-5)


@pytest.mark.parametrize("shape", ["octahedron", "icosphere"])
def test_a_closed_mesh_has_no_holes_at_its_shared_edges(gl, shape):
    """Odd image sizes put the centre column and row on the octahedron's edges (x = 0, y = 0 seen from +z)
    and the centre pixel on its vertex; every pixel whose float64 ray crosses the silhouette's inside by
    more than 1e-3 must hit, at any scale."""
    for scale in (1e-3, 1.0, 1e3):
        if shape == "octahedron":
            mesh = Mesh.from_arrays(OCTA_V, OCTA_F, scale=scale)
        else:
            mesh = Mesh(file=str(MODELS / "icosphere.ply"), scale=scale)
        camera = Camera(position=(0.0, 0.0, 3.0 * scale), yaw=-90.0, pitch=0.0, fov=45.0)
        scene = scene_of([mesh], camera, 63, 47)
        ids = gpu_image(scene, "id", 4)[..., 3].ravel()
        d = primary_rays(camera, 63, 47)
        t, margin = brute_force(np.array(camera.position), d, *triangles(mesh))
        q = np.array(camera.position)[None] - (3.0 * scale / d[:, 2])[:, None] * d  # the rays at z = 0
        if shape == "octahedron":
            inside = np.abs(q[:, 0]) + np.abs(q[:, 1]) < (1.0 - 1e-3) * scale
        else:
            inside = np.linalg.norm(q[:, :2], axis=1) < 0.9 * scale  # its silhouette's radius is above 1
        assert inside.sum() > 200
        assert np.all(ids[inside] == 0.0), f"{shape} at scale {scale}: {np.sum(ids[inside] != 0.0)} holes"
        assert np.all(ids[~np.isfinite(t).any(axis=1) & (margin.max(axis=1) < -1e-3)] == -1.0)


def _mesh_hit_pixels(scene: Scene, camera: FlyCamera, width: int, height: int) -> np.ndarray:
    """(H, W) GL rows: a ray through the pixel's centre or a corner hits a mesh, directly or reflected off a
    mirror plane (float64, every triangle)."""
    from tests.test_screen_tiles import _rays

    tris = [triangles(m) for m in scene.meshes]
    out = np.zeros((height, width), bool)
    o = np.asarray(camera.position, float)
    for d in _rays(camera, width, height):
        flat = d.reshape(-1, 3)
        hit = np.zeros(len(flat), bool)
        for v in tris:
            hit |= np.isfinite(brute_force(o, flat, *v)[0]).any(axis=1)
        for pl in scene.planes:
            if pl.reflectivity == 0.0:
                continue
            n = np.asarray(pl.unit_normal)
            with np.errstate(divide="ignore", invalid="ignore"):
                tp = -((o - np.asarray(pl.position)) @ n) / (flat @ n)
            on = tp > 0.0
            p = o + tp[on, None] * flat[on]
            r = flat[on] - 2.0 * (flat[on] @ n)[:, None] * n
            for v in tris:  # each reflected ray starts at its own point on the plane
                hits = np.isfinite(brute_force(p, r, *v)[0]).any(axis=1)
                hit[np.flatnonzero(on)[hits]] = True
        out |= hit.reshape(height, width)
    return out


def _mesh_scene(seed: int) -> tuple[Scene, FlyCamera]:
    rng = np.random.default_rng(seed)
    mirror = Plane(position=(0.0, 0.0, 0.0), normal=(0.0, 1.0, 0.0), reflectivity=0.5, checker_color=(0.1, 0.1, 0.1))
    spheres = (Sphere(position=(-1.5, 0.5, 0.0), radius=0.5), Sphere(position=(2.0, 0.4, -2.0), radius=0.4))
    mesh = Mesh.from_arrays(OCTA_V, OCTA_F, position=tuple(rng.uniform([-2, 0.6, -3], [2, 2.5, 0])), scale=0.5)
    scene = scene_of([mesh], Camera(), 96, 64, bounces=2, planes=(mirror,), spheres=spheres)
    cam = FlyCamera(np.array([rng.normal(0, 1), rng.uniform(0.5, 3), rng.uniform(4, 7)]), float(rng.uniform(-110, -70)))
    cam.rotate(0.0, float(rng.uniform(-30, 15)))
    return scene, cam


def test_tiles_that_may_see_a_mesh_are_full():
    from raytracer.gpu.tiles import FULL, TILE
    from tests.test_screen_tiles import as_tiles, tiles_of

    kinds = set()
    for seed in range(6):
        scene, cam = _mesh_scene(seed)
        tiles = tiles_of(scene, cam, 96, 64)
        need = as_tiles(_mesh_hit_pixels(scene, cam, 96, 64), TILE)
        full = np.array([c == FULL for c in tiles.classes])[tiles.index]
        assert need.any()
        assert np.all(full[need]), f"seed {seed}: a tile that sees a mesh is not FULL"
        kinds |= {c == FULL for c in tiles.classes}
    assert kinds == {True, False}  # the views also had tiles of other classes


def test_drawing_a_mesh_scene_class_by_class_changes_no_pixel(gl):
    from tests.test_screen_tiles import _draw_both, drawing

    for seed, mirror in ((0, True), (3, True), (0, False)):
        scene, cam = _mesh_scene(seed)
        if not mirror:  # a matte ground: its tiles are lean classes, only those that see the mesh are FULL
            scene = replace(scene, planes=(replace(scene.planes[0], reflectivity=0.0),))
        for view in ("shaded", "id"):
            with drawing(scene, 96, 64, view=view) as (renderer, target):
                culled, whole = _draw_both(renderer, cam, scene.lights_at(0.0), target)
                assert len(renderer._programs) > 1  # class programs drew some tiles
                np.testing.assert_array_equal(culled, whole, err_msg=f"seed {seed}, {view}")


def test_double_renders_meshes_within_the_bounds(gl):
    """--double: the mesh code stays float32 (buffer textures), the rest is float64; still within bounds."""
    camera = Camera(position=(0.0, 1.6, 4.0), yaw=-90.0, pitch=-10.0, fov=60.0)
    scene = scene_of(REFERENCE_CASES["glass absorbing"](), camera, 48, 32, bounces=3)
    m = image_metrics(gpu_image(scene, double=True), render_reference(scene))
    assert m["p99_abs"] <= 2e-3 and m["mean_abs"] <= 5e-4, m


def test_the_camera_basis_matches_the_renderer():
    """The brute-force checks above build rays with the reference's camera: the same one as FlyCamera's."""
    camera = Camera(position=(0.3, 0.4, 4.5), yaw=-92.0, pitch=-3.0, fov=55.0)
    ours = FlyCamera.from_scene(camera).basis()
    for a, b in zip(ours, camera_basis(camera), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_mesh_upload_sizes():
    """The buffer texels: 2 per BVH entry, 3 per triangle, 3 per mesh, normals only for smooth meshes."""
    from raytracer.core.mesh_world import mesh_world
    from raytracer.gpu.mesh_upload import mesh_texels

    flat = scene_of([Mesh.from_arrays(CUBE_V, CUBE_F)], Camera(), 8, 8)
    smooth = replace(flat, meshes=(replace(flat.meshes[0], smooth=True),))
    for scene, normals in ((flat, 1), (smooth, 36)):
        world = mesh_world(scene)
        t = mesh_texels(world)
        assert len(t["uMeshNodes"]) == 2 * world.bvh.node_count and len(t["uMeshTris"]) == 36
        assert len(t["uMeshNormals"]) == normals and len(t["uMeshMaterial"]) == 3
        assert np.all(t["uMeshTris"][1::3, 3] == world.face_mesh[world.bvh.order])


def test_one_renderer_uploads_its_meshes_once_and_a_material_edit_reuses_them(gl, monkeypatch):
    from raytracer.gpu import mesh_upload
    from raytracer.gpu.renderer import GpuRenderer

    uploads = []
    real = mesh_upload.MeshBuffers.__init__
    monkeypatch.setattr(mesh_upload.MeshBuffers, "__init__", lambda self, s: uploads.append(1) or real(self, s))
    scene, camera = _mesh_scene(3)
    edited = replace(scene, meshes=(replace(scene.meshes[0], color=(0.9, 0.1, 0.2), reflectivity=0.4),))
    r = GpuRenderer(scene)
    try:
        r.prepare(camera, 64, 48)  # the screen tiles' programs besides the full tracer
        r.render(camera, scene.lights_at(0.0), 64, 48)
        assert len(r._programs) > 1 and len(uploads) == 1, "every program draws from the one upload"
        r.set_scene(edited)
        image = r.render(camera, edited.lights_at(0.0), 64, 48)
        assert len(uploads) == 1, "a material edit writes the material texels in place"
    finally:
        r.delete()
    fresh = GpuRenderer(edited)
    try:
        assert np.array_equal(image, fresh.render(camera, edited.lights_at(0.0), 64, 48)), "as a fresh upload draws"
    finally:
        fresh.delete()


def test_a_material_edit_keeps_the_texture_array_while_its_layers_stay(gl):
    from raytracer.core.loader import load_scene
    from raytracer.gpu.renderer import GpuRenderer
    from raytracer.resources import SCENE_DIR

    scene = load_scene(SCENE_DIR / "textured.toml")
    mesh = scene.meshes[0]
    glossier = replace(scene, meshes=(replace(mesh, reflectivity=0.3, overrides=(*mesh.overrides, "reflectivity")),))
    untextured = replace(scene, meshes=(replace(mesh, materials="scene"),))
    camera = FlyCamera.from_scene(scene.camera)
    r = GpuRenderer(scene)
    try:
        r.render(camera, scene.lights_at(0.0), 48, 32)
        images = r._meshes.buffers.images
        assert images is not None and images.source.shape[0] >= 1, "the model's texture is uploaded"
        for edited, kept in ((glossier, True), (untextured, False)):
            r.set_scene(edited)
            image = r.render(camera, edited.lights_at(0.0), 48, 32)
            assert (r._meshes.buffers.images is images) == kept
            fresh = GpuRenderer(edited)
            try:
                assert np.array_equal(image, fresh.render(camera, edited.lights_at(0.0), 48, 32)), "as a fresh upload"
            finally:
                fresh.delete()
    finally:
        r.delete()
