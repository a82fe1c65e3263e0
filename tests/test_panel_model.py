"""The control panel's model without a window: edits and their validation, save-as / revert /
changed on disk, the panel's events, picking against the reference and the id view, and the
physics plot's curves against the Fresnel equations written out independently."""

from __future__ import annotations

import math

import numpy as np
import pytest

from raytracer import reference
from raytracer.app.fresnel_plot import critical_angle, fresnel_curves
from raytracer.app.panel_model import SceneEditor, Selection, apply_edit, check_event, parse_key, value_of
from raytracer.app.picking import pick
from raytracer.core.loader import load_scene, parse_scene
from raytracer.errors import SceneError, UserError

DOC = {
    "camera": {"position": [0.0, 1.6, 6.0], "yaw": -90.0, "pitch": -8.0},
    "render": {"width": 48, "height": 32, "max_bounces": 3},
    "sphere": [
        {"position": [0.0, 1.0, 0.0], "radius": 1.0, "color": [0.85, 0.18, 0.15]},
        {"position": [-2.3, 1.0, 0.4], "radius": 1.0, "transparency": 1.0, "ior": 1.5},
    ],
    "plane": [{"position": [0.0, 0.0, 0.0], "checker_color": [0.2, 0.2, 0.2]}],
    "light": [{"position": [4.0, 5.0, 3.0], "orbit_speed": 30.0}],
}


@pytest.fixture
def scene():
    return parse_scene(DOC, "scene.toml")


def test_an_edit_changes_a_copy_and_leaves_the_rest(scene):
    edited = apply_edit(scene, "sphere[1].ior", 1.33)
    assert edited.spheres[1].ior == 1.33 and scene.spheres[1].ior == 1.5
    assert edited.spheres[0] is scene.spheres[0] and edited.planes == scene.planes
    assert apply_edit(scene, "sphere[0].color", [0.1, 0.2, 0.3]).spheres[0].color == (0.1, 0.2, 0.3)
    assert apply_edit(scene, "plane[0].checker_color", None).planes[0].checker_color is None
    assert apply_edit(scene, "light[0].orbit_speed", 0.0).lights[0].orbit_speed == 0.0
    assert apply_edit(scene, "sky.zenith", [0.0, 0.0, 1.0]).sky.zenith == (0.0, 0.0, 1.0)
    assert apply_edit(scene, "render.max_bounces", 1).render.max_bounces == 1
    assert value_of(apply_edit(scene, "render.ambient", [0.2] * 3), "render.ambient") == (0.2, 0.2, 0.2)


@pytest.mark.parametrize(
    "key,value,needle",
    [
        ("sphere[0].radius", -1.0, "sphere[0].radius: must be > 0"),
        ("sphere[1].transparency", 1.5, "sphere[1].transparency"),
        ("sphere[0].color", [1.0, 0.0], "sphere[0].color"),
        ("light[0].radius", float("nan"), "light[0].radius"),
        ("render.max_bounces", 99, "render.max_bounces"),
    ],
)
def test_the_loader_rules_reject_an_edit_naming_its_key(scene, key, value, needle):
    with pytest.raises(SceneError) as e:
        apply_edit(scene, key, value)
    assert needle in str(e.value) and e.value.key == key
    editor = SceneEditor(scene, "scene.toml")
    assert not editor.edit(key, value) and needle in editor.error and editor.scene is scene
    assert editor.edit("sphere[0].radius", 0.5) and editor.error == "", "a good edit clears the error"


def test_keys_outside_the_scene_are_refused(scene):
    for key in ("sphere[5].radius", "sphere[0].nothing", "sky.nothing", "camera.position"):
        with pytest.raises(UserError) as e:  # one line naming the key, not an IndexError or KeyError
            apply_edit(scene, key, 1.0)
        assert str(e.value).startswith(key) or str(e.value) == f"not a scene key: {key}"
    assert parse_key("plane[12].reflectivity") == ("plane", 12, "reflectivity")


def test_save_as_writes_toml_that_loads_back_equal_and_never_overwrites_unasked(scene, tmp_path):
    editor = SceneEditor(scene, tmp_path / "scene.toml")
    assert not editor.dirty
    editor.edit("sphere[1].absorption", [0.6, 0.08, 0.5])
    editor.edit("sphere[0].position", [0.5, 1.0, -0.25])
    assert editor.dirty
    out = tmp_path / "edited.toml"
    result = editor.save_as(out)
    assert result.saved and load_scene(out) == editor.scene
    assert editor.dirty, "a copy elsewhere does not make the scene file's edits saved"
    before = out.read_bytes()
    editor.edit("sphere[0].radius", 0.75)
    again = editor.save_as(out)
    assert not again.saved and again.exists and "exists" in again.message and out.read_bytes() == before
    assert editor.save_as(out, overwrite=True).saved and load_scene(out) == editor.scene
    assert not editor.save_as(tmp_path / "x.txt").saved and not (tmp_path / "x.txt").exists()
    assert not editor.save_as(tmp_path / "no" / "dir.toml").saved
    assert sorted(p.name for p in tmp_path.iterdir()) == ["edited.toml"], "no temporary files stay"


def test_saving_over_the_scene_file_makes_the_edits_saved(scene, tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text("")
    editor = SceneEditor(scene, path)
    editor.edit("light[0].radius", 0.25)
    assert editor.save_as(path, overwrite=True).saved and not editor.dirty and load_scene(path) == editor.scene


def test_revert_and_a_change_on_disk_with_and_without_unsaved_edits(scene):
    editor = SceneEditor(scene, "scene.toml")
    on_disk = apply_edit(scene, "sphere[0].reflectivity", 0.5)
    assert editor.disk_changed(on_disk) and editor.scene == on_disk and editor.notice == "", "no edits: take it"
    editor.edit("sphere[0].radius", 0.5)
    edited = editor.scene
    newer = apply_edit(on_disk, "sky.horizon", [1.0, 1.0, 1.0])
    assert not editor.disk_changed(newer)
    assert editor.scene == edited and editor.disk == newer, "the edits stay"
    assert editor.notice.startswith("scene.toml changed on disk") and "\n" not in editor.notice
    editor.revert()
    assert editor.scene == newer and not editor.dirty and editor.notice == ""


def test_selection_survives_only_while_its_object_exists(scene):
    editor = SceneEditor(scene)
    assert editor.selection == Selection("sphere", 0)
    editor.selection = Selection("sphere", 1)
    editor.disk_changed(parse_scene({**DOC, "sphere": DOC["sphere"][:1]}))
    assert editor.selection == Selection()


@pytest.mark.parametrize(
    "event,problem",
    [
        (["edit", "sphere[0].radius", 2.0], None),
        (["edit", "sphere[0].radius", -2.0], None),  # the scene's rules reject it when applied, as live
        (["set", "max_samples", 64], None),
        (["set", "view", "normals"], None),
        (["revert"], None),
        (["edit", "sphere.radius", 2.0], "not a scene key"),
        (["edit", "sphere[0].radius"], "needs a scene key and a value"),
        (["set", "max_samples", 0], "max_samples: must be an integer in [1, 65536]"),
        (["set", "paused", 1], "paused: must be true or false"),
        (["set", "colour", 1], "'set' needs one of"),
        (["revert", 1], "takes no arguments"),
    ],
)
def test_panel_events_of_a_recording_are_checked(event, problem):
    found = check_event(event)
    assert found is None if problem is None else problem in found


def test_a_click_picks_what_the_reference_sees_in_that_pixel(scene):
    ids, _ = reference.primary_hits(scene)
    w, h = scene.render.width, scene.render.height
    n = len(scene.spheres)
    for y in range(h):
        for x in range(w):
            got = pick(scene, scene.camera, w, h, x + 0.3, y + 0.7)  # anywhere in the pixel
            want = None if ids[y, x] < 0 else ("sphere", ids[y, x]) if ids[y, x] < n else ("plane", ids[y, x] - n)
            assert got == want, (x, y)
    assert {pick(scene, scene.camera, w, h, x, y) for x in range(w) for y in range(h)} >= {
        ("sphere", 0),
        ("sphere", 1),
        ("plane", 0),
        None,
    }
    assert pick(scene, scene.camera, w, h, -1, 0) is None and pick(scene, scene.camera, w, h, w, 0) is None


@pytest.mark.gl
def test_the_id_view_shows_the_picked_object(gl, scene):
    from tests.stability_cases import gpu_render

    ids = gpu_render(scene, view="id")[..., 3]
    w, h, n = scene.render.width, scene.render.height, len(scene.spheres)
    code = {None: -1.0, **{("sphere", i): float(i) for i in range(n)}, ("plane", 0): float(n)}
    picked = np.array([[code[pick(scene, scene.camera, w, h, x, y)] for x in range(w)] for y in range(h)])
    assert np.mean(picked == ids) > 0.99, "all but silhouette pixels, where float32 and float64 may differ"


def _fresnel_written_out(n1: float, n2: float, theta: np.ndarray) -> np.ndarray:
    """Unpolarised reflectance from the s and p amplitudes (Hecht, Optics, 4.42-4.43), TIR = 1."""
    sin_t = n1 / n2 * np.sin(theta)
    with np.errstate(invalid="ignore"):
        cos_t = np.sqrt(1.0 - sin_t**2)
        rs = (n1 * np.cos(theta) - n2 * cos_t) / (n1 * np.cos(theta) + n2 * cos_t)
        rp = (n2 * np.cos(theta) - n1 * cos_t) / (n2 * np.cos(theta) + n1 * cos_t)
    return np.where(sin_t >= 1.0, 1.0, 0.5 * (rs**2 + rp**2))


@pytest.mark.parametrize("ior", [1.5, 1.33, 2.4])
def test_the_plot_is_the_fresnel_equations_from_both_sides_with_the_critical_angle(ior):
    c = fresnel_curves(ior)
    theta = np.radians(c.angle[:-1])  # up to grazing, exclusive: 0/0 in the written-out form at 90 degrees
    assert np.allclose(c.exact_outside[:-1], _fresnel_written_out(1.0, ior, theta), rtol=0, atol=1e-12)
    assert np.allclose(c.exact_inside[:-1], _fresnel_written_out(ior, 1.0, theta), rtol=0, atol=1e-12)
    f0 = ((ior - 1) / (ior + 1)) ** 2
    for at_normal in (c.exact_outside[0], c.exact_inside[0], c.schlick_outside[0]):
        assert at_normal == pytest.approx(f0, abs=1e-15)
    assert c.exact_outside[-1] == c.schlick_outside[-1] == 1.0, "grazing incidence reflects everything"
    assert c.critical_inside and c.critical_angle == pytest.approx(math.degrees(math.asin(1.0 / ior)), abs=1e-12)
    past = c.angle >= c.critical_angle
    assert (c.exact_inside[past] == 1.0).all() and (c.exact_inside[~past] < 1.0).all()
    assert (c.schlick_inside[past] == 1.0).all() and (c.schlick_inside[~past] < 1.0).all()
    if ior <= 1.5:  # Schlick's error grows with the index (diamond, 2.4: 0.074)
        assert np.max(np.abs(c.schlick_outside - c.exact_outside)) < 0.06, "Schlick's known error for glass"
    assert critical_angle(1.0, ior) is None, "no TIR arriving at the denser side"


def test_a_sphere_less_dense_than_its_surroundings_reflects_totally_from_outside():
    c = fresnel_curves(0.75)
    assert not c.critical_inside and c.critical_angle == pytest.approx(math.degrees(math.asin(0.75)))
    assert (c.exact_outside[c.angle >= c.critical_angle] == 1.0).all()
