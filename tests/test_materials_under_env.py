"""The two new surface features together: file materials and textures (issue 27) seen under an HDR environment
map (issue 28), in the sky behind them, in their reflections and through the thin pane.  The GPU against the
float64 reference within docs/accuracy.md's mesh bounds; both features were each checked alone elsewhere."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from raytracer.core.environment import EnvironmentMap
from raytracer.core.scene import Sky
from raytracer.reference import render_reference
from raytracer.tools.compare import image_metrics
from tests.test_environment import _rich_map
from tests.test_model_materials import gpu_image, gpu_scene


@pytest.mark.gl
@pytest.mark.parametrize("general", [False, True])
def test_file_materials_under_an_environment_map_match_the_reference(gl, tmp_path, general):
    base = gpu_scene(tmp_path)
    scene = replace(base, sky=Sky(environment=EnvironmentMap(_rich_map()), intensity=0.7, rotation=120.0))
    ref = render_reference(scene)
    image = gpu_image(scene, general=general)
    m = image_metrics(image, ref)
    assert m["p99_abs"] <= 2e-3 and m["mean_abs"] <= 5e-4, m
    # the map is seen: the image differs from the same scene under the gradient sky
    assert float(np.abs(ref - render_reference(base)).mean()) > 0.02
