"""Screen tiles (raytracer/gpu/tiles.py): a tile's class must test every primitive its pixels' primary
rays and plane reflections can hit, and be FULL where the tree can go deeper, checked against float64 ray
casting written from docs/model.md's camera; and drawing each class with its own tracer must leave every
image bit for bit as the full tracer alone draws it."""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pytest

from raytracer.core.fly_camera import FlyCamera
from raytracer.core.loader import load_scene
from raytracer.core.scene import Camera
from raytracer.gpu.scene_upload import SceneArrays
from raytracer.gpu.tiles import FULL, SKY, TILE, ScreenTiles, clip_rows, screen_tiles
from raytracer.tools import bench_scenes as bs

ROOT = Path(__file__).resolve().parent.parent
SCENES = sorted((ROOT / "tests" / "scenes").glob("*.toml")) + [ROOT / "scenes" / "default.toml"]


def tiles_of(scene, camera: FlyCamera, width: int, height: int) -> ScreenTiles:
    return screen_tiles(
        scene, SceneArrays.of(scene), camera.position, camera.basis(), camera.tan_half_fov, width, height
    )


def pixel_hits(scene, camera: FlyCamera, width: int, height: int) -> np.ndarray:
    """(H, W) bool in GL rows (0 = bottom): whether a ray through the pixel's centre or any of its
    four corners (the extremes of jitter) hits a sphere or a plane at t > 0, in float64."""
    y, p = np.radians(camera.yaw), np.radians(camera.pitch)
    f = np.array([np.cos(y) * np.cos(p), np.sin(p), np.sin(y) * np.cos(p)])
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    t = np.tan(np.radians(camera.fov) / 2)
    hit = np.zeros((height, width), dtype=bool)
    for ox, oy in ((0.5, 0.5), (0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)):
        x = (2 * (np.arange(width) + ox) / width - 1) * (width / height) * t
        yy = (2 * (np.arange(height) + oy) / height - 1) * t  # GL row j from the bottom
        d = f + x[None, :, None] * r + yy[:, None, None] * u
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        o = camera.position
        for s in scene.spheres:
            fo = o - np.asarray(s.position)
            b = d @ fo
            disc = s.radius**2 - np.sum((fo - b[..., None] * d) ** 2, axis=-1)
            far = -b + np.sqrt(np.maximum(disc, 0.0))
            hit |= (disc >= 0.0) & (far > 0.0)
        for pl in scene.planes:
            n = np.asarray(pl.unit_normal)
            with np.errstate(divide="ignore"):  # a ray along the plane: t = +-inf, no hit
                tp = -(n @ (o - np.asarray(pl.position))) / (d @ n)
            hit |= tp > 0.0
    return hit


def as_tiles(pixels: np.ndarray, tile: int = TILE) -> np.ndarray:
    h, w = pixels.shape
    pad = np.zeros((-(-h // tile) * tile, -(-w // tile) * tile), dtype=bool)
    pad[:h, :w] = pixels
    return pad.reshape(pad.shape[0] // tile, tile, pad.shape[1] // tile, tile).any(axis=(1, 3))


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_no_pixel_that_hits_lies_in_a_sky_tile(path):
    scene = load_scene(path)
    cam = FlyCamera.from_scene(scene.camera)
    w, h = 173, 97  # tiles cut at the right and top edges
    need = as_tiles(pixel_hits(scene, cam, w, h))
    tiles = tiles_of(scene, cam, w, h)
    assert not np.any(need & ~tiles.hit), "a tile called sky holds a pixel that hits something"


def test_random_views_and_spheres_are_conservative():
    rng = np.random.default_rng(7)
    base = bs.default_scene()
    for _ in range(40):
        spheres = tuple(
            replace(
                base.spheres[0],
                position=tuple(rng.normal(0.0, 4.0, 3)),
                radius=float(np.exp(rng.uniform(np.log(0.01), np.log(3.0)))),
            )
            for _ in range(int(rng.integers(1, 6)))
        )
        scene = replace(base, spheres=spheres, planes=base.planes if rng.random() < 0.5 else ())
        cam = FlyCamera(rng.normal(0.0, 3.0, 3), float(rng.uniform(-180, 180)), 0.0, float(rng.uniform(20, 100)))
        cam.rotate(0.0, float(rng.uniform(-89, 89)))
        need = as_tiles(pixel_hits(scene, cam, 120, 90))
        assert not np.any(need & ~tiles_of(scene, cam, 120, 90).hit)


def test_a_sphere_smaller_than_a_pixel_keeps_its_tile():
    """Its rays pass between the corner samples above, so its tile comes from the closed form:
    the sphere straight ahead projects onto the image centre."""
    base = bs.default_scene()
    scene = replace(base, spheres=(replace(base.spheres[0], position=(0.0, 0.0, -50.0), radius=0.004),), planes=())
    cam = FlyCamera(np.zeros(3), -90.0, 0.0, 60.0)
    tiles = tiles_of(scene, cam, 160, 96)
    assert tiles.hit[96 // 2 // TILE, 160 // 2 // TILE]
    assert tiles.hit.sum() <= 4  # the centre lies on tile corners: at most the four around it


def test_views_that_see_all_or_nothing():
    base = bs.default_scene()
    up = FlyCamera(np.array([0.0, 1.6, 6.0]), -90.0, 0.0, 60.0)
    up.rotate(0.0, 89.0)  # above every sphere and the ground: only sky
    assert not tiles_of(base, up, 64, 48).hit.any()
    inside = FlyCamera(np.array(base.spheres[0].position), -90.0, 0.0, 60.0)  # inside the red sphere
    assert tiles_of(base, inside, 64, 48).hit.all()
    on_plane = FlyCamera(np.array([0.0, 0.0, 6.0]), -90.0, 0.0, 60.0)  # eye in the ground plane
    assert tiles_of(replace(base, spheres=()), on_plane, 64, 48).hit.all()
    behind = replace(base, spheres=(replace(base.spheres[0], position=(0.0, 1.6, 9.0)),), planes=())
    assert not tiles_of(behind, FlyCamera.from_scene(base.camera), 64, 48).hit.any()  # wholly behind the eye


def test_the_default_view_has_sky_tiles_to_skip():
    scene = bs.default_scene()
    cam = FlyCamera.from_scene(scene.camera)
    tiles = tiles_of(scene, cam, 1200, 800)
    exact = as_tiles(pixel_hits(scene, cam, 1200, 800))
    assert tiles.sky_fraction > 0.3
    assert tiles.hit.mean() - exact.mean() < 0.03  # conservative, but not by much


def test_rects_cover_each_tile_of_its_class_once():
    rng = np.random.default_rng(3)
    index = rng.integers(0, 3, (7, 9))
    tiles = ScreenTiles(9 * TILE - 5, 7 * TILE - 3, index, (FULL, SKY, FULL.union(SKY)))
    for k, (_, rects) in enumerate(tiles.rects()):
        cover = np.zeros((tiles.height, tiles.width), dtype=int)
        for x, y, w, h in rects:
            cover[y : y + h, x : x + w] += 1
        want = np.repeat(np.repeat(index == k, TILE, 0), TILE, 1)[: tiles.height, : tiles.width]
        np.testing.assert_array_equal(cover, want.astype(int))
    assert clip_rows([(0, 0, 10, 20)], [(5, 8), (15, 30)]) == [(0, 5, 10, 3), (0, 15, 10, 5)]


def _rays(camera: FlyCamera, width: int, height: int):
    """Unit directions (H, W, 3), GL rows, through the pixel centre and each corner in turn."""
    y, p = np.radians(camera.yaw), np.radians(camera.pitch)
    f = np.array([np.cos(y) * np.cos(p), np.sin(p), np.sin(y) * np.cos(p)])
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    t = np.tan(np.radians(camera.fov) / 2)
    for ox, oy in ((0.5, 0.5), (0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)):
        x = (2 * (np.arange(width) + ox) / width - 1) * (width / height) * t
        yy = (2 * (np.arange(height) + oy) / height - 1) * t
        d = f + x[None, :, None] * r + yy[:, None, None] * u
        yield d / np.linalg.norm(d, axis=-1, keepdims=True)


def _hits(scene, o, d, skip_plane=-1):
    """Per primitive (spheres, then planes) the t > 0 of the ray o + t d, inf where it misses."""
    out = []
    for s in scene.spheres:
        fo = o - np.asarray(s.position)
        b = np.sum(d * fo, axis=-1)
        disc = s.radius**2 - np.sum((fo - b[..., None] * d) ** 2, axis=-1)
        root = np.sqrt(np.maximum(disc, 0.0))
        t = np.where(-b - root > 0.0, -b - root, -b + root)
        out.append(np.where((disc >= 0.0) & (t > 0.0), t, np.inf))
    for j, pl in enumerate(scene.planes):
        n = np.asarray(pl.unit_normal)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -np.sum((o - np.asarray(pl.position)) * n, axis=-1) / (d @ n)
        out.append(np.where((t > 0.0) & (j != skip_plane), t, np.inf))
    return np.array(out)


def _check_classes(scene, cam: FlyCamera, width: int, height: int) -> set[str]:
    """Assert that every pixel's class holds what its rays meet; return the kinds of class seen."""
    tiles = tiles_of(scene, cam, width, height)
    ns = len(scene.spheres)
    spawns = [o.reflectivity > 0.0 or o.transparency > 0.0 for o in scene.spheres]
    glass = [o.transparency > 0.0 for o in scene.spheres]
    cls = np.array(tiles.classes, dtype=object)[np.repeat(np.repeat(tiles.index, TILE, 0), TILE, 1)[:height, :width]]
    lean = np.vectorize(lambda c: c != FULL, otypes=[bool])(cls)
    bit = np.vectorize(lambda m, i: bool((m >> i) & 1), otypes=[bool])
    for d in _rays(cam, width, height):
        t = _hits(scene, cam.position, d)
        for k in range(len(t)):
            met = np.isfinite(t[k]) & lean
            masks = [c.primary_spheres if k < ns else c.primary_planes for c in cls[met]]
            assert all(bit(np.array(masks), k if k < ns else k - ns)), f"primary ray meets {k} outside its class"
        first = np.argmin(t, axis=0)
        seen = np.isfinite(np.min(t, axis=0))
        if scene.render.max_bounces == 0:
            continue
        for k in range(ns):  # a hit that spawns rays needs the full tracer
            assert not np.any(lean & seen & (first == k) & spawns[k])
        for j, pl in enumerate(scene.planes):
            on = lean & seen & (first == ns + j)
            if pl.reflectivity == 0.0 or not on.any():
                continue
            n = np.asarray(pl.unit_normal)
            p = cam.position + np.min(t, axis=0)[on][:, None] * d[on]
            dr = d[on] - 2.0 * (d[on] @ n)[:, None] * n
            tr = _hits(scene, p + 1e-9 * np.sign((cam.position - p) @ n)[:, None] * n, dr, skip_plane=j)
            for k in range(len(tr)):
                met = np.isfinite(tr[k])
                masks = [c.child_spheres if k < ns else c.child_planes for c in cls[on][met]]
                assert all(bit(np.array(masks, dtype=np.int64), k if k < ns else k - ns)), "a reflection meets " + str(
                    k
                )
                if k < ns and (spawns[k] or glass[k]):
                    assert not met.any(), "a reflection reaches a sphere that spawns rays in a restricted class"
    return {("sky" if c == SKY else "full" if c == FULL else "lean") for c in tiles.classes}


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_each_class_tests_what_its_rays_meet(path):
    scene = load_scene(path)
    _check_classes(scene, FlyCamera.from_scene(scene.camera), 173, 97)


def test_classes_of_random_scenes_test_what_their_rays_meet():
    rng = np.random.default_rng(11)
    base = bs.default_scene()
    kinds: set[str] = set()
    for _ in range(25):
        spheres = tuple(
            replace(
                base.spheres[int(rng.integers(0, 4))],
                position=(float(rng.normal(0, 2.5)), float(rng.uniform(0.2, 2.5)), float(rng.normal(-1, 2.5))),
                radius=float(rng.uniform(0.1, 1.2)),
            )
            for _ in range(int(rng.integers(1, 6)))
        )
        scene = replace(base, spheres=spheres)
        cam = FlyCamera(
            np.array([rng.normal(0, 2), rng.uniform(0.3, 4), rng.uniform(4, 9)]), float(rng.uniform(-120, -60))
        )
        cam.rotate(0.0, float(rng.uniform(-40, 10)))
        kinds |= _check_classes(scene, cam, 96, 64)
    assert kinds == {"sky", "full", "lean"}  # the check saw every kind


@contextmanager
def drawing(scene, width: int, height: int, **options):
    """A GpuRenderer for `scene` and a target of its own, deleted afterwards."""
    from raytracer.gpu.renderer import GpuRenderer

    renderer = GpuRenderer(scene, **options)
    target = renderer.new_target(width, height)
    try:
        yield renderer, target
    finally:
        target.delete()
        renderer.delete()


def _draw_both(renderer, camera, lights, target, **kw):
    """The image drawn class by class, once every class has its own program, and the full tracer's."""
    renderer.prepare(camera, target.width, target.height)
    renderer.draw(camera, lights, target, **kw)
    culled = target.read(4)
    renderer.active.draw(camera, lights, target, kw.get("sampling"))  # the tracer over every pixel
    return culled, target.read(4)


@pytest.mark.parametrize("view", ["shaded", "normals", "id", "distance", "bounces", "fresnel", "albedo"])
def test_drawing_tiles_class_by_class_changes_no_pixel(gl, view):
    from raytracer.core.schedule import Bands, Sampling

    for path in SCENES if view == "shaded" else SCENES[-1:]:
        scene = load_scene(path)
        with drawing(scene, 150, 100, view=view) as (renderer, target):
            cam = FlyCamera.from_scene(scene.camera)
            lights = scene.lights_at(1.5)
            culled, whole = _draw_both(renderer, cam, lights, target)
            assert len(renderer._programs) > 1 or path.stem != "default"  # class programs did draw
            np.testing.assert_array_equal(culled, whole, err_msg=f"{path.stem}, {view}")
            culled, whole = _draw_both(renderer, cam, lights, target, sampling=Sampling(0, seed=2, jitter=True))
            np.testing.assert_array_equal(culled, whole, err_msg=f"{path.stem}, {view}, jittered")
    if view == "shaded":  # and the window's bands, and a camera inside a sphere (nothing skipped)
        scene = bs.with_size(bs.default_scene(), 150, 100)
        inside = replace(scene, camera=Camera(position=scene.spheres[0].position, yaw=-90.0, pitch=0.0, fov=60.0))
        with drawing(scene, 150, 100) as (renderer, target):
            for s in (scene, inside):
                renderer.set_scene(s)
                cam = FlyCamera.from_scene(s.camera)
                renderer.prepare(cam, 150, 100)
                renderer.draw(cam, s.lights_at(0.0), target)
                renderer.draw(cam, s.lights_at(2.0), target, bands=Bands(1, 3, 8))
                culled = target.read(4)
                renderer.active.draw(cam, s.lights_at(0.0), target)
                renderer.active.draw(
                    cam, s.lights_at(2.0), target, None, clip_rows([(0, 0, 150, 100)], Bands(1, 3, 8).rows(100))
                )
                np.testing.assert_array_equal(culled, target.read(4))


def test_a_bvh_scene_draws_its_sky_tiles_without_the_bvh(gl):
    """A BVH tracer tests every sphere it meets, so BVH scenes get sky and FULL tiles only; the sky
    tiles' tracer skips the traversal and must still equal the full tracer."""

    scene = bs.with_size(bs.sphere_grid(64), 150, 100)
    with drawing(scene, 150, 100) as (renderer, target):
        assert renderer.active.config.bvh
        cam = FlyCamera.from_scene(scene.camera)
        cam.rotate(0.0, 20.0)  # some sky above the grid
        assert set(renderer.tiles_for(cam, 150, 100).classes) == {SKY, FULL}
        culled, whole = _draw_both(renderer, cam, scene.lights_at(0.0), target)
        np.testing.assert_array_equal(culled, whole)


def test_class_programs_compile_only_for_a_view_that_stays(gl):
    scene = bs.with_size(bs.default_scene(), 96, 64)
    with drawing(scene, 96, 64) as (renderer, target):
        cam = FlyCamera.from_scene(scene.camera)
        classes = len(renderer.tiles_for(cam, 96, 64).classes)
        assert classes >= 3
        renderer.draw(cam, scene.lights_at(0.0), target)  # a one-off render: the full tracer only
        assert len(renderer._programs) == 1 and not renderer.compiled_last_draw
        for k in range(classes):  # the view stays: one more class program per draw
            cam.rotate(0.0, 0.0)
            renderer.draw(cam, scene.lights_at(0.1 * k), target)
        assert len(renderer._programs) == classes
        moved = FlyCamera.from_scene(scene.camera)
        for _ in range(4):  # a moving camera compiles nothing
            moved.rotate(3.0, 0.0)
            renderer.draw(moved, scene.lights_at(0.0), target)
            assert not renderer.compiled_last_draw


def test_indirect_light_needs_the_full_tracer_without_bounces_too():
    """One-bounce indirect light casts a ray from every surface even at max_bounces 0 (lights.glsl's
    localTerm), so no tile that hits something may leave its secondary rays out."""
    base = bs.default_scene()
    scene = replace(base, render=replace(base.render, max_bounces=0, indirect=True))
    tiles = tiles_of(scene, FlyCamera.from_scene(scene.camera), 96, 64)
    assert {c for c, rects in tiles.rects() if rects} == {FULL, SKY}


def _far_eye_below_a_tilted_plane():
    """The eye 1e-4 below a plane through the world origin, 3e4 away along it: in world coordinates
    (rebase off) float32 n.eye cancels to an error far above 1e-4."""
    n, along = np.array([0.6, 0.8, 0.0]), np.array([0.8, -0.6, 0.0])
    eye = 3e4 * along - 1e-4 * n + np.array([0.0, 0.0, 0.123456])
    scene = replace(
        bs.default_scene(),
        spheres=(),
        planes=(replace(bs.default_scene().planes[0], position=(0.0, 0.0, 0.0), normal=tuple(n), checker_color=None),),
    )
    return scene, FlyCamera(eye, -85.0, 0.0, 60.0)


def test_an_eye_on_a_plane_within_float32_world_rounding_sees_it_everywhere():
    scene, cam = _far_eye_below_a_tilted_plane()
    arrays = SceneArrays.of(scene)
    rebased = screen_tiles(scene, arrays, cam.position, cam.basis(), cam.tan_half_fov, 96, 64)
    assert rebased.sky_fraction > 0.0  # camera-relative, the plane's side is exact
    world = screen_tiles(scene, arrays, cam.position, cam.basis(), cam.tan_half_fov, 96, 64, origin=np.zeros(3))
    assert world.hit.all()


@pytest.mark.parametrize("case", ["indirect at max_bounces 0", "far eye by a plane, not rebased"])
def test_stiff_options_change_no_pixel(gl, case):
    if case == "indirect at max_bounces 0":
        base = bs.default_scene()
        scene, options = replace(base, render=replace(base.render, max_bounces=0, indirect=True)), {}
        cam = FlyCamera.from_scene(scene.camera)
    else:
        (scene, cam), options = _far_eye_below_a_tilted_plane(), {"rebase": False}
    with drawing(scene, 96, 64, **options) as (renderer, target):
        culled, whole = _draw_both(renderer, cam, scene.lights_at(0.5), target)
        np.testing.assert_array_equal(culled, whole)


def test_a_compiled_class_draws_the_tiles_it_covers_before_their_own_program_exists(gl):
    from functools import reduce

    from raytracer.gpu.tiles import TileClass

    scene = bs.with_size(bs.default_scene(), 300, 200)
    with drawing(scene, 300, 200) as (renderer, target):
        cam = FlyCamera.from_scene(scene.camera)
        lean = [c for c in renderer.tiles_for(cam, 300, 200).classes if c not in (FULL, SKY)]
        assert len(lean) >= 2
        union = reduce(TileClass.union, lean)
        assert union != FULL  # one restricted class's program covers them all
        cover = renderer._compiled(scene, replace(renderer.active.config, **asdict(union)))
        draws = {program.config: rects for program, rects in renderer._tile_draws(cam, 300, 200)}
        covered = sum(
            w * h for c, rects in renderer.tiles_for(cam, 300, 200).rects() if c != FULL for *_, w, h in rects
        )
        assert sum(w * h for *_, w, h in draws[cover.config]) == covered  # sky tiles too: not the full tracer
        renderer.draw(cam, scene.lights_at(0.3), target)
        culled = target.read(4)
        renderer.active.draw(cam, scene.lights_at(0.3), target)
        np.testing.assert_array_equal(culled, target.read(4))


def test_tile_programs_beyond_the_cap_are_deleted_least_recent_first(gl, monkeypatch):
    import raytracer.gpu.renderer as renderer_module
    from raytracer.gpu.renderer import tile_class_of

    monkeypatch.setattr(renderer_module, "MAX_TILE_PROGRAMS", 0)  # keep only what the last draw used
    scene = bs.with_size(bs.default_scene(), 96, 64)
    with drawing(scene, 96, 64) as (renderer, target):

        def tile_programs() -> set:
            return {c for c in renderer._programs if tile_class_of(c) != FULL}

        front, top = FlyCamera.from_scene(scene.camera), FlyCamera(np.array([0.0, 5.0, 1.0]), -90.0, 0.0, 60.0)
        top.rotate(0.0, -80.0)
        seen = set()
        for cam in (front, top):  # two still views with different classes
            renderer.prepare(cam, 96, 64)
            seen |= tile_programs()
            culled, whole = _draw_both(renderer, cam, scene.lights_at(0.0), target)
            np.testing.assert_array_equal(culled, whole)
        drawn = {p.config for p, _ in renderer._tile_draws(cam, 96, 64)}
        assert seen - drawn, "the views should differ in their classes for this test to mean anything"
        assert tile_programs() <= drawn  # the front view's own classes are gone
        assert renderer.active.config in renderer._programs
