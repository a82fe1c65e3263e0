"""The GPU path: upload the scene, draw the ray-tracing quad into a float target, read it back.

`GpuRenderer` owns one context's GL objects (compiled programs, the quad, the presenter, targets);
its `draw` serves the window and headless renders alike, only the target differs.  Each
`TracerProgram` (tracer_program.py) is one compiled raytrace.frag for one ShaderConfig.
"""

from __future__ import annotations

from dataclasses import asdict, replace

import numpy as np

from ..core.fly_camera import FlyCamera
from ..core.rules import VIEWS
from ..core.scene import Scene, Vec3
from ..core.schedule import Bands, Sampling, passes
from ..errors import UserError
from .env_upload import EnvTextureCache
from .mesh_upload import MeshBufferCache
from .objects import FullscreenQuad, RenderTarget
from .presenter import Presenter
from .shader_source import MAX_ARRAY_SPHERES, ShaderConfig, environment_fields
from .tiles import FULL, Rect, ScreenTiles, TileClass, clip_rows, screen_tiles
from .tracer_program import TracerProgram, full_config, tile_class_of

MAX_TILE_PROGRAMS = 24  # compiled screen-tile programs kept per renderer; the least recently drawn go first


class GpuRenderer:
    """Owns the GL objects of one context: the quad, the tracer programs (cached per config), the
    presenter and the targets it makes; `active` is the program drawing now."""

    def __init__(
        self,
        scene: Scene,
        general: bool = False,
        naive_intersect: bool = False,
        prune: bool = True,
        rebase: bool = True,
        view: str = "shaded",
        double: bool = False,
    ) -> None:
        self.general = general
        self.double = double
        self.prune = prune
        self.rebase = rebase
        self.view = VIEWS.index(view)
        self.naive_intersect = naive_intersect
        self.quad = FullscreenQuad()
        self._meshes = MeshBufferCache()  # one upload of the meshes for all programs
        self._env = EnvTextureCache()  # and of the environment map
        self._programs: dict[ShaderConfig, TracerProgram] = {}
        self._presenter: Presenter | None = None
        self._tiles: tuple[Scene, tuple, ScreenTiles] | None = None  # scene, view, its tiles
        self._wanted: set[ShaderConfig] = set()  # tile programs needed once (compiled when needed again)
        self._last_tiles: ScreenTiles | None = None  # the tiles of the last draw
        self._draws = 0  # draws so far, and the last one each program drew in
        self._drawn_at: dict[ShaderConfig, int] = {}
        self.compiled_last_draw = False
        try:
            self.active = self._program_for(scene, self.view)
        except Exception:  # a failed compile must not leak the quad
            self.quad.delete()
            raise
        self.scene = scene

    def config_for(self, scene: Scene, view: int | None = None) -> ShaderConfig:
        view = self.view if view is None else view
        if self.double and len(scene.spheres) > MAX_ARRAY_SPHERES:
            raise UserError(
                f"{scene.source}: --double: the float64 shader holds at most {MAX_ARRAY_SPHERES} "
                f"spheres, the scene has {len(scene.spheres)}"
            )
        if self.general:  # every feature on, the scene's environment map (none: today's shader), file materials
            config = ShaderConfig.general(self.naive_intersect, view, self.double)
            own = ShaderConfig.for_scene(scene)
            if own.mesh_materials or own.mesh_smooth:  # file materials, smooth meshes: the general shader's variant
                config = replace(config, mesh_materials=own.mesh_materials, mesh_smooth=own.mesh_smooth)
            return replace(config, **environment_fields(scene))
        return ShaderConfig.for_scene(scene, self.naive_intersect, view, self.double)

    def _program_for(self, scene: Scene, view: int) -> TracerProgram:
        return self._compiled(scene, self.config_for(scene, view))

    def _compiled(self, scene: Scene, config: ShaderConfig) -> TracerProgram:
        program = self._programs.get(config)
        if program is None:
            program = TracerProgram(scene, config, self.quad, self.prune, self.rebase, self._meshes, self._env)
            self._programs[config] = program
        elif program.scene is not scene:
            program.set_scene(scene)
        return program

    def compiles_for(self, scene: Scene) -> bool:
        """Whether set_scene(scene) has to compile another shader variant (not yet in the cache)."""
        return self.config_for(scene) not in self._programs

    def set_scene(self, scene: Scene) -> None:
        """Switch scenes; a new feature set compiles once, a known one reuses its program.
        If the compile fails the renderer keeps its previous scene."""
        self.active = self._program_for(scene, self.view)
        self.scene = scene

    def set_view(self, view: str) -> None:
        """Switch the debug view (compiled once per view, then cached); a failure keeps the old view."""
        index = VIEWS.index(view)
        self.active = self._program_for(self.scene, index)
        self.view = index

    def draw(
        self,
        camera: FlyCamera,
        lights: tuple[Vec3, ...],
        target: RenderTarget,
        sampling: Sampling | None = None,
        bands: Bands | None = None,
    ) -> None:
        """One sample per pixel of `target` (only the rows of `bands`, if given). Each class of screen
        tiles is drawn by the tracer compiled for it (screen_tiles.py: the same values, without the
        cost of code that cannot matter there on llvmpipe; docs/performance.md)."""
        rows = bands.rows(target.height) if bands is not None else None
        for program, rects in self._tile_draws(camera, target.width, target.height):
            rects = clip_rows(rects, rows) if rows is not None else rects
            if rects:
                program.draw(camera, lights, target, sampling, rects)

    def _tile_draws(self, camera: FlyCamera, width: int, height: int) -> list[tuple[TracerProgram, list[Rect]]]:
        """(program, rectangles) to draw. A class's own program is compiled once the class is needed
        in two draws in a row of an unchanged view (a one-off render or a moving camera compiles
        nothing more), at most one per draw; until then a compiled program whose class covers it draws
        its tiles, else the full tracer."""
        self.compiled_last_draw = False
        if self.active.config.counts_are_uniforms:  # the general shader leaves nothing out, by design
            return [(self.active, [(0, 0, width, height)])]
        tiles = self.tiles_for(camera, width, height)
        still, self._last_tiles = tiles is self._last_tiles, tiles
        draws: dict[ShaderConfig, tuple[TracerProgram, list[Rect]]] = {}
        for tile_class, rects in tiles.rects():
            program = self._tile_program(tile_class, compile_now=still and not self.compiled_last_draw)
            draws.setdefault(program.config, (program, []))[1].extend(rects)
        self._draws += 1
        for config in draws:
            self._drawn_at[config] = self._draws
        self._evict(keep=draws)
        return list(draws.values())

    def tile_draws(self, camera: FlyCamera, width: int, height: int) -> list[tuple[TracerProgram, list[Rect]]]:
        """What draw() would draw now: each program with its screen rectangles (for timing the tile
        classes one by one, tests/env_cost.py --classes; call prepare() first so that none is missing)."""
        return self._tile_draws(camera, width, height)

    def _evict(self, keep) -> None:
        """Delete the least recently drawn tile programs beyond MAX_TILE_PROGRAMS (a long session's
        still views would otherwise keep every class program they ever compiled)."""
        tile = [c for c in self._programs if tile_class_of(c) != FULL and c not in keep]
        for config in sorted(tile, key=lambda c: self._drawn_at.get(c, 0))[: max(0, len(tile) - MAX_TILE_PROGRAMS)]:
            self._programs.pop(config).delete()
            self._drawn_at.pop(config, None)
        if len(self._wanted) > 8 * MAX_TILE_PROGRAMS:  # classes seen once and never again
            self._wanted.clear()

    def _tile_program(self, tile_class: TileClass, compile_now: bool) -> TracerProgram:
        base = self.active.config
        config = replace(base, **asdict(tile_class))
        program = self._programs.get(config)
        if program is None and compile_now and config in self._wanted:
            program = self._compiled(self.scene, config)
            self.compiled_last_draw = True
        if program is None:
            self._wanted.add(config)
            covering = [
                p for c, p in self._programs.items() if full_config(c) == base and tile_class_of(c).covers(tile_class)
            ]
            program = min(covering, key=lambda p: p.config == base) if covering else self.active  # the full one last
        if program.scene is not self.scene:
            program.set_scene(self.scene)
        return program

    def prepare(self, camera: FlyCamera, width: int, height: int) -> None:
        """Compile every tile program this view needs (the benchmark calls it, so no frame it times compiles)."""
        if not self.active.config.counts_are_uniforms:
            for tile_class, _ in self.tiles_for(camera, width, height).rects():
                self._compiled(self.scene, replace(self.active.config, **asdict(tile_class)))

    def tiles_for(self, camera: FlyCamera, width: int, height: int) -> ScreenTiles:
        """The screen tiles of this scene seen from `camera`, classified (cached for an unchanged view)."""
        key = (tuple(camera.position), camera.yaw, camera.pitch, camera.fov, width, height, self.active.config.bvh)
        if self._tiles is None or self._tiles[0] is not self.scene or self._tiles[1] != key:
            tiles = screen_tiles(
                self.scene,
                self.active.arrays,
                camera.position,
                camera.basis(),
                camera.tan_half_fov,
                width,
                height,
                origin=camera.position if self.rebase else np.zeros(3),
                # a BVH tests every sphere it meets; without pruning, zero-weight children are traced too
                name_primitives=not self.active.config.bvh and self.prune,
            )
            self._tiles = (self.scene, key, tiles)
        return self._tiles[2]

    def new_target(self, width: int, height: int) -> RenderTarget:
        """A float render target of this context (the caller deletes it)."""
        return RenderTarget(width, height)

    def present(self, target: RenderTarget, width: int, height: int) -> None:
        if self._presenter is None:
            self._presenter = Presenter(self.quad)
        render = self.scene.render  # [render] exposure and tone_map: display only
        self._presenter.draw(target, width, height, exposure=render.exposure, tone_map=render.tone_map)

    def accumulate(
        self, camera: FlyCamera, lights: tuple[Vec3, ...], target: RenderTarget, samplings: list[Sampling]
    ) -> None:
        """Draw `samplings` in order into `target`: their running mean (core.schedule.passes makes the list)."""
        for sampling in samplings:
            self.draw(camera, lights, target, sampling)

    def render(
        self,
        camera: FlyCamera,
        lights: tuple[Vec3, ...],
        width: int,
        height: int,
        spp: int = 1,
        seed: int = 0,
        jitter: bool | None = None,
        progressive: bool = False,
        first_sample: int = 0,
    ) -> np.ndarray:
        """One offscreen image as float32 (H, W, 3) linear radiance, the mean of `spp` samples per pixel
        (core.schedule.passes: jittered when spp > 1 unless `jitter` says otherwise; `progressive`: the
        window's scheme; `first_sample`: samples first_sample.. of the longer sequence)."""
        target = RenderTarget(width, height)
        try:
            self.accumulate(camera, lights, target, passes(spp, seed, jitter, progressive, first_sample))
            return target.read()
        finally:
            target.delete()

    def delete(self) -> None:
        for program in self._programs.values():
            program.delete()
        self._programs.clear()
        if self._presenter:
            self._presenter.delete()
        self._meshes.delete()
        self._env.delete()
        self.quad.delete()
