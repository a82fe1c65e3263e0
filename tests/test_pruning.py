"""The radiance bound behind throughput pruning (GL-free): it bounds every local term and the sky."""

from raytracer.core.loader import parse_scene
from raytracer.core.pruning import PRUNE_RADIANCE, prune_weight, radiance_bound


def scene(indirect=False, lights=((1.0, 0.5, 0.2), (0.3, 0.3, 0.3))):
    return parse_scene(
        {
            "render": {"ambient": 0.1, "indirect": indirect},
            "sky": {"zenith": [0.4, 0.5, 0.6], "horizon": [0.9, 0.9, 1]},
            "sphere": [{"position": [0, 0, 0], "radius": 1, "color": [0.9, 0.2, 0.1]}],
            "plane": [{"position": [0, -1, 0], "color": [0.5, 0.5, 0.5], "checker_color": [0.95, 0.1, 0.1]}],
            "light": [{"position": [0, 5, 0], "color": list(c)} for c in lights],
        }
    )


def test_bound_is_the_brightest_sky_or_local_term():
    # brightest local term: rho 0.95 (checker) * (0.1 + 1.0 + 0.3) in red = 1.33 > sky 1.0
    assert radiance_bound(scene()) == 0.95 * (0.1 + 1.0 + 0.3)
    assert radiance_bound(scene(lights=())) == 1.0  # the sky: 0.95 * 0.1 is darker


def test_indirect_light_raises_the_bound_by_one_bounce():
    direct = radiance_bound(scene())
    assert radiance_bound(scene(indirect=True)) == 0.95 * (0.1 + 1.0 + 0.3 + direct)


def test_prune_weight_is_the_radiance_step_over_the_bound():
    s = scene()
    assert prune_weight(s, True) == PRUNE_RADIANCE / radiance_bound(s)
    assert prune_weight(s, False) < 1e-37  # exact: only zero-weight branches are skipped
