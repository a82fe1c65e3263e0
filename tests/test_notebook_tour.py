"""examples/tour.ipynb runs end to end in a fresh kernel (nbclient), with small images, and what it prints
holds: its Fresnel reflectance is the closed form's, its error falls as the samples grow.  The committed
file carries no outputs (CI makes them)."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TOUR = ROOT / "examples" / "tour.ipynb"


def test_the_committed_tour_has_no_outputs():
    import nbformat

    nb = nbformat.read(TOUR, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.outputs == [] and c.execution_count is None for c in code)


@pytest.mark.gl
@pytest.mark.slow
def test_the_tour_runs_end_to_end_and_its_numbers_hold(monkeypatch):
    import nbformat
    from nbclient import NotebookClient

    from raytracer.reference.physics import fr_dielectric

    monkeypatch.setenv("TOUR_WIDTH", "96")
    monkeypatch.setenv("TOUR_HEIGHT", "60")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    nb = nbformat.read(TOUR, as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(ROOT)}}).execute()
    cells = [c for c in nb.cells if c.cell_type == "code"]
    kinds = [{k for o in c.outputs for k in o.get("data", {})} for c in cells]
    text = ["".join(o.get("text", "") for o in c.outputs if o.output_type == "stream") for c in cells]
    assert "image/png" in kinds[1] and "image/png" in kinds[2]  # the render, the turntable
    assert "application/vnd.jupyter.widget-view+json" in kinds[3]  # the viewer
    assert "image/png" in kinds[5] and "image/png" in kinds[6]  # the edited render, the plot
    m = re.search(r"hits sphere\[2\]: n1 = 1\.0, n2 = 1\.5, cos_i = ([\d.]+)", text[4])
    assert m, text[4]
    f = float(re.search(r"F = ([\d.]+) \(eq\. 10\)", text[4]).group(1))
    assert f == pytest.approx(float(fr_dielectric(float(m.group(1)), 1.5)), abs=1e-5)
    water = float(re.search(r"ior 1\.33: F = ([\d.]+)", text[5]).group(1))
    assert water == pytest.approx(((1.33 - 1) / (1.33 + 1)) ** 2, rel=0.01)  # near normal incidence
    assert "refused: sphere[2].ior" in text[5]
    rmse = [float(x) for x in re.findall(r"rmse ([\d.]+)", text[6])]
    assert len(rmse) == 6 and all(a > b for a, b in zip(rmse, rmse[1:], strict=False)), rmse
    assert "closed: True" in text[7]


@pytest.mark.gl
def test_the_tours_inspect_cell_hits_the_glass_head_on_on_a_hidpi_screen(monkeypatch, capsys):
    # a browser at devicePixelRatio 2 makes the canvas 2W x 2H physical pixels: v.inspect takes those
    import nbformat

    monkeypatch.setenv("TOUR_WIDTH", "64")
    monkeypatch.setenv("TOUR_HEIGHT", "40")
    monkeypatch.chdir(ROOT)
    code = [c.source for c in nbformat.read(TOUR, as_version=4).cells if c.cell_type == "code"]
    ns: dict = {}
    exec(code[0], ns)  # the scene, W, H
    exec(code[3], ns)  # the viewer
    v = ns["v"]
    try:
        w, h = ns["W"], ns["H"]
        v.handle_event({"type": "resize", "width": w, "height": h, "pwidth": 2 * w, "pheight": 2 * h, "ratio": 2.0})
        assert v.size == (2 * w, 2 * h)
        exec(code[4], ns)  # inspect the centre of the glass sphere, print its Fresnel terms
        hit = ns["hit"]
        assert hit.object == "sphere[2]" and hit.cos_i > 0.99, capsys.readouterr().out  # the centre: head on
    finally:
        v.close()
