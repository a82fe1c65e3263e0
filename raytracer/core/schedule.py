"""Which Monte Carlo sample a pass draws (docs/model.md, "Sampling"), and which rows. No GL here."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Sampling:
    """A pass's sample: its index (for the RNG and the running mean), the seed, and whether primary
    rays are jittered inside the pixel."""

    index: int = 0
    seed: int = 0
    jitter: bool = False
    offset: int = 0  # samples before this image's first (first_sample): the RNG draws sample index + offset


@dataclass(frozen=True)
class Bands:
    """The rows one pass traces: the bands of `height` rows (counted from the bottom, as GL counts)
    whose index is `phase` modulo `count`.  The window traces 1/count of the image per frame this
    way while only the lights move (progressive.Progressive); the other rows keep what they show."""

    phase: int
    count: int
    height: int = 16  # one row of screen tiles (screen_tiles.TILE): bands of 8 cut each tile's rectangle in two

    def __post_init__(self) -> None:
        if not (self.count >= 1 and 0 <= self.phase < self.count and self.height >= 1):
            raise ValueError(f"bands {self.phase} of {self.count} ({self.height} rows) do not exist")

    def rows(self, image_height: int) -> list[tuple[int, int]]:
        """[start, stop) of each band this pass traces, in GL rows (0 = bottom)."""
        starts = range(self.phase * self.height, image_height, self.count * self.height)
        return [(y, min(y + self.height, image_height)) for y in starts]


def window_sampling(index: int, seed: int) -> Sampling:
    """The window's scheme: sample 0 through the pixel centres (the deterministic image), later ones jittered."""
    return Sampling(index, seed=seed, jitter=index > 0)


def passes(
    spp: int, seed: int = 0, jitter: bool | None = None, progressive: bool = False, first_sample: int = 0
) -> list[Sampling]:
    """The samples of one image of `spp` samples per pixel, in order: with `progressive` the window's
    scheme (so the image equals a window screenshot after spp samples); otherwise all jittered when
    spp > 1, unless `jitter` says otherwise.  `first_sample` S makes them samples S..S+spp-1 of the
    sequence of `first_sample + spp` samples (jittered as that image is), averaged among themselves:
    the running mean's weight counts from 0, the random numbers from S."""
    if progressive:
        return [Sampling(index, seed, jitter=index + first_sample > 0, offset=first_sample) for index in range(spp)]
    jitter = first_sample + spp > 1 if jitter is None else jitter
    return [Sampling(index, seed, jitter, first_sample) for index in range(spp)]
