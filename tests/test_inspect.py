"""The ray inspector (raytracer/inspector/, issue #23): one pixel's ray tree against the float64
reference's functions called directly, closed forms and the GPU's image."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import raytracer
from raytracer.core.pruning import prune_weight
from raytracer.core.scene import Camera, Light, Plane, Render, Scene, Sky, Sphere
from raytracer.reference import (
    beer_lambert,
    fr_dielectric,
    fr_schlick,
    local_term,
    pla_intersect,
    reflect,
    refract_dir,
    render_reference,
    sin2_theta_t,
    sph_intersect,
    surface_at,
    trace_rays,
)
from raytracer.reference.query import Batch, shadow_transmittance
from raytracer.reference.world import world_at
from tests.cli_runs import run_cli
from tests.util import assert_one_line_error

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "tests" / "scenes"
F32 = 2.0**-24  # float32 rounding, relative


def _scene(name: str, **overrides) -> Scene:
    return raytracer.load_scene(SCENES / name).with_overrides(**overrides)


def _inspect(scene: Scene, x: int, y: int, **kw) -> raytracer.RayTree:
    return raytracer.inspect(scene, x, y, renderer="reference", **kw)


def _nodes(d: dict) -> list[dict]:
    out = [d]
    for c in d["children"]:
        out.extend(_nodes(c))
    return out


def _pairs(d: dict, parent: dict | None = None) -> list[tuple[dict | None, dict]]:
    out = [(parent, d)]
    for c in d["children"]:
        out.extend(_pairs(c, d))
    return out


# Scenes and pixels that cover every kind of node: glass in and out, TIR, mirrors, checker planes,
# absorbing glass and coloured shadows, the camera inside glass, orbiting lights and the sky.
CASES = [
    ("glass_mixed.toml", [(100, 75), (60, 90), (150, 40)], 0.0),
    ("glass_absorbing.toml", [(100, 75), (40, 100), (160, 110)], 0.0),
    ("glass_shadows.toml", [(100, 120), (30, 130), (170, 110)], 0.0),
    ("tir.toml", [(100, 75), (90, 60), (120, 80)], 0.0),
    ("camera_inside_glass.toml", [(100, 75), (5, 75), (195, 140)], 0.0),
    ("mirror_glossy.toml", [(100, 75), (50, 60)], 0.0),
    ("planes.toml", [(100, 75), (20, 140)], 0.0),
    ("orbit_light.toml", [(100, 100)], 2.25),
    ("sky_follow.toml", [(100, 75), (20, 30)], 2.0),
]


def test_contributions_add_up_to_the_radiance_and_the_reference_pixel():
    for name, pixels, time in CASES:
        scene = _scene(name)
        image = render_reference(scene, time=time)
        image32 = raytracer.render(scene, renderer="reference", time=time)
        for x, y in pixels:
            d = _inspect(scene, x, y, time=time).to_dict()
            total = [math.fsum(n["contribution"][c] for n in _nodes(d["root"])) for c in range(3)]
            assert np.allclose(total, d["radiance"], rtol=1e-12, atol=0.0), (name, x, y)
            assert d["rays"] == len(_nodes(d["root"]))
            assert np.allclose(d["radiance"], image[y, x], rtol=1e-12, atol=1e-300), (name, x, y)
            r32 = np.asarray(image32[y, x], float)
            assert np.all(np.abs(np.asarray(d["radiance"]) - r32) <= F32 * np.abs(r32)), (name, x, y)


def _check_hit(world, scene: Scene, node: dict) -> None:
    """Every term of a hit node recomputed with the reference's functions and the model's formulas."""
    hit = node["hit"]
    o, d = np.array(node["origin"]), np.array(node["direction"])
    kind, index = hit["object"].rstrip("]").split("[")
    index = int(index)
    if kind == "sphere":
        s = scene.spheres[index]
        near, far = sph_intersect(o, d, np.array(s.position), s.radius)
        assert hit["t"] in (float(near), float(far))  # (2)-(4)
        prim, tau, kr, sigma, ior, rho = index, s.transparency, s.reflectivity, s.absorption, s.ior, s.color
    else:
        p = scene.planes[index]
        assert hit["t"] == float(pla_intersect(o, d, np.array(p.position), np.array(p.unit_normal)))  # (7)
        prim, tau, kr, sigma, ior = len(scene.spheres) + index, 0.0, p.reflectivity, (0.0,) * 3, 1.0
        rho = None
    b = Batch(o[None], d[None], np.ones((1, 3)), np.zeros(1, int), 0, np.full(1, -2), np.zeros(1, bool))
    h = surface_at(world, b, np.array([prim]), np.array([hit["t"]]))
    assert hit["point"] == list(h.point[0]) and hit["normal"] == list(h.normal[0])
    assert np.allclose(hit["point"], o + hit["t"] * d, rtol=0, atol=1e-9)  # (1)
    dn = float(np.dot(d, h.normal[0]))
    assert hit["inside"] == (kind == "sphere" and dn > 0.0)
    assert hit["cos_i"] == abs(dn)
    n1, n2 = (1.0, ior) if dn < 0.0 else (ior, 1.0)
    assert (hit["n1"], hit["n2"]) == (n1, n2)
    assert math.isclose(hit["sin2_theta_t"], float(sin2_theta_t(abs(dn), n2 / n1)), rel_tol=1e-15)
    assert math.isclose(hit["sin2_theta_t"], (n1 / n2) ** 2 * (1.0 - dn * dn), rel_tol=1e-12)  # Snell squared
    assert hit["tir"] == (hit["sin2_theta_t"] > 1.0)  # (11)
    if hit["tir"]:
        assert hit["cos_t"] is None and hit["rs"] is None and hit["rp"] is None
    else:
        cos_t = math.sqrt(1.0 - hit["sin2_theta_t"])
        assert math.isclose(hit["cos_t"], cos_t, rel_tol=1e-12)
        ci = abs(dn)
        rs = ((n1 * ci - n2 * cos_t) / (n1 * ci + n2 * cos_t)) ** 2  # (8)
        rp = ((n2 * ci - n1 * cos_t) / (n2 * ci + n1 * cos_t)) ** 2  # (9)
        assert math.isclose(hit["rs"], rs, rel_tol=1e-9, abs_tol=1e-15)
        assert math.isclose(hit["rp"], rp, rel_tol=1e-9, abs_tol=1e-15)
        if tau > 0.0:
            assert math.isclose(hit["fresnel"], (rs + rp) / 2.0, rel_tol=1e-9, abs_tol=1e-15)  # (10)
    assert hit["fresnel"] == (float(fr_dielectric(-dn, ior)) if tau > 0.0 else 0.0)
    k = float(fr_schlick(kr, abs(dn))) if kr > 0.0 else 0.0
    assert hit["schlick"] == k
    f = hit["fresnel"]
    assert hit["w_local"] == (1 - tau) * (1 - k)
    assert hit["w_reflect"] == (1 - tau) * k + tau * f
    assert hit["w_refract"] == tau * (1 - f)
    bl = beer_lambert(np.array(sigma), hit["t"]) if hit["inside"] else np.ones(3)  # (12)
    assert hit["beer_lambert"] == list(bl)
    local = hit["local"]
    if not world.stochastic:
        assert local["value"] == list(local_term(world, h)[0])
    color = np.array(rho) if rho is not None else h.color[0]
    n_f = h.normal[0] if dn < 0.0 else -h.normal[0]
    assert np.allclose(local["ambient"], color * np.array(scene.render.ambient), rtol=1e-15, atol=0)
    parts = np.array(local["ambient"]) + sum((np.array(lt["term"]) for lt in local["lights"]), np.zeros(3))
    if not world.indirect:
        assert np.allclose(parts, local["value"], rtol=1e-12, atol=1e-300)
    for lt, pos, light in zip(local["lights"], world.light_pos, scene.lights, strict=True):
        if light.radius > 0.0:
            continue  # its point is a random one on the disc
        to = pos - h.point[0]
        omega = to / np.linalg.norm(to)
        assert math.isclose(lt["n_dot_l"], float(np.dot(n_f, omega)), rel_tol=1e-12, abs_tol=1e-15)
        inward = np.array([np.dot(h.normal[0], omega) < 0.0])
        trans = shadow_transmittance(
            world, h.point, omega[None], np.array([np.linalg.norm(to)]), np.array([prim]), inward
        )[0]
        if lt["n_dot_l"] <= 0.0:  # not traced by the model: the term is 0, T is the segment's all the same
            assert lt["term"] == [0.0, 0.0, 0.0] and np.array_equal(lt["transmittance"], trans)
            continue
        assert np.allclose(lt["transmittance"], trans, rtol=1e-12, atol=1e-300)
        expected = color * trans * np.array(light.color) * lt["n_dot_l"]
        assert np.allclose(lt["term"], expected, rtol=1e-12, atol=1e-300)
    w = np.array(node["weight"])
    if not world.indirect:
        shown = w * bl * hit["w_local"] * np.array(local["value"])
        assert np.allclose(node["contribution"], shown, rtol=1e-12, atol=1e-300)
    for child in node["children"]:
        cd = np.array(child["direction"])
        assert child["origin"] == hit["point"]
        if child["kind"] == "reflected":
            assert np.allclose(cd, reflect(d, h.normal[0]), rtol=0, atol=1e-15)
            assert np.allclose(child["weight"], w * bl * hit["w_reflect"], rtol=1e-15, atol=0)
        elif child["kind"] == "refracted":
            ok, wt = refract_dir(-d[None], h.normal, np.array([ior]))
            assert ok[0] and not hit["tir"]
            assert np.allclose(cd, wt[0], rtol=0, atol=1e-15)
            assert np.allclose(child["weight"], w * bl * hit["w_refract"], rtol=1e-15, atol=0)
    kinds = [c["kind"] for c in node["children"]]
    if hit["tir"]:
        assert "refracted" not in kinds  # no transmitted ray past the critical angle


def test_every_term_equals_the_reference_functions_called_directly():
    checked = 0
    for name, pixels, time in CASES:
        scene = _scene(name)
        world = world_at(scene, time)
        for x, y in pixels:
            for node in _nodes(_inspect(scene, x, y, time=time).to_dict()["root"]):
                if node["hit"] is None:
                    expected = raytracer.reference.sky(np.array([node["direction"]]), world.sky)[0]
                    assert node["sky"] == list(expected)
                    assert node["contribution"] == list(np.array(node["weight"]) * expected)
                else:
                    assert node["sky"] is None
                    _check_hit(world, scene, node)
                    checked += 1
    assert checked > 100


def test_primary_ray_is_the_pixel_centre_ray_of_the_model():
    scene = _scene("glass_mixed.toml")
    cam, w, h = scene.camera, scene.render.width, scene.render.height
    x, y = 37, 111
    d = _inspect(scene, x, y).to_dict()["root"]
    yaw, pitch = math.radians(cam.yaw), math.radians(cam.pitch)
    f = np.array([math.cos(yaw) * math.cos(pitch), math.sin(pitch), math.sin(yaw) * math.cos(pitch)])
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    focal = math.tan(math.radians(cam.fov) / 2)
    px = (2 * (x + 0.5) / w - 1) * (w / h) * focal
    py = (1 - 2 * (y + 0.5) / h) * focal
    ray = f + px * r + py * u
    assert d["kind"] == "primary" and d["depth"] == 0 and d["weight"] == [1.0, 1.0, 1.0]
    assert np.allclose(d["direction"], ray / np.linalg.norm(ray), rtol=0, atol=1e-15)
    assert d["origin"] == list(cam.position)


def _glass_ball_camera_near_wall(ior: float = 1.5) -> Scene:
    """Camera 1.4 from the centre of a radius-1.5 glass ball, looking along its wall: the primary ray
    meets the wall from inside at cos = sqrt(1.5^2 - 1.4^2)/1.5, far past the critical angle."""
    return Scene(
        camera=Camera(position=(1.4, 0.0, 0.0), yaw=-90.0, pitch=0.0, fov=120.0),  # wide: some rays point inward
        render=Render(width=41, height=41, max_bounces=4, ambient=(0.1, 0.1, 0.1)),
        spheres=(Sphere(position=(0.0, 0.0, 0.0), radius=1.5, transparency=1.0, ior=ior, absorption=(0.1, 0.2, 0.3)),),
        planes=(Plane(position=(0.0, -3.0, 0.0)),),
        lights=(Light(position=(0.0, 5.0, 0.0)),),
    )


def test_tir_is_flagged_exactly_past_the_critical_angle_with_the_camera_inside_glass():
    scene = _glass_ball_camera_near_wall()
    root = _inspect(scene, 20, 20).to_dict()["root"]
    hit = root["hit"]
    cos_i = math.sqrt(1.5**2 - 1.4**2) / 1.5  # the wall at z = -sqrt(R^2 - 1.4^2)
    assert hit["inside"] and hit["object"] == "sphere[0]"
    assert math.isclose(hit["cos_i"], cos_i, rel_tol=1e-12)
    assert (hit["n1"], hit["n2"]) == (1.5, 1.0)
    assert math.isclose(hit["sin2_theta_t"], 1.5**2 * (1 - cos_i**2), rel_tol=1e-12)  # > 1
    assert hit["tir"] and hit["fresnel"] == 1.0 and hit["cos_t"] is None
    assert [c["kind"] for c in root["children"]] == ["reflected"]
    assert root["children"][0]["weight"] == hit["beer_lambert"]  # all of it is reflected (w_reflect = 1)
    # Over the whole image and every depth: the flag is exactly sin^2 t > 1, and both occur.
    flags = set()
    for x in range(0, 41, 4):
        for y in range(0, 41, 4):
            for node in _nodes(_inspect(scene, x, y).to_dict()["root"]):
                if node["hit"] is not None and node["hit"]["object"] == "sphere[0]":
                    h = node["hit"]
                    assert h["tir"] == (h["sin2_theta_t"] > 1.0)
                    flags.add(h["tir"])
    assert flags == {True, False}
    # tir.toml: the dense glass ball with the mirror inside
    tir = _scene("tir.toml")
    seen = set()
    for x, y in [(100, 75), (90, 60), (120, 80), (70, 70), (130, 60)]:
        for node in _nodes(_inspect(tir, x, y).to_dict()["root"]):
            if node["hit"] is not None:
                assert node["hit"]["tir"] == (node["hit"]["sin2_theta_t"] > 1.0)
                seen.add(node["hit"]["tir"])
    assert seen == {True, False}


def test_furnace_clear_glass_in_a_uniform_sky_gives_the_sky():
    sky = (0.6, 0.7, 0.8)
    scene = Scene(
        camera=Camera(position=(0.0, 0.0, 4.0), fov=40.0),
        render=Render(width=31, height=31, max_bounces=32, ambient=(0.0, 0.0, 0.0)),
        sky=Sky(zenith=sky, horizon=sky),
        spheres=(Sphere(position=(0.0, 0.0, 0.0), radius=1.0, transparency=1.0, ior=1.5),),
    )
    threshold = prune_weight(scene, True)
    pruned_seen = set()
    for x, y in [(15, 15), (10, 12), (19, 21), (8, 15)]:
        tree = _inspect(scene, x, y)
        d = tree.to_dict()
        assert d["root"]["hit"] is not None  # the ray goes through the ball
        assert np.allclose(d["radiance"], sky, rtol=1e-12, atol=0)
        leaves = [n for n in _nodes(d["root"]) if not n["children"]]
        assert all(n["hit"] is None or n["depth"] == 32 for n in leaves)  # the sky, or the depth cut
        for parent, node in _pairs(d["root"]):
            want = False if parent is None else parent["gpu_pruned"] or max(node["weight"]) < threshold
            assert node["gpu_pruned"] == want
            pruned_seen.add(node["gpu_pruned"])
    assert pruned_seen == {True, False}  # the unpruned tree goes deeper than the GPU's


def test_a_pixel_on_a_shadow_boundary_lists_the_blocking_spheres_transmittance():
    tau, sigma, radius, centre = 0.5, np.array([0.2, 0.4, 0.8]), 1.0, np.array([0.0, 2.0, 0.0])
    light = np.array([10.0, 6.0, 0.0])  # the shadow falls around x = -5, out of the sphere's way
    scene = Scene(
        camera=Camera(position=(-5.0, 8.0, 0.0), yaw=-90.0, pitch=-89.0, fov=60.0),
        render=Render(width=81, height=81, max_bounces=0, ambient=(0.0, 0.0, 0.0)),
        spheres=(Sphere(position=tuple(centre), radius=radius, transparency=tau, absorption=tuple(sigma)),),
        planes=(Plane(position=(0.0, 0.0, 0.0)),),
        lights=(Light(position=tuple(light)),),
    )
    row = 40
    trans = []
    for x in range(81):
        root = _inspect(scene, x, row).to_dict()["root"]
        if root["hit"]["object"] != "plane[0]":
            trans.append(None)
            continue
        (lt,) = root["hit"]["local"]["lights"]
        trans.append((np.array(root["hit"]["point"]), np.array(lt["transmittance"])))
    lit = [t is not None and bool((t[1] == 1.0).all()) for t in trans]
    shadowed = [t is not None and bool((t[1] < 1.0).all()) for t in trans]
    edges = [(x, x + 1) for x in range(80) if lit[x] and shadowed[x + 1]]
    edges += [(x + 1, x) for x in range(80) if shadowed[x] and lit[x + 1]]
    assert edges, "no shadow boundary on the row"
    x_lit, x_in = edges[0]
    point, t_in = trans[x_in]
    # closed form: the segment point -> light crosses the sphere along a chord 2 sqrt(R^2 - dist^2)
    axis = (light - point) / np.linalg.norm(light - point)
    f = point - centre
    dist2 = float(np.dot(f, f) - np.dot(f, axis) ** 2)
    chord = 2.0 * math.sqrt(radius**2 - dist2)
    assert chord < radius  # on the boundary: a short chord near the sphere's rim
    assert np.allclose(t_in, tau * np.exp(-sigma * chord), rtol=1e-9, atol=0)
    assert (trans[x_lit][1] == 1.0).all()


def _soft_indirect_scene() -> Scene:
    scene = _scene("glass_shadows.toml", width=60, height=45, max_bounces=3)
    lights = tuple(dataclasses.replace(light, radius=0.4) for light in scene.lights)
    return dataclasses.replace(scene, lights=lights, render=dataclasses.replace(scene.render, indirect=True))


def test_monte_carlo_trees_use_sample_zeros_random_numbers_and_say_so():
    scene = _soft_indirect_scene()
    world = world_at(scene, 0.0)
    kinds = set()
    for x, y in [(20, 20), (10, 15), (25, 25), (40, 20), (30, 30)]:  # glass and floor
        tree = _inspect(scene, x, y)
        d = tree.to_dict()
        root = d["root"]
        alone = trace_rays(scene, np.array(root["origin"]), np.array(root["direction"]))[0]
        assert np.allclose(d["radiance"], alone, rtol=1e-12, atol=1e-300)  # the reference's own draws
        total = [math.fsum(n["contribution"][c] for n in _nodes(d["root"])) for c in range(3)]
        assert np.allclose(total, d["radiance"], rtol=1e-12, atol=0.0)
        assert tree.monte_carlo and "Monte Carlo" in str(tree) and "sample 0" in str(tree)
        for node in _nodes(d["root"]):
            kinds.add(node["kind"])
            if node["kind"] == "indirect":
                assert node["children"] == []
            if node["hit"] is not None:
                _check_hit(world, scene, node)
    assert "indirect" in kinds
    # a deterministic tree says nothing about random numbers
    assert not _inspect(_scene("glass_mixed.toml"), 100, 75).monte_carlo
    assert "Monte Carlo" not in str(_inspect(_scene("glass_mixed.toml"), 100, 75))


def test_indirect_nodes_appear_only_with_indirect_light():
    plain = _scene("glass_shadows.toml", width=60, height=45)
    for node in _nodes(_inspect(plain, 30, 30).to_dict()["root"]):
        assert node["kind"] != "indirect"


def test_json_document_has_the_fixed_format():
    d = _inspect(_scene("glass_mixed.toml"), 100, 75).to_dict()
    assert list(d) == ["format", "version", "pixel", "size", "time", "radiance", "gpu_radiance", "rays", "root"]
    assert (d["format"], d["version"], d["pixel"], d["size"], d["gpu_radiance"]) == (
        "raytracer-inspect",
        1,
        [100, 75],
        [200, 150],
        None,
    )
    node_keys = ["kind", "depth", "origin", "direction", "weight", "gpu_pruned", "sky", "hit", "contribution"]
    hit_keys = "object t point normal inside cos_i n1 n2 sin2_theta_t tir cos_t rs rp fresnel schlick beer_lambert"
    hit_keys += " w_local w_reflect w_refract local"
    for node in _nodes(d["root"]):
        assert list(node) == [*node_keys, "children"]
        assert node["kind"] in ("primary", "reflected", "refracted", "indirect")
        if node["hit"] is not None:
            assert list(node["hit"]) == hit_keys.split()
            assert list(node["hit"]["local"]) == ["ambient", "value", "lights"]
            for lt in node["hit"]["local"]["lights"]:
                assert list(lt) == ["light", "n_dot_l", "transmittance", "term"]
    json.dumps(d, allow_nan=False)


def test_a_pixel_outside_the_image_is_a_user_error():
    scene = _scene("glass_mixed.toml")
    for x, y in [(200, 0), (0, 150), (-1, 3), (3, -1)]:
        with pytest.raises(raytracer.UserError, match="outside the 200x150 image"):
            _inspect(scene, x, y)
    with pytest.raises(raytracer.UserError):
        _inspect(scene, 1.5, 2)
    with pytest.raises(raytracer.UserError, match="renderer"):
        raytracer.inspect(scene, 1, 2, renderer="cpu")


def test_cli_prints_the_text_and_writes_the_json_of_the_api(tmp_path):
    scene_file = str(SCENES / "orbit_light.toml")
    flags = ["--scene", scene_file, "--width", "64", "--height", "48", "--time", "1.5", "--max-bounces", "3"]
    flags += ["--camera-position=0.5,1.2,5", "--yaw", "-95", "--pitch", "-3", "--renderer", "reference"]
    camera = Camera(position=(0.5, 1.2, 5.0), yaw=-95.0, pitch=-3.0, fov=raytracer.load_scene(scene_file).camera.fov)
    tree = _inspect(
        raytracer.load_scene(scene_file), 20, 30, width=64, height=48, time=1.5, max_bounces=3, camera=camera
    )
    text = run_cli(*flags, "--inspect", "20,30")
    assert text.returncode == 0, text.stderr
    assert text.stdout == str(tree) + "\n"
    out = tmp_path / "tree.json"
    r = run_cli(*flags, "--inspect", "20,30", "--json", str(out))
    assert r.returncode == 0, r.stderr
    assert json.loads(out.read_text()) == tree.to_dict()


def test_cli_rejects_bad_pixels_and_flags_in_one_line():
    scene = str(SCENES / "glass_mixed.toml")
    assert_one_line_error(run_cli("--scene", scene, "--inspect", "200,10", "--renderer", "reference"), 2, "outside")
    assert_one_line_error(run_cli("--scene", scene, "--inspect", "10"), 2, "--inspect")
    assert_one_line_error(run_cli("--scene", scene, "--json", "x.json"), 2, "--json", "--inspect")
    assert_one_line_error(run_cli("--scene", scene, "--inspect", "1,1", "--output", "x.png"), 2, "--output")
    assert_one_line_error(run_cli("--scene", scene, "--inspect", "1,1", "--spp", "4"), 2, "--spp")
    assert_one_line_error(run_cli("--scene", scene, "--inspect", "1,1", "--json", "x.txt"), 2, "--json")
    for flag in (["--light-motion", "bands"], ["--no-reload"], ["--headless"]):  # no window, no frame: refused
        assert_one_line_error(run_cli("--scene", scene, "--inspect", "1,1", *flag), 2, flag[0])


def _stable(scene: Scene, x: int, y: int, value: np.ndarray) -> bool:
    """docs/accuracy.md's jitter test: the reference barely moves with the camera nudged (no discontinuity)."""
    cam = scene.camera
    for dp, dyaw in [((1e-6, 1e-6, 1e-6), 1e-5), ((-1e-6, 1e-6, -1e-6), -1e-5)]:
        moved = Camera(tuple(np.add(cam.position, dp)), cam.yaw + dyaw, cam.pitch + dyaw, cam.fov)
        other = np.array(_inspect(scene, x, y, camera=moved).radiance)
        if np.abs(other - value).max() > 2e-3:
            return False
    return True


@pytest.mark.gl
def test_gpu_radiance_is_the_gpu_pixel_within_the_accuracy_bounds(gl):
    checked = 0
    for name, pixels, time in CASES[:4]:
        scene = _scene(name)
        gpu = raytracer.render(scene, time=time)
        x, y = pixels[0]
        assert raytracer.inspect(scene, x, y, time=time).gpu_radiance == tuple(float(c) for c in gpu[y, x])
        for x in range(8, 200, 24):
            for y in range(6, 150, 24):
                reference = np.array(_inspect(scene, x, y, time=time).radiance)
                if _stable(scene, x, y, reference):
                    assert np.abs(gpu[y, x] - reference).max() <= 2e-3, (name, x, y)  # the p99 bound, per pixel
                    checked += 1
    assert checked >= 100


def test_overlay_projection_inverts_the_pixel_ray_and_the_geometry_follows_the_tree():
    from raytracer.app.inspection import overlay_geometry, project, shadow_kind
    from raytracer.app.picking import pixel_ray

    scene = _scene("glass_shadows.toml")
    cam, (w, h) = scene.camera, (scene.render.width, scene.render.height)
    for x, y in [(0, 0), (199, 149), (57, 101)]:
        point = np.array(cam.position) + 7.5 * pixel_ray(cam, w, h, x, y)  # eq. (1) through the pixel centre
        assert np.allclose(project(cam, w, h, point), (x + 0.5, y + 0.5), rtol=0, atol=1e-9)
    assert project(cam, w, h, np.array(cam.position) - 3.0 * pixel_ray(cam, w, h, 10, 10)) is None  # behind
    tree = _inspect(scene, 100, 120)
    segments, points = overlay_geometry(tree)
    nodes = tree.root.walk()
    assert len(points) == sum(n.hit is not None for n in nodes)
    lights = [lt for n in nodes if n.hit is not None for lt in n.hit.local.lights if lt.n_dot_l > 0.0]
    assert len(segments) == len(nodes) + len(lights)
    assert [s.kind for s in segments if s.kind in ("primary", "reflected", "refracted")] == [n.kind for n in nodes]
    assert (shadow_kind((1.0, 1.0, 1.0)), shadow_kind((0.0, 0.0, 0.0)), shadow_kind((0.5, 1.0, 1.0))) == (
        "unblocked",
        "blocked",
        "attenuated",
    )


def test_inspect_events_are_checked_and_applied_at_the_hosts_camera_and_time():
    from types import SimpleNamespace

    from raytracer.app.inspection import Inspection, check_inspect_event
    from raytracer.core.fly_camera import FlyCamera

    assert check_inspect_event(["inspect", 3, 4, 10, 10]) is None
    assert check_inspect_event(["inspect_clear"]) is None
    for bad in (["inspect", 10, 4, 10, 10], ["inspect", 1.5, 4, 10, 10], ["inspect", 1, 2], ["inspect_clear", 1]):
        assert check_inspect_event(bad) is not None, bad
    scene = _scene("orbit_light.toml")
    camera = FlyCamera.from_scene(Camera(position=(0.3, 1.1, 4.0), yaw=-93.0, pitch=-5.0, fov=scene.camera.fov))
    host = SimpleNamespace(scene=scene, camera=camera, light_time=1.75, progressive=None)
    inspection = Inspection()
    inspection.apply(host, ["inspect", 40, 30, 64, 48])
    want = _inspect(
        scene, 40, 30, width=64, height=48, time=1.75, camera=Camera((0.3, 1.1, 4.0), -93.0, -5.0, scene.camera.fov)
    )
    assert inspection.tree.to_dict() == want.to_dict() and inspection.log_field() == [40, 30]
    inspection.apply(host, ["inspect_clear"])
    assert inspection.tree is None and inspection.geometry is None and inspection.log_field() is None


def test_clear_removes_the_tree_and_the_overlay_geometry():
    from types import SimpleNamespace

    from raytracer.app.inspection import Inspection
    from raytracer.core.fly_camera import FlyCamera

    scene = raytracer.load_scene(ROOT / "tests" / "scenes" / "glass_clear.toml")
    host = SimpleNamespace(scene=scene, camera=FlyCamera.from_scene(scene.camera), light_time=0.0)
    inspection = Inspection()
    w, h = 40, 30
    inspection.apply(host, ["inspect", w // 2, h // 2, w, h])
    assert inspection.tree is not None and inspection.geometry is not None
    assert inspection.log_field() == [w // 2, h // 2]
    shown = inspection.serial
    inspection.apply(host, ["inspect_clear"])
    assert inspection.tree is None and inspection.geometry is None and inspection.log_field() is None
    assert inspection.serial == shown + 1, "the overlay sees a new state and uploads nothing"
