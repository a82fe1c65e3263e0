"""Which screen tiles only see the sky: primary rays through them can hit no sphere and no plane.

llvmpipe runs every statement of the tracer for all 8 lanes of a SIMD group, so a pixel whose
primary ray misses everything still pays one whole pass of the ray-tree loop (docs/performance.md,
"Sky tiles"). The rasteriser, though, does skip what is not drawn: the renderer draws the tracer
over the tiles that may hit something and the same shader compiled for an empty scene (the sky
alone, the same code and so the same value) over the rest. Nothing here needs GL.

The test is conservative, in float64: a tile counts as "may hit" when any ray through any point of
it, widened by `MARGIN_PX` pixels on every side, could reach an object, with the objects widened by
the float32 rounding of the shader's arithmetic. A tile wrongly called sky would change the image,
so `tests/test_sky_tiles.py` checks every pixel that hits something against the float64 reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TILE = 16  # pixels; four of llvmpipe's 4x4 blocks on a side
MARGIN_PX = 1.0  # each tile is widened by this many pixels on every side
REL_ERROR = 1e-5  # float32 rounding of positions and of the intersection, relative, with a wide margin

Rect = tuple[int, int, int, int]  # x, y, width, height in GL pixels (y = 0 is the bottom row)


@dataclass(frozen=True)
class SkyTiles:
    """`hit[ty, tx]`: whether tile (tx, ty) may see an object (ty counts from the bottom, as GL does)."""

    width: int
    height: int
    hit: np.ndarray
    tile: int = TILE

    def rects(self, hit: bool) -> list[Rect]:
        """The tiles of one kind as few rectangles: runs along each tile row, merged with the run
        below when they span the same columns."""
        mask = self.hit if hit else ~self.hit
        out: list[list[int]] = []  # x0, x1, y0, y1 in tiles
        open_runs: dict[tuple[int, int], list[int]] = {}  # runs that reach the row below, by columns
        for ty, row in enumerate(mask):
            edges = np.flatnonzero(np.diff(np.concatenate(([0], row.astype(np.int8), [0]))))
            runs: dict[tuple[int, int], list[int]] = {}
            for x0, x1 in zip(edges[::2], edges[1::2], strict=True):
                key = (int(x0), int(x1))
                run = open_runs.get(key)
                if run is None:
                    run = [key[0], key[1], ty, ty + 1]
                    out.append(run)
                else:
                    run[3] = ty + 1
                runs[key] = run
            open_runs = runs
        t = self.tile
        return [
            (x0 * t, y0 * t, min(x1 * t, self.width) - x0 * t, min(y1 * t, self.height) - y0 * t)
            for x0, x1, y0, y1 in out
        ]

    @property
    def sky_fraction(self) -> float:
        return 1.0 - float(np.mean(self.hit)) if self.hit.size else 0.0


def _image_coords(edges_px: np.ndarray, size: int, scale: float) -> np.ndarray:
    """The shader's image-plane coordinate of a pixel coordinate p (camera.glsl: (2p/size - 1) scale)."""
    return (2.0 * edges_px / size - 1.0) * scale


def sky_tiles(
    camera_position,
    basis: tuple[np.ndarray, np.ndarray, np.ndarray],
    tan_half_fov: float,
    width: int,
    height: int,
    sphere_centres: np.ndarray,
    sphere_radii: np.ndarray,
    plane_normals: np.ndarray,
    plane_points: np.ndarray,
    origin=None,
    tile: int = TILE,
) -> SkyTiles:
    """Classify the tiles of a `width` x `height` target for the pinhole camera of camera.glsl:
    the ray through fragment coordinate (px, py) has direction f + x r + y u with
    x = (2 px / W - 1)(W / H) tan, y = (2 py / H - 1) tan, and (r, u, f) orthonormal.

    `origin` is where the shader's frame is (the camera when positions are rebased, else 0): it
    only scales the rounding allowance."""
    f, r, u = (np.asarray(v, dtype=np.float64) for v in basis)
    cam = np.asarray(camera_position, dtype=np.float64)
    origin = cam if origin is None else np.asarray(origin, dtype=np.float64)
    ntx, nty = -(-width // tile), -(-height // tile)
    # each tile's widened range of image-plane x (columns) and y (rows)
    x0 = _image_coords(np.arange(ntx) * tile - MARGIN_PX, width, width / height * tan_half_fov)
    x1 = _image_coords(np.minimum((np.arange(ntx) + 1) * tile, width) + MARGIN_PX, width, width / height * tan_half_fov)
    y0 = _image_coords(np.arange(nty) * tile - MARGIN_PX, height, tan_half_fov)
    y1 = _image_coords(np.minimum((np.arange(nty) + 1) * tile, height) + MARGIN_PX, height, tan_half_fov)
    hit = np.zeros((nty, ntx), dtype=bool)
    everything = np.ones_like(hit)

    # Planes: the ray hits n.(p - q) = 0 at t > 0 iff s (n.d) < 0, s = n.(cam - q); n.d is linear in (x, y),
    # so its least value over a tile's rectangle is at the corners, one axis at a time.
    for n, q in zip(np.asarray(plane_normals).reshape(-1, 3), np.asarray(plane_points).reshape(-1, 3), strict=True):
        s = float(n @ (cam - q))
        allowance = REL_ERROR * (abs(n @ (origin - q)) + abs(n @ (cam - origin))) + 1e-30
        if abs(s) <= allowance:  # the camera (numerically) on the plane: either side may be hit
            return SkyTiles(width, height, everything, tile)
        a, b, c = s * (n @ f), s * (n @ r), s * (n @ u)
        least = a + np.minimum(b * x0, b * x1)[None, :] + np.minimum(c * y0, c * y1)[:, None]
        # n.d is formed in float32 from a unit direction: allow 1e-5 of |d| = |(x, y, 1)| (at most ~|x| + |y| + 1)
        slack = (
            REL_ERROR * abs(s) * (1.0 + np.maximum(abs(x0), abs(x1))[None, :] + np.maximum(abs(y0), abs(y1))[:, None])
        )
        hit |= least < slack

    # Spheres: a tile's rays fill the pyramid x0 z <= x <= x1 z, y0 z <= y <= y1 z (camera coordinates,
    # z along f; the four inequalities also force z >= 0). A sphere that lies wholly outside one of the
    # four side planes misses every ray of the tile; the x planes depend only on the tile's column and
    # the y planes only on its row, so the tiles a sphere may touch are a product, and all spheres'
    # products add up as one matrix product.
    centres = np.asarray(sphere_centres, dtype=np.float64).reshape(-1, 3)
    if len(centres):
        rel = centres - cam
        scale = np.linalg.norm(rel, axis=1) + np.linalg.norm(centres - origin, axis=1) + np.linalg.norm(cam - origin)
        R = np.asarray(sphere_radii, dtype=np.float64) * (1.0 + REL_ERROR) + REL_ERROR * scale
        cx, cy, cz = rel @ r, rel @ u, rel @ f
        ahead = cz + R > 0.0  # a sphere wholly behind the eye is never hit (d.f = 1 > 0)
        cx, cy, cz, R = cx[ahead, None], cy[ahead, None], cz[ahead, None], R[ahead, None]

        def within(c: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
            # signed distances of the centre inside the planes c = lo z and c = hi z, each >= -R
            return (c - lo * cz >= -R * np.sqrt(1.0 + lo * lo)) & (hi * cz - c >= -R * np.sqrt(1.0 + hi * hi))

        columns, rows = within(cx, x0[None, :], x1[None, :]), within(cy, y0[None, :], y1[None, :])
        hit |= (rows.T.astype(np.float32) @ columns.astype(np.float32)) > 0.0
    return SkyTiles(width, height, hit, tile)


def clip_rows(rects: list[Rect], rows: list[tuple[int, int]]) -> list[Rect]:
    """`rects` cut to the row ranges [y0, y1) of `rows` (the window's bands)."""
    out = []
    for y0, y1 in rows:
        for x, y, w, h in rects:
            a, b = max(y, y0), min(y + h, y1)
            if a < b:
                out.append((x, a, w, b - a))
    return out
