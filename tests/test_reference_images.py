"""The GPU path against the float64 CPU reference on the scenes of tests/scenes/ (docs/accuracy.md).

References are stored in tests/reference/ and regenerated with `python -m tests.make_references`.
Both shader forms are checked: the specialised one (counts compiled in) and the general one
(counts from uniforms).  On a failure the GPU image, the reference and an error heat-map are
written side by side to tests/_output/<case>/ and the path is in the message.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from raytracer.tools.compare import MEAN_BOUND, P99_BOUND, image_metrics, write_comparison
from tests.make_references import CASES, HERE, Case

OUTPUT = HERE / "_output"
REGENERATE = "python -m tests.make_references"
IDS = [c.name for c in CASES]


def _stored(case: Case) -> np.ndarray:
    if not case.npy.exists():
        pytest.fail(f"{case.npy} is missing; run `{REGENERATE} {case.name}` and commit it")
    return np.load(case.npy)


@pytest.fixture(scope="module")
def metrics_log():
    """Every case's metrics, written to tests/_output/reference-metrics.json at the end (FLIP included)."""
    rows: dict[str, dict] = {}
    yield rows
    if rows:
        OUTPUT.mkdir(exist_ok=True)
        (OUTPUT / "reference-metrics.json").write_text(json.dumps(rows, indent=1, sort_keys=True) + "\n")


@pytest.mark.gl
@pytest.mark.parametrize("general", [False, True], ids=["specialised", "general"])
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_gpu_matches_reference(render_gpu, metrics_log, record_property, case, general):
    ref = _stored(case)
    gpu = render_gpu(case.load(), time=case.time, general=general)
    m = image_metrics(gpu, ref)
    label = f"{case.name}-{'general' if general else 'specialised'}"
    metrics_log[label] = m
    for key, value in m.items():
        record_property(key, value)
    finite = bool(np.isfinite(gpu).all())
    ok = finite and m["p99_abs"] <= P99_BOUND and m["mean_abs"] <= MEAN_BOUND
    if not ok:
        png = write_comparison(OUTPUT / case.name, label, gpu, ref)
        summary = ", ".join(f"{k} {v:.3g}" for k, v in m.items())
        pytest.fail(
            f"{label}: GPU differs from the reference ({summary}; bounds p99 <= {P99_BOUND:g}, "
            f"mean <= {MEAN_BOUND:g}; {np.count_nonzero(~np.isfinite(gpu))} non-finite values); "
            f"side by side: {png}"
        )


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_stored_reference_is_up_to_date(case):
    """The CPU reference of today reproduces the stored image, so a scene or model change without
    regenerating is caught here (and not mistaken for a GPU bug)."""
    from raytracer.reference import render_reference

    stored = _stored(case)
    fresh = render_reference(case.load(), case.time)
    assert stored.dtype == np.float32 and stored.shape == fresh.shape
    err = np.abs(fresh - stored.astype(np.float64))
    assert err.max() <= 1e-6, (
        f"{case.npy} is stale (max |difference| {err.max():.3g} to today's render_reference); "
        f"run `{REGENERATE} {case.name}` and commit the images"
    )


def test_every_scene_file_has_a_case():
    names = {c.scene for c in CASES}
    files = {p.name for p in (HERE / "scenes").glob("*.toml")}
    assert files == names, f"files without a case: {sorted(files - names)}; cases without one: {sorted(names - files)}"


def test_scene_files_say_what_they_exercise():
    for path in sorted((HERE / "scenes").glob("*.toml")):
        first = path.read_text(encoding="utf-8").splitlines()[0]
        assert first.startswith("# ") and len(first) > 20, f"{path.name}: first line must be a comment on what it tests"
