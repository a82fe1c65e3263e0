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


def window_sampling(index: int, seed: int) -> Sampling:
    """The window's scheme: sample 0 through the pixel centres (the deterministic image), later ones jittered."""
    return Sampling(index, seed=seed, jitter=index > 0)


def passes(spp: int, seed: int = 0, jitter: bool | None = None, progressive: bool = False) -> list[Sampling]:
    """The samples of one image of `spp` samples per pixel, in order: with `progressive` the window's
    scheme (so the image equals a window screenshot after spp samples); otherwise all jittered when
    spp > 1, unless `jitter` says otherwise."""
    if progressive:
        return [window_sampling(index, seed) for index in range(spp)]
    jitter = spp > 1 if jitter is None else jitter
    return [Sampling(index, seed, jitter) for index in range(spp)]
