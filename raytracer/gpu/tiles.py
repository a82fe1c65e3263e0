"""What each screen tile's rays can reach, so that each tile is drawn by a tracer that tests only that.

llvmpipe runs every statement of the tracer for all 8 lanes of a SIMD group: an `if` skips nothing, so
a pixel whose primary ray misses everything still pays a whole pass of the ray-tree loop, and a pixel
of the ground still pays for the glass code (docs/performance.md, "Screen tiles"). The rasteriser,
though, does skip what is not drawn. So the renderer draws each class of 16x16 tiles with the tracer
compiled for that class: the primitives its primary rays may hit (`primary_*`), those its secondary
rays may hit (`child_*`), and whether it can shade glass. A class that tests a primitive for nothing
gives exactly the full tracer's value (a primitive a ray cannot hit is never its closest hit), so
images stay bit for bit the same; `tests/test_screen_tiles.py` checks both the classification, against
float64 ray casting, and the images. Nothing here needs GL.

Conservative, in float64: a tile's rays are taken through its rectangle widened by `MARGIN_PX` pixels
(jitter included), objects are widened by the float32 rounding of the shader (`REL_ERROR`). The only
secondary rays a class restricts are the reflections off a plane, which can reach only the spheres
whose mirror images lie in the tile's pyramid; anything else that spawns rays (a reflective or
transparent sphere, a reflection that reaches one or another reflective plane, indirect light at any
max_bounces) makes the tile FULL. Meshes are taken as the spheres about their bounding boxes
(SceneArrays.mesh_centres, mesh_radii): a tile whose primary rays or plane reflections may reach one is
FULL, the only class whose closest-hit rays test meshes (shadow rays always test them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TILE = 16  # pixels; four of llvmpipe's 4x4 blocks on a side
MARGIN_PX = 1.0  # each tile is widened by this many pixels on every side
REL_ERROR = 1e-5  # float32 rounding of positions and of the intersection, relative, with a wide margin
MAX_CLASSES = 6  # distinct tile programs per view; smaller classes are merged into their union
MASK_BITS = 31  # primitives a class names one by one (bits of a positive GLSL int literal)
FAR_HEIGHTS = 100.0  # a plane hit farther than this many eye heights away keeps its tile FULL

Rect = tuple[int, int, int, int]  # x, y, width, height in GL pixels (y = 0 is the bottom row)
ALL = -1  # every primitive


@dataclass(frozen=True)
class TileClass:
    """What a tile's tracer tests: bit i of a mask names sphere i / plane i (ALL: every one)."""

    primary_spheres: int = ALL
    primary_planes: int = ALL
    child_spheres: int = ALL
    child_planes: int = ALL
    shades_glass: bool = True

    @property
    def is_full(self) -> bool:
        return self == FULL

    def covers(self, other: TileClass) -> bool:
        """Whether this class's tracer is right for the other's tiles too (it tests all they test)."""
        return self.union(other) == self

    def union(self, other: TileClass) -> TileClass:
        """A class valid for the tiles of both (it tests what either tests)."""
        return TileClass(
            self.primary_spheres | other.primary_spheres,
            self.primary_planes | other.primary_planes,
            self.child_spheres | other.child_spheres,
            self.child_planes | other.child_planes,
            self.shades_glass or other.shades_glass,
        )


FULL = TileClass()
SKY = TileClass(0, 0, 0, 0, False)


def _runs(mask: np.ndarray, width: int, height: int, tile: int) -> list[Rect]:
    """The True tiles of `mask` as few rectangles: runs along each tile row, merged with the run
    below when they span the same columns."""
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
    return [
        (x0 * tile, y0 * tile, min(x1 * tile, width) - x0 * tile, min(y1 * tile, height) - y0 * tile)
        for x0, x1, y0, y1 in out
    ]


@dataclass(frozen=True)
class ScreenTiles:
    """`index[ty, tx]`: the class of tile (tx, ty) in `classes` (ty counts from the bottom, as GL does)."""

    width: int
    height: int
    index: np.ndarray
    classes: tuple[TileClass, ...]
    tile: int = TILE

    @property
    def hit(self) -> np.ndarray:
        """Tiles whose primary rays may hit something."""
        sky = [k for k, c in enumerate(self.classes) if c == SKY]
        return ~np.isin(self.index, sky)

    @property
    def sky_fraction(self) -> float:
        return 1.0 - float(np.mean(self.hit)) if self.index.size else 0.0

    def rects(self) -> list[tuple[TileClass, list[Rect]]]:
        """Each class with its tiles as rectangles (worked out once)."""
        if "_rects" not in self.__dict__:  # frozen: set past __setattr__, as functools.cached_property does
            runs = [_runs(self.index == k, self.width, self.height, self.tile) for k in range(len(self.classes))]
            object.__setattr__(self, "_rects", list(zip(self.classes, runs, strict=True)))
        return self.__dict__["_rects"]

    def fractions(self) -> dict[TileClass, float]:
        return {c: float(np.mean(self.index == k)) for k, c in enumerate(self.classes)}

    def merged(self, limit: int = MAX_CLASSES) -> ScreenTiles:
        """At most `limit` classes: the two smallest classes of one kind (secondary rays restricted or
        not) become their union (valid for both, since testing more primitives changes no hit) until
        few enough are left."""
        classes, index = list(self.classes), self.index.copy()
        while len(classes) > limit:
            sizes = sorted((int(np.sum(index == k)), k) for k, c in enumerate(classes) if c != SKY)
            pair = next(
                (
                    (a, b)
                    for i, (_, a) in enumerate(sizes)
                    for _, b in sizes[i + 1 :]
                    if _kind(classes[a]) == _kind(classes[b])
                ),
                None,
            )
            if pair is None:
                break
            a, b = pair
            classes[a] = classes[a].union(classes[b])
            index[index == b] = a
            index[index > b] -= 1
            del classes[b]
        return ScreenTiles(self.width, self.height, index, tuple(classes), self.tile)


def _kind(c: TileClass) -> bool:
    return c.child_spheres == ALL


def _image_coords(edges_px: np.ndarray, size: int, scale: float) -> np.ndarray:
    """The shader's image-plane coordinate of a pixel coordinate p (camera.glsl: (2p/size - 1) scale)."""
    return (2.0 * edges_px / size - 1.0) * scale


def _bits(mask: np.ndarray) -> np.ndarray:
    """Per tile, the set bits of a (count, ...) bool array as an int mask."""
    weights = (1 << np.arange(mask.shape[0], dtype=np.int64)).reshape((-1,) + (1,) * (mask.ndim - 1))
    return (mask.astype(np.int64) * weights).sum(axis=0)


def screen_tiles(
    scene,
    arrays,
    camera_position,
    basis: tuple[np.ndarray, np.ndarray, np.ndarray],
    tan_half_fov: float,
    width: int,
    height: int,
    origin=None,
    name_primitives: bool = True,
    tile: int = TILE,
) -> ScreenTiles:
    """Classify the tiles of a `width` x `height` target for the pinhole camera of camera.glsl: the
    ray through fragment coordinate (px, py) has direction f + x r + y u with x = (2 px / W - 1)(W / H)
    tan, y = (2 py / H - 1) tan, and (r, u, f) orthonormal. `arrays` holds the scene's float64
    geometry (scene_upload.SceneArrays); `origin` is where the shader's frame is (the camera when
    positions are rebased, else 0): it only scales the rounding allowance. Without `name_primitives`
    (a BVH tracer, which tests every sphere it meets) only sky tiles are told apart."""
    f, r, u = (np.asarray(v, dtype=np.float64) for v in basis)
    cam = np.asarray(camera_position, dtype=np.float64)
    origin = cam if origin is None else np.asarray(origin, dtype=np.float64)
    ntx, nty = -(-width // tile), -(-height // tile)
    # each tile's widened range of image-plane x (columns) and y (rows)
    aspect = width / height * tan_half_fov
    x0 = _image_coords(np.arange(ntx) * tile - MARGIN_PX, width, aspect)
    x1 = _image_coords(np.minimum((np.arange(ntx) + 1) * tile, width) + MARGIN_PX, width, aspect)
    y0 = _image_coords(np.arange(nty) * tile - MARGIN_PX, height, tan_half_fov)
    y1 = _image_coords(np.minimum((np.arange(nty) + 1) * tile, height) + MARGIN_PX, height, tan_half_fov)
    d_max = 1.0 + np.maximum(abs(x0), abs(x1))[None, :] + np.maximum(abs(y0), abs(y1))[:, None]  # >= |(x, y, 1)|
    everything = ScreenTiles(width, height, np.zeros((nty, ntx), dtype=np.int64), (FULL,), tile)

    def in_pyramid(centres: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """(columns, rows): sphere k may meet the rays of tile (tx, ty) only if columns[k, tx] and
        rows[k, ty]. A tile's rays fill the pyramid x0 z <= x <= x1 z, y0 z <= y <= y1 z (camera
        coordinates, z along f; the four also force z >= 0): a sphere wholly outside one side plane
        misses them all, and the x planes depend only on the column, the y planes only on the row.
        None when one sphere holds the eye (every tile)."""
        rel = centres - cam
        cx, cy, cz = (rel @ v for v in (r, u, f))
        if np.any(np.einsum("ij,ij->i", rel, rel) <= radii * radii):
            return None
        cx, cy, cz, radii = cx[:, None], cy[:, None], cz[:, None], radii[:, None]
        ahead = cz + radii > 0.0  # a sphere wholly behind the eye is never hit (d.f = 1 > 0)

        def within(c: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
            # signed distances of the centre inside the planes c = lo z and c = hi z, each >= -R
            inside_lo = c - lo * cz >= -radii * np.sqrt(1.0 + lo * lo)
            return ahead & inside_lo & (hi * cz - c >= -radii * np.sqrt(1.0 + hi * hi))

        return within(cx, x0[None, :], x1[None, :]), within(cy, y0[None, :], y1[None, :])

    # Planes: the ray hits n.(p - q) = 0 at t > 0 iff s (n.d) < 0, s = n.(cam - q); n.d is linear in
    # (x, y), so its extremes over a tile's rectangle are at the corners, one axis at a time.
    planes = list(
        zip(
            np.asarray(arrays.plane_normals).reshape(-1, 3), np.asarray(arrays.plane_points).reshape(-1, 3), strict=True
        )
    )
    plane_hit, plane_far = [], []  # per plane: may be hit; some of its hits may lie beyond FAR_HEIGHTS |s|
    for n, q in planes:
        s = float(n @ (cam - q))
        # the shader forms s as n.ro + w in float32: w = n.(origin - q) rounds relatively, but n.ro
        # (ro = cam - origin, 0 when rebased) errs by its terms' sizes, however much they cancel
        allowance = REL_ERROR * (abs(n @ (origin - q)) + np.abs(n) @ np.abs(cam - origin)) + 1e-30
        if abs(s) <= allowance:  # the eye (numerically) on the plane: either side may be hit
            return everything
        a, b, c = s * (n @ f), s * (n @ r), s * (n @ u)
        least = a + np.minimum(b * x0, b * x1)[None, :] + np.minimum(c * y0, c * y1)[:, None]
        most = a + np.maximum(b * x0, b * x1)[None, :] + np.maximum(c * y0, c * y1)[:, None]
        slack = REL_ERROR * abs(s) * d_max  # n.d is formed in float32 from a unit direction
        plane_hit.append(least < slack)
        # every ray of the tile meets the plane with |n.d| >= -most/|s|, so at t <= s^2 |d| / -most
        plane_far.append(~(most < 0.0) | (s * s * d_max > -most * FAR_HEIGHTS * abs(s)))

    radii = np.asarray(arrays.sphere_radii, dtype=np.float64)
    centres = np.asarray(arrays.sphere_centres, dtype=np.float64).reshape(-1, 3)
    scale = (
        np.linalg.norm(centres - cam, axis=1) + np.linalg.norm(centres - origin, axis=1) + np.linalg.norm(cam - origin)
    )
    inflated = radii * (1.0 + REL_ERROR) + REL_ERROR * scale
    pyramid = in_pyramid(centres, inflated) if len(centres) else (np.zeros((0, ntx), bool), np.zeros((0, nty), bool))
    if pyramid is None:
        return everything
    columns, rows = pyramid
    # meshes: their bounding spheres, widened as the spheres are; a tile that may see one is FULL
    m_centres = np.asarray(arrays.mesh_centres, dtype=np.float64).reshape(-1, 3)
    m_scale = np.linalg.norm(m_centres - cam, axis=1) + np.linalg.norm(m_centres - origin, axis=1)
    m_inflated = np.asarray(arrays.mesh_radii) * (1.0 + REL_ERROR) + REL_ERROR * (
        m_scale + np.linalg.norm(cam - origin)
    )
    m_pyramid = in_pyramid(m_centres, m_inflated) if len(m_centres) else (np.zeros((0, ntx)), np.zeros((0, nty)))
    if m_pyramid is None:
        return everything
    sees_mesh = (m_pyramid[1].T.astype(np.float32) @ m_pyramid[0].astype(np.float32)) > 0.0  # (nty, ntx)
    any_plane = np.logical_or.reduce(plane_hit) if planes else np.zeros((nty, ntx), dtype=bool)
    if len(centres) > MASK_BITS or not name_primitives:  # only sky tiles are told apart
        hit = any_plane | sees_mesh | ((rows.T.astype(np.float32) @ columns.astype(np.float32)) > 0.0)
        return ScreenTiles(width, height, hit.astype(np.int64), (SKY, FULL), tile)

    spheres, planes_s = scene.spheres, scene.planes
    glass = np.array([o.transparency > 0.0 for o in spheres], dtype=bool)
    spawns = glass | np.array([o.reflectivity > 0.0 for o in spheres], dtype=bool)  # its hits spawn rays
    mirror = np.array([o.reflectivity > 0.0 for o in planes_s], dtype=bool)
    p_spheres = rows[:, :, None] & columns[:, None, :]  # (N, nty, ntx)
    p_planes = np.array(plane_hit, dtype=bool).reshape(len(planes), nty, ntx)
    c_spheres = np.zeros_like(p_spheres)
    c_planes = np.zeros_like(p_planes)
    full = sees_mesh.copy()
    bounces = scene.render.max_bounces > 0
    if scene.render.indirect:  # indirect rays leave every surface in any direction, at max_bounces 0 too
        full |= p_spheres.any(axis=0) | p_planes.any(axis=0)
    if bounces:
        full |= (p_spheres & spawns[:, None, None]).any(axis=0)
        for j, (n, q) in enumerate(planes):
            if not mirror[j]:
                continue
            # a reflection off plane j meets a sphere only if the primary ray's line, past the plane,
            # meets its mirror image; the reflection starts as far off as float32 places a far hit
            images = centres - 2.0 * ((centres - q) @ n)[:, None] * n[None, :]
            reach = in_pyramid(images, inflated + REL_ERROR * FAR_HEIGHTS * abs(float(n @ (cam - q))))
            on_j = p_planes[j]
            full |= on_j & plane_far[j]
            if len(m_centres):  # a reflection that may reach a mesh: FULL
                m_images = m_centres - 2.0 * ((m_centres - q) @ n)[:, None] * n[None, :]
                m_reach = in_pyramid(m_images, m_inflated + REL_ERROR * FAR_HEIGHTS * abs(float(n @ (cam - q))))
                full |= on_j & (True if m_reach is None else (m_reach[1].T.astype(np.float32) @ m_reach[0]) > 0.0)
            if reach is None:
                full |= on_j
                continue
            c_spheres |= (reach[1][:, :, None] & reach[0][:, None, :]) & on_j[None]
            others = np.arange(len(planes)) != j
            c_planes |= others[:, None, None] & on_j[None]
        full |= (c_spheres & spawns[:, None, None]).any(axis=0) | (c_planes & mirror[:, None, None]).any(axis=0)

    keys = np.stack(
        [
            _bits(p_spheres),
            _bits(p_planes),
            _bits(c_spheres),
            _bits(c_planes),
            ((p_spheres | c_spheres) & glass[:, None, None]).any(axis=0),
        ]
    )
    keys[:, full] = -1  # (testing only what a FULL tile's primary rays may hit made those tiles 1.05-1.18x slower)
    found, index = np.unique(keys.reshape(5, -1), axis=1, return_inverse=True)
    classes = [
        FULL if k[0] == -1 else TileClass(int(k[0]), int(k[1]), int(k[2]), int(k[3]), bool(k[4])) for k in found.T
    ]
    index = index.reshape(nty, ntx)
    return ScreenTiles(width, height, index, tuple(classes), tile).merged()


def clip_rows(rects: list[Rect], rows: list[tuple[int, int]]) -> list[Rect]:
    """`rects` cut to the row ranges [y0, y1) of `rows` (the window's bands)."""
    out = []
    for y0, y1 in rows:
        for x, y, w, h in rects:
            a, b = max(y, y0), min(y + h, y1)
            if a < b:
                out.append((x, a, w, b - a))
    return out
