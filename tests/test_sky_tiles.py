"""Sky tiles (raytracer/sky_tiles.py): tiles called sky must hold no pixel whose primary ray hits
anything, checked against float64 ray casting written from docs/model.md's camera; and drawing
them with the empty-scene shader must leave every image bit for bit as the tracer alone draws it."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from raytracer import bench_scenes as bs
from raytracer.camera import FlyCamera
from raytracer.scene import Camera
from raytracer.scene_loader import load_scene
from raytracer.scene_upload import SceneArrays
from raytracer.sky_tiles import TILE, SkyTiles, clip_rows, sky_tiles

ROOT = Path(__file__).resolve().parent.parent
SCENES = sorted((ROOT / "tests" / "scenes").glob("*.toml")) + [ROOT / "scenes" / "default.toml"]


def tiles_of(scene, camera: FlyCamera, width: int, height: int) -> SkyTiles:
    a = SceneArrays.of(scene)
    return sky_tiles(
        camera.position,
        camera.basis(),
        camera.tan_half_fov,
        width,
        height,
        a.sphere_centres,
        a.sphere_radii,
        a.plane_normals,
        a.plane_points,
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


def test_rects_cover_each_tile_of_their_kind_once():
    rng = np.random.default_rng(3)
    hit = rng.random((7, 9)) < 0.5
    tiles = SkyTiles(9 * TILE - 5, 7 * TILE - 3, hit)
    for kind in (True, False):
        cover = np.zeros((tiles.height, tiles.width), dtype=int)
        for x, y, w, h in tiles.rects(kind):
            cover[y : y + h, x : x + w] += 1
        want = np.repeat(np.repeat(hit == kind, TILE, 0), TILE, 1)[: tiles.height, : tiles.width]
        np.testing.assert_array_equal(cover, want.astype(int))
    assert clip_rows([(0, 0, 10, 20)], [(5, 8), (15, 30)]) == [(0, 5, 10, 3), (0, 15, 10, 5)]


def _draw_both(renderer, camera, lights, target, **kw):
    renderer.draw(camera, lights, target, **kw)
    culled = target.read(4)
    renderer.active.draw(camera, lights, target, kw.get("sampling"))  # the tracer over every pixel
    return culled, target.read(4)


@pytest.mark.parametrize("view", ["shaded", "normals", "id", "distance", "bounces", "fresnel"])
def test_drawing_sky_tiles_apart_changes_no_pixel(gl, view):
    from raytracer.renderer import GpuRenderer
    from raytracer.sampling import Bands, Sampling

    for path in SCENES if view == "shaded" else SCENES[-1:]:
        scene = load_scene(path)
        renderer = GpuRenderer(scene, view=view)
        target = renderer.new_target(150, 100)
        try:
            cam = FlyCamera.from_scene(scene.camera)
            lights = scene.lights_at(1.5)
            culled, whole = _draw_both(renderer, cam, lights, target)
            assert renderer.tiles_for(cam, 150, 100).sky_fraction > 0 or path.stem != "default"
            np.testing.assert_array_equal(culled, whole, err_msg=f"{path.stem}, {view}")
            culled, whole = _draw_both(renderer, cam, lights, target, sampling=Sampling(0, seed=2, jitter=True))
            np.testing.assert_array_equal(culled, whole, err_msg=f"{path.stem}, {view}, jittered")
        finally:
            target.delete()
            renderer.delete()
    if view == "shaded":  # and the window's bands, and a camera inside a sphere (nothing skipped)
        scene = bs.with_size(bs.default_scene(), 150, 100)
        inside = replace(scene, camera=Camera(position=scene.spheres[0].position, yaw=-90.0, pitch=0.0, fov=60.0))
        renderer = GpuRenderer(scene)
        target = renderer.new_target(150, 100)
        try:
            for s in (scene, inside):
                renderer.set_scene(s)
                cam = FlyCamera.from_scene(s.camera)
                renderer.draw(cam, s.lights_at(0.0), target)
                renderer.draw(cam, s.lights_at(2.0), target, bands=Bands(1, 3, 8))
                culled = target.read(4)
                renderer.active.draw(cam, s.lights_at(0.0), target)
                renderer.active.draw(
                    cam, s.lights_at(2.0), target, None, clip_rows([(0, 0, 150, 100)], Bands(1, 3, 8).rows(100))
                )
                np.testing.assert_array_equal(culled, target.read(4))
        finally:
            target.delete()
            renderer.delete()
