"""Meshes in the float64 reference, inspector, picking and panel (docs/model.md, "Meshes"), against closed
forms: the analytic sphere, slab intersections, Beer-Lambert through a box, Lambert's law, energy balance."""

from __future__ import annotations

import dataclasses
import io
import math

import numpy as np
import pytest
import trimesh

import raytracer
from raytracer.app.frame_sources import Recorder, ReplayFrames
from raytracer.app.picking import pick
from raytracer.app.record_file import read_record
from raytracer.core.scene import Camera, Light, Mesh, Plane, Render, Scene, Sky, Sphere
from raytracer.inspector.trace import inspect_scene
from raytracer.reference import render_reference, trace_rays
from raytracer.reference.camera import primary_rays
from raytracer.reference.integrator import branch_weights
from raytracer.reference.mesh_scene import mesh_scene_hit
from raytracer.reference.physics import fr_dielectric, sph_intersect
from raytracer.reference.query import Batch, closest_hit, shadow_transmittance
from raytracer.reference.surface import surface_at
from raytracer.reference.triangle import tri_intersect, tri_ray
from raytracer.reference.world import NO_PRIMITIVE, world_at
from raytracer.window.null import NullWindow
from tests.test_app import FakeWindow, still_scene
from tests.test_panel_control import PanelFrames, make  # noqa: F401  (make: the fixture)

SKY = (0.3, 0.5, 0.7)
CUBE_V = np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])
CUBE_F = np.array(
    [
        [0, 1, 3],
        [0, 3, 2],
        [4, 6, 7],
        [4, 7, 5],
        [0, 4, 5],
        [0, 5, 1],
        [2, 3, 7],
        [2, 7, 6],
        [0, 2, 6],
        [0, 6, 4],
        [1, 5, 7],
        [1, 7, 3],
    ]
)  # fmt: skip  (outward, counter-clockwise seen from outside)


def icosphere(subdivisions: int, radius: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    ico = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return np.asarray(ico.vertices), np.asarray(ico.faces)


def rays_at(world, o: np.ndarray, d: np.ndarray) -> Batch:
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return Batch.primary(np.broadcast_to(o, d.shape).copy(), d)


def test_the_box_culling_finds_exactly_the_hits_of_a_test_against_every_triangle():
    v, f = icosphere(3)
    scene = Scene(meshes=(Mesh.from_arrays(v, f, position=(0.3, -0.2, 0.1)), Mesh.from_arrays(CUBE_V, CUBE_F)))
    tris = world_at(scene, 0.0).mesh
    rng = np.random.default_rng(7)
    ro = rng.normal(size=(400, 3)) * 2.0
    rd = rng.uniform(-1.2, 1.2, size=(400, 3)) - ro  # toward the meshes, some inside them, some missing
    rd /= np.linalg.norm(rd, axis=1, keepdims=True)
    t, face = mesh_scene_hit(tris, ro, rd, np.full(400, np.inf))
    every, _ = tri_intersect(ro[:, None], tri_ray(rd)[:, None], tris.v0[None], tris.v1[None], tris.v2[None])
    every = np.where(every > 0.0, every, np.inf)
    nearest = np.argmin(every, axis=1)
    assert 200 < (face >= 0).sum() < 400
    assert np.array_equal(t, every[np.arange(400), nearest])
    assert np.array_equal(face, np.where(np.isfinite(t), nearest, -1))


def test_glass_furnace_a_clear_closed_icosphere_in_a_uniform_sky_shows_the_sky():
    # No lights, no ambient, tau = 1, sigma = 0: every branch ends in the sky and F + (1 - F) = 1 at each
    # interface, so the pixel is sky * (1 - the weight left at the depth cut), which is below 1e-6 except
    # where the rays keep reflecting inside (the rim: F near 1).
    v, f = icosphere(3)
    scene = Scene(
        camera=Camera(position=(0.0, 0.0, 4.0), fov=40.0),
        render=Render(width=32, height=32, max_bounces=16, ambient=0.0),
        sky=Sky(zenith=SKY, horizon=SKY),
        meshes=(Mesh.from_arrays(v, f, transparency=1.0, ior=1.5),),
    )
    image = render_reference(scene).reshape(-1, 3)
    ids, _ = closest_hit(
        world_at(scene, 0.0), rays_at(None, np.array([0.0, 0.0, 4.0]), primary_rays(scene.camera, 32, 32))
    )
    on = ids != NO_PRIMITIVE
    assert on.sum() > 150
    assert np.array_equal(image[~on], np.broadcast_to(SKY, (int((~on).sum()), 3)))
    assert (image <= np.array(SKY) * (1.0 + 1e-12)).all()  # energy: no branch weight created
    close = np.all(np.abs(image[on] / SKY - 1.0) <= 1e-6, axis=1)
    assert close.mean() > 0.8, close.mean()


def _box_scene(tau: float, sigma, rotation=(0.0, 0.0, 0.0)) -> Scene:
    box = Mesh.from_arrays(CUBE_V, CUBE_F, scale=(0.5, 0.4, 0.5), position=(0.0, 1.0, 0.0), rotation=rotation,
                           transparency=tau, absorption=sigma)  # fmt: skip
    return Scene(planes=(Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0)),), lights=(Light((0.0, 10.0, 0.0)),), meshes=(box,))


@pytest.mark.parametrize("rotation", [(0.0, 0.0, 0.0), (0.0, 37.0, 0.0)])
def test_a_glass_box_shadow_is_tau_exp_minus_sigma_width(rotation):
    sigma = np.array([0.3, 0.5, 1.2])
    world = world_at(_box_scene(0.6, tuple(sigma), rotation), 0.0)
    light = np.array([0.0, 10.0, 0.0])
    # from the floor to the light through the top and bottom faces (a rotation about y keeps them)
    p = np.array([[0.1, 0.0, -0.05], [0.0, 0.0, 0.0]])
    to = light - p
    dist = np.linalg.norm(to, axis=1)
    trans = shadow_transmittance(world, p, to / dist[:, None], dist, np.full(2, -1), np.zeros(2, bool))
    width = 0.8 / (to[:, 1] / dist)  # the box's height 2 * 0.4 over cos of the ray's tilt from vertical
    np.testing.assert_allclose(trans, 0.6 * np.exp(-sigma * width[:, None]), rtol=1e-13)
    # from inside the box (y = 1.1) up: one inside piece that starts in the glass, length 1.4 - 1.1
    q = np.array([[0.0, 1.1, 0.0]])
    trans = shadow_transmittance(
        world, q, np.array([[0.0, 1.0, 0.0]]), np.array([8.9]), np.full(1, -1), np.zeros(1, bool)
    )
    np.testing.assert_allclose(trans[0], 0.6 * np.exp(-sigma * 0.3), rtol=1e-12)
    # beside the box: untouched, exactly 1
    r = np.array([[2.0, 0.0, 0.0]])
    w = (light - r) / np.linalg.norm(light - r)
    assert np.array_equal(
        shadow_transmittance(world, r, w, np.linalg.norm(light - r)[None], np.full(1, -1), np.zeros(1, bool)),
        np.ones((1, 3)),
    )


def test_an_opaque_box_blocks_the_light_and_the_floor_under_it_gets_only_ambient():
    scene = dataclasses.replace(_box_scene(0.0, 0.0), render=Render(ambient=0.1))
    world = world_at(scene, 0.0)
    p = np.array([[0.0, 0.0, 0.0]])
    assert shadow_transmittance(
        world, p, np.array([[0.0, 1.0, 0.0]]), np.array([10.0]), np.full(1, -1), np.zeros(1, bool)
    ).tolist() == [[0.0] * 3]
    # the floor point under the box, seen from the side: rho * ambient (the plane's default colour)
    o = np.array([3.0, 0.5, 0.0])
    radiance = trace_rays(scene, o, np.array([0.0, 0.0, 0.0]) - o)
    np.testing.assert_allclose(radiance[0], np.array(scene.planes[0].color) * 0.1, rtol=1e-14)


def test_a_fine_icosphere_is_the_analytic_sphere_within_its_sagitta():
    r = 1.3
    v, f = icosphere(5, r)  # 20480 triangles
    c = np.array([0.2, -0.1, 0.3])
    scene = Scene(meshes=(Mesh.from_arrays(v, f, position=tuple(c)),))
    world = world_at(scene, 0.0)
    # the largest angle alpha between a face's plane normal and its corners: every point of the face is
    # at least r cos(alpha) from the centre, so the mesh lies in the shell r - s <= |p - c| <= r, s = r (1 - cos alpha)
    tv = v[f]
    e1, e2 = tv[:, 1] - tv[:, 0], tv[:, 2] - tv[:, 0]
    n = np.cross(e1, e2)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    cos_alpha = np.min(np.abs(np.einsum("ij,ikj->ik", n, tv)) / r, axis=1).min()
    s = r * (1.0 - cos_alpha)
    assert 1e-5 < s < 1e-3
    o = np.array([0.0, 0.0, 5.0])
    u = np.linspace(-1.0, 1.0, 51)
    target = c + r * np.stack(np.meshgrid(u, u), -1).reshape(-1, 2) @ np.array([[1.0, 0, 0], [0, 1.0, 0]])
    b = rays_at(world, o, target - o)
    ids, t = closest_hit(world, b)
    near, _ = sph_intersect(b.origin, b.direction, c, r)
    impact = np.linalg.norm(np.cross(c - o, b.direction), axis=1)  # distance of the ray from the centre
    hit = ids != NO_PRIMITIVE
    assert (hit[impact < r - s]).all() and not hit[impact > r].any()
    h = surface_at(world, b.take(hit), ids[hit], t[hit])
    radius = np.linalg.norm(h.point - c, axis=1)
    assert (radius >= r - s - 1e-12).all() and (radius <= r + 1e-12).all()
    # t: the ray crosses the shell from |p - c| = r to the mesh, at most sqrt(r^2 - b^2) - sqrt((r - s)^2 - b^2)
    bb = impact[hit]
    gap = np.sqrt(r * r - bb * bb) - np.sqrt(np.maximum((r - s) ** 2 - bb * bb, 0.0))
    dt = t[hit] - near[hit]
    assert (dt >= -1e-12).all() and (dt <= gap + 1e-12).all()
    # the face normal is within alpha of the radial direction of the hit point
    assert (np.einsum("ij,ij->i", h.normal, (h.point - c) / radius[:, None]) >= cos_alpha - 1e-12).all()


def _rz(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])


def test_a_rotated_scaled_box_is_hit_where_the_slab_test_in_its_own_frame_says():
    scale, position = np.array([2.0, 0.5, 1.0]), np.array([1.0, 2.0, 3.0])
    m = _rz(30.0) @ np.diag(scale)  # world = p + M v
    scene = Scene(
        meshes=(
            Mesh.from_arrays(CUBE_V, CUBE_F, scale=tuple(scale), rotation=(0.0, 0.0, 30.0), position=tuple(position)),
        )
    )
    world = world_at(scene, 0.0)
    rng = np.random.default_rng(3)
    o = position + rng.normal(size=(300, 3)) * 0.3 + np.array([0.0, 0.0, 6.0])
    d = position + rng.uniform(-0.8, 0.8, size=(300, 3)) @ m.T - o  # toward points inside the box
    b = Batch.primary(o, d / np.linalg.norm(d, axis=1, keepdims=True))
    ids, t = closest_hit(world, b)
    # the same line in model space, o' + t d' with the same t: slabs of [-1, 1]^3
    inv = np.linalg.inv(m)
    om, dm = (b.origin - position) @ inv.T, b.direction @ inv.T
    with np.errstate(divide="ignore"):
        t0, t1 = (-1.0 - om) / dm, (1.0 - om) / dm
    entry = np.minimum(t0, t1).max(axis=1)
    assert (entry < np.maximum(t0, t1).min(axis=1)).all() and (ids != NO_PRIMITIVE).all()
    np.testing.assert_allclose(t, entry, rtol=1e-12)
    # the outward normal of the entered face: M^-T e_axis, normalised
    axis = np.argmax(np.minimum(t0, t1), axis=1)
    e = np.zeros((300, 3))
    e[np.arange(300), axis] = -np.sign(dm[np.arange(300), axis])
    n = e @ inv
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    h = surface_at(world, b, ids, t)
    np.testing.assert_allclose(h.normal, n, atol=1e-12)
    assert (h.d_dot_n < 0.0).all()


@pytest.mark.parametrize("where,size", [((0.0, 0.0, 0.0), 1.0), ((1e5, -3e4, 2e5), 1e-3), ((-7.0, 4e3, 1.0), 1e3)])
def test_an_open_opaque_quad_is_two_sided_and_never_shadows_itself(where, size):
    # a quad in z = 0 with normal +z, seen and lit from -z: Lambert with the flipped normal, T = 1 exactly
    p0, k = np.array(where), size
    quad = Mesh.from_arrays([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], [[0, 1, 2], [0, 2, 3]],
                            scale=k, position=where, color=(0.9, 0.6, 0.3))  # fmt: skip
    light = p0 + k * np.array([0.4, -0.3, -2.0])
    rho, ambient = np.array([0.9, 0.6, 0.3]), 0.05
    scene = Scene(
        render=Render(ambient=ambient), sky=Sky(zenith=SKY, horizon=SKY), lights=(Light(tuple(light)),), meshes=(quad,)
    )
    rng = np.random.default_rng(11)
    targets = p0 + k * np.column_stack([rng.uniform(-0.9, 0.9, (64, 2)), np.zeros(64)])
    for side in (-1.0, 1.0):
        o = p0 + k * np.array([0.2, 0.1, 3.0 * side])
        radiance = trace_rays(scene, o, targets - o)
        omega = light - targets
        omega /= np.linalg.norm(omega, axis=1, keepdims=True)
        lit = -omega[:, 2] if side < 0 else np.zeros(64)  # the light is on the -z side only
        expected = rho * (ambient + np.maximum(lit, 0.0)[:, None])
        # a hit point far from the origin is rounded by ~|p0| eps, which tilts omega by that over the quad's size k
        rtol = max(1e-12, 100.0 * 2.0**-53 * np.abs(p0).max() / k)
        np.testing.assert_allclose(radiance, expected, rtol=rtol)  # self-shadowing would give rho * ambient


def _two_meshes() -> Scene:
    v, f = icosphere(2, 0.6)
    return Scene(
        camera=Camera(position=(0.0, 0.5, 5.0), fov=45.0),
        render=Render(width=24, height=18, max_bounces=4, ambient=0.05),
        sky=Sky(zenith=SKY, horizon=(0.8, 0.8, 0.9)),
        spheres=(Sphere((-1.5, 0.0, 0.0), 0.5),),
        planes=(Plane((0.0, -1.0, 0.0), (0.0, 1.0, 0.0)),),
        lights=(Light((2.0, 4.0, 3.0)),),
        meshes=(
            Mesh.from_arrays(CUBE_V, CUBE_F, scale=0.3, position=(2.0, 0.0, 0.0)),
            Mesh.from_arrays(v, f, transparency=0.9, ior=1.5, absorption=0.4, smooth=True),
        ),  # fmt: skip
    )


def test_the_inspector_on_a_glass_mesh_pixel_names_it_and_its_terms_are_the_references():
    scene = _two_meshes()
    image = render_reference(scene)
    tree = inspect_scene(scene, 12, 9)
    doc = tree.to_dict()
    hit = doc["root"]["hit"]
    assert hit["object"] == "mesh[1]" and set(hit) - {"triangle"} == set(_sphere_hit_keys(scene))
    np.testing.assert_allclose(doc["radiance"], image[9, 12], rtol=0, atol=1e-12)
    total = sum(np.array(node.contribution) for node in tree.root.walk())
    np.testing.assert_allclose(total, doc["radiance"], rtol=0, atol=1e-12)
    assert len(tree.root.walk()) > 3  # refracted through the glass, reflected off it
    # the triangle index: the primary ray's hit lies in that triangle of mesh 1's world faces
    mesh = scene.meshes[1]
    corners = mesh.world_vertices()[mesh.world_faces()[hit["triangle"]]]
    o, d = np.array(doc["root"]["origin"]), np.array(doc["root"]["direction"])
    t, bary = tri_intersect(o, tri_ray(d), *corners)
    assert float(t) == hit["t"] and (bary[:3] >= 0.0).all()
    # its terms from the reference's functions called directly
    world = world_at(scene, 0.0)
    b = Batch.primary(o[None], d[None])
    ids, tt = closest_hit(world, b)
    h = surface_at(world, b, ids, tt)
    assert hit["point"] == list(h.point[0]) and hit["normal"] == list(h.normal[0])
    assert hit["fresnel"] == float(fr_dielectric(-h.d_dot_n, h.ior)[0])
    w = branch_weights(h, h.d_dot_n)
    assert (hit["w_local"], hit["w_reflect"], hit["w_refract"]) == tuple(float(x[0]) for x in w)
    assert hit["inside"] is False and hit["n2"] == 1.5


def _sphere_hit_keys(scene: Scene) -> dict:
    for x in range(scene.render.width):
        node = inspect_scene(dataclasses.replace(scene, meshes=()), x, 9).root
        if node.hit is not None and node.hit.object.startswith("sphere"):
            return node.hit.to_dict()
    raise AssertionError("no sphere pixel")


def test_picking_selects_the_mesh_under_the_cursor_as_the_reference_sees_it():
    scene = _two_meshes()
    ids = closest_hit(
        world_at(scene, 0.0), rays_at(None, np.array(scene.camera.position), primary_rays(scene.camera, 24, 18))
    )[0]
    base = len(scene.spheres) + len(scene.planes)
    face_mesh = world_at(scene, 0.0).mesh.mesh.face_mesh
    kinds = set()
    for y in range(18):
        for x in range(24):
            prim = int(ids[y * 24 + x])
            expected = (
                None
                if prim < 0
                else ("sphere", prim)
                if prim < 1
                else ("plane", 0)
                if prim < base
                else ("mesh", int(face_mesh[prim - base]))
            )
            assert pick(scene, scene.camera, 24, 18, x + 0.5, y + 0.5) == expected
            kinds.add(None if expected is None else expected)
    assert ("mesh", 0) in kinds and ("mesh", 1) in kinds and ("sphere", 0) in kinds


def test_a_panel_edit_of_a_mesh_colour_and_rotation_replays_bit_for_bit(make, tmp_path):  # noqa: F811
    scene = dataclasses.replace(still_scene(), meshes=(Mesh.from_arrays(CUBE_V, CUBE_F, scale=0.3),))
    edits = [["edit", "mesh[0].color", [0.2, 0.4, 0.6]], ["edit", "mesh[0].rotation", [10.0, 45.0, -5.0]],
             ["edit", "mesh[0].transparency", 0.5], ["edit", "mesh[0].scale", [0.3, -0.2, 0.3]]]  # fmt: skip
    script = []
    for i in range(20):
        script.append((0.01, (16, 8), [edits.pop(0)] if i % 4 == 1 and edits else []))
    script += [(0.01, (16, 8), [["press", "escape"], ["release", "escape"]])] * 2
    window = FakeWindow([])
    window.should_close = lambda: window.closed
    record_file = io.StringIO()
    frames = Recorder(PanelFrames(window, script), window.input, record_file, {"width": 16, "height": 8})
    live = make(scene=scene, frames=frames, window=window)
    scenes = []
    step = live.step
    live.step = lambda frame: (step(frame), scenes.append(live.scene))[0]
    live.run()
    path = tmp_path / "r.jsonl"
    path.write_text(record_file.getvalue())
    replay_frames = ReplayFrames(read_record(path))
    replay = make(scene=scene, frames=replay_frames, window=NullWindow(replay_frames.input))
    replay.input = replay_frames.input
    replayed = []
    rstep = replay.step
    replay.step = lambda frame: (rstep(frame), replayed.append(replay.scene))[0]
    replay.run()
    assert replayed == scenes
    final = scenes[-1].meshes[0]
    assert final.color == (0.2, 0.4, 0.6) and final.rotation == (10.0, 45.0, -5.0)
    assert final.transparency == 0.5 and final.scale == (0.3, -0.2, 0.3)  # glass on a closed cube, mirrored
    a = render_reference(dataclasses.replace(scenes[-1], render=Render(width=12, height=8)))
    b = render_reference(dataclasses.replace(replayed[-1], render=Render(width=12, height=8)))
    assert a.tobytes() == b.tobytes()


def test_the_inspector_shows_an_opaque_mesh_seen_from_behind_from_its_outside():
    # two-sided like a plane: no inside, so n1 = 1 and n2 = ior on the side the ray sees (F is 0 anyway)
    tri = Mesh.from_arrays([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]], [[0, 1, 2]], ior=1.5)
    scene = Scene(
        camera=Camera(position=(0.0, 0.0, -3.0), yaw=90.0, pitch=0.0, fov=30.0),  # looks down +z: the back
        render=Render(width=9, height=9, max_bounces=1),
        lights=(Light(position=(0.0, 0.0, -5.0)),),
        meshes=(tri,),
    )
    hit = raytracer.inspect(scene, 4, 4, renderer="reference").to_dict()["root"]["hit"]
    assert hit["object"] == "mesh[0]" and hit["normal"][2] > 0.0, "the face normal points away from the ray"
    assert hit["inside"] is False and (hit["n1"], hit["n2"]) == (1.0, 1.5) and hit["fresnel"] == 0.0
    assert math.isclose(hit["sin2_theta_t"], (1.0 / 1.5) ** 2 * (1.0 - hit["cos_i"] ** 2), rel_tol=1e-12)
