"""Which Monte Carlo sample a pass draws (docs/model.md, "Sampling"). No GL here."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Sampling:
    """A pass's sample: its index (for the RNG and the running mean), the seed, and whether primary
    rays are jittered inside the pixel."""

    index: int = 0
    seed: int = 0
    jitter: bool = False
