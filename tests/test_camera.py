"""Camera math of docs/model.md, without a GL context."""

import math

import numpy as np
import pytest

from raytracer.core.fly_camera import FlyCamera
from raytracer.core.scene import Camera
from tests.util import primary_rays


def cam(yaw=-90.0, pitch=0.0, fov=60.0, position=(0.0, 0.0, 0.0)):
    c = FlyCamera(np.array(position, float), yaw, 0.0, fov)
    c.rotate(0.0, pitch)
    return c


def test_default_yaw_looks_down_negative_z():
    f, r, u = cam().basis()
    assert np.allclose(f, [0, 0, -1]) and np.allclose(r, [1, 0, 0]) and np.allclose(u, [0, 1, 0])


@pytest.mark.parametrize("yaw,pitch", [(-90, 0), (0, 30), (123.4, -60), (-179, 89), (45, -89)])
def test_basis_is_orthonormal_and_right_handed(yaw, pitch):
    f, r, u = cam(yaw, pitch).basis()
    m = np.array([r, u, -f])
    assert np.allclose(m @ m.T, np.eye(3), atol=1e-12)
    assert np.allclose(np.cross(r, u), -f, atol=1e-12)
    assert abs(r[1]) < 1e-12  # right stays horizontal


def test_pitch_is_clamped_and_yaw_wraps():
    c = cam()
    c.rotate(0.0, 500.0)
    assert c.pitch == 89.0
    c.rotate(0.0, -1000.0)
    assert c.pitch == -89.0
    c.rotate(720.0 + 270.0 + 10.0, 0.0)
    assert -180.0 <= c.yaw < 180.0 and math.isclose(c.yaw, -90.0 + 280.0 - 360.0)
    assert FlyCamera.from_scene(Camera(pitch=120.0)).pitch == 89.0


def test_move_is_horizontal_and_relative_to_the_view():
    c = cam(yaw=0.0, pitch=60.0)  # looking along +X, tilted up
    c.move(2.0, 0.0, 0.0)
    assert np.allclose(c.position, [2.0, 0.0, 0.0])  # pitch does not lift W/S movement
    c.move(0.0, 1.0, 0.0)
    assert np.allclose(c.position, [2.0, 0.0, 1.0])  # right of +X is +Z
    c.move(0.0, 0.0, -0.5)
    assert np.allclose(c.position, [2.0, -0.5, 1.0])


def test_pixel_rays_follow_the_model():
    c = cam(yaw=-70.0, pitch=12.0, fov=50.0)
    expected = primary_rays((0, 0, 0), -70.0, 12.0, 50.0, 8, 6)
    for j in range(6):
        for i in range(8):
            assert np.allclose(c.ray_direction(i, j, 8, 6), expected[j, i], atol=1e-12)


def test_vertical_fov_spans_the_image_height():
    c = cam(fov=90.0)
    top = c.ray_direction(0, -0.5, 1, 1)  # the top edge of a 1x1 image
    assert math.isclose(math.degrees(math.atan2(top[1], -top[2])), 45.0)
