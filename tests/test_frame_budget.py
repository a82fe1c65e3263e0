"""The motion governor (frame_budget.ScaleGovernor) against frames whose time follows a known cost
model: a fixed part that does not shrink with the traced size plus tracing that shrinks with the
pixel count, ms(s) = fixed + trace / s**2.  The truth is the model's own finest scale within the
budget, found by trying every scale."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from raytracer.app.frame_budget import OVER, ScaleGovernor

BUDGET = 25.0


def finest_within(cost, budget: float, max_scale: int = 8) -> int:
    return next((s for s in range(1, max_scale + 1) if cost(s) <= budget), max_scale)


def fly(cost, frames: int = 400, first_ms: float | None = None, noise_ms: float = 0.0) -> list[tuple[int, float]]:
    """(scale, ms) of each moving frame, each traced at the scale the governor gave after the one before."""
    rng = np.random.default_rng(1)
    governor = ScaleGovernor(8)
    scale, out = 1, []
    for i in range(frames):
        ms = first_ms if i == 0 and first_ms is not None else cost(scale) + noise_ms * rng.uniform(-1, 1)
        out.append((scale, ms))
        scale = governor.update(ms, scale, BUDGET)
    return out


@pytest.mark.parametrize(
    "fixed, trace",
    [
        (19.0, 52.0),  # the default scene's window at 1200x800 under Xvfb (docs/performance.md)
        (0.0, 200.0),
        (2.0, 40.0),
        (5.0, 15.0),  # the full size fits: it is what the governor shows
        (12.0, 600.0),
    ],
)
@pytest.mark.parametrize("noise_ms", [0.0, 3.0])
def test_it_settles_at_the_finest_scale_within_the_budget(fixed, trace, noise_ms):
    def cost(s):
        return fixed + trace / s**2

    best = finest_within(cost, BUDGET)
    allowed = {best} | ({best - 1} if best > 1 and cost(best - 1) <= OVER * BUDGET else set())
    settled = fly(cost, noise_ms=noise_ms, first_ms=400.0)[100:]  # the first frame compiled the shaders
    scales = Counter(s for s, _ in settled)
    assert scales.most_common(1)[0][0] in allowed, (best, scales)
    assert sum(n for s, n in scales.items() if s in allowed) >= 0.9 * len(settled), (best, scales)
    assert all(s <= best for s, _ in settled), "never coarser than the budget needs"
    slow = sum(ms > OVER * BUDGET + noise_ms for _, ms in settled)
    assert slow <= 0.1 * len(settled), "the tries of a finer scale are a few slow frames"


def test_a_fixed_cost_above_the_budget_gives_the_coarsest_scale():
    settled = fly(lambda s: 30.0 + 50.0 / s**2)[50:]
    assert {s for s, _ in settled} == {8}


def test_the_old_assumption_would_have_gone_to_the_coarsest_scale_here():
    """What made the change: with 19 ms that do not shrink, taking all of a 20 ms frame at 1/8 for
    tracing predicts 1280 ms at full size and keeps 1/8; the model's truth is 1/3."""
    cost = lambda s: 19.0 + 52.0 / s**2  # noqa: E731
    assert finest_within(cost, BUDGET) == 3
    assert cost(8) * 64 / 7**2 > BUDGET  # the proportional rule's prediction for one step finer
    assert Counter(s for s, _ in fly(cost)[100:]).most_common(1)[0][0] == 3


def test_frames_that_traced_nothing_teach_it_nothing():
    governor = ScaleGovernor(8)
    governor.update(100.0, 1, BUDGET)
    assert governor.scale == 2
    for _ in range(10):
        assert governor.update(1.0, None, BUDGET) == 2  # converged frames: only presented
    assert governor.mean(1) == 100.0
