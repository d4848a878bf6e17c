"""The cel-shading pipeline: Lander's 1D shade table, surface colour, outlines, anti-aliasing.

``CelRenderer(ctx).render(mesh, key, table, params) -> RenderResult``. The renderer assumes a
current context (see ``renderer.gl.context``) and is used from one thread.

Geometry passes, into a G-buffer (``renderer.gl.gbuffer``; multisampled when MSAA is on,
supersampled by ``params.supersample``) that holds per sample only what the shade table does
not change:
  1. cel: u = max(N·L, 0) (or half-Lambert), fwidth(u), surface × light, specular/rim bands
  2. crease, material and boundary lines: screen-space quads from a geometry shader,
     depth-tested with a small pull towards the camera so only visible edges show
  3. silhouettes: by default from edge adjacency (see silhouette_edges.geom), or Lander's
     back-face lines, or an inverted hull
then one full-screen pass, the only one that reads the table:
  4. composite: per sample texel floor(u W) of the table × surface (+ extras), or the line
     colour; average of the samples and supersamples, over the background in linear light,
     sRGB encode into an RGBA8 target that is read back top row first.

G-buffers are kept (a small LRU) by (mesh key, params): the table is not a parameter, so a
request that changes only the ramp finds its G-buffer and runs pass 4 alone (Lander: "I only
need to update the table"); its cost is O(pixels × samples), independent of the triangles.
"""

import math
import re
import time
from collections import OrderedDict
from importlib import resources

import moderngl
import numpy as np

from renderer.gl.cache import DEFAULT_MAX_BYTES, GpuMesh, MeshCache
from renderer.gl.errors import GpuAllocationError
from renderer.gl.gbuffer import (
    DEFAULT_GBUFFER_BYTES,
    GBuffer,
    GBufferCache,
    allocate,
    describe,
    max_samples,
)
from renderer.gl.result import RenderResult, Timings
from renderer.ramp.color import srgb_to_linear
from renderer.render import styles, targets

# The G-buffer records a line sample's kind by its index in LINE_KINDS; the composite colours it.
from renderer.render.params import LINE_KINDS, RampDocument, RenderParams, linear_rgb
from renderer.render.scene import Frame, frame

# Lines lie on the surface they outline; pulling them towards the camera by this fraction of
# the bounding radius wins the depth test against their own faces without showing edges that
# are really hidden.
LINE_PULL = 0.004
HULL_PUSH = 0.002  # clip-space depth push of the inverted hull, times w
MAX_ATLAS_WIDTH = 4096  # material_ramps: past this common width, rows are resampled


__all__ = ["CelRenderer", "GLError", "RenderResult"]


class GLError(RuntimeError):
    pass


def _shader_source(
    name: str, defines: dict[str, int] | None = None, chunks: dict[str, str | None] | None = None
) -> str:
    """A shader's text with its ``#include "file"`` lines replaced by the files (or, for a
    name in ``chunks``, by the file given there, None for nothing: styles.glsl's "style.glsl"
    is the render's style's chunk) and ``defines`` after its ``#version``."""
    text = resources.files("renderer.shaders").joinpath(name).read_text(encoding="utf-8")

    def include(m: re.Match) -> str:
        file = m.group(1)
        if chunks is not None and file in chunks:
            chunk = chunks[file]
            return "" if chunk is None else _shader_source(chunk, chunks=chunks)
        return _shader_source(file, chunks=chunks)

    text = re.sub(r'^#include "([^"]+)"\s*$', include, text, flags=re.MULTILINE)
    if defines:
        version, rest = text.split("\n", 1)
        text = "\n".join([version, *(f"#define {k} {v}" for k, v in defines.items()), rest])
    return text


#: the cel pass's uniforms that switch code on or off, compiled in as constants
#: (``CelRenderer._cel_program``)
CEL_SWITCHES = (
    "u_vertex_shading",
    "u_mapping",
    "u_ortho",
    "u_aux",
    "u_spec_on",
    "u_rim_on",
    "u_use_texture",
    "u_use_vcolor",
)


def _constants(source: str, consts: dict[str, int]) -> str:
    """``source`` with each ``uniform int NAME;`` of ``consts`` declared ``const int NAME = v;``
    instead (the shader's text stays the one source of its logic)."""
    for name, value in consts.items():
        source = re.sub(
            rf"^uniform int {name};", f"const int {name} = {int(value)};", source, flags=re.M
        )
    return source


def _uniform(prog: moderngl.Program, name: str) -> moderngl.Uniform:
    """``prog[name]``, which moderngl types as any member (uniform, block, attribute,
    varying), as the uniform it is here."""
    member = prog[name]
    assert isinstance(member, moderngl.Uniform), f"{name} is not a uniform"
    return member


class CelRenderer:
    def __init__(
        self,
        ctx: moderngl.Context,
        cache_bytes: int = DEFAULT_MAX_BYTES,
        gbuffer_bytes: int = DEFAULT_GBUFFER_BYTES,
    ):
        self.ctx = ctx
        self.cache = MeshCache(ctx, cache_bytes)
        self.gbuffers = GBufferCache(ctx, gbuffer_bytes, before_release=self._unbind)
        self.geometry_passes = 0  # renders that drew geometry (the rest were G-buffer hits)
        self.max_samples = max_samples(ctx)
        src = _shader_source
        self.programs = {
            "lines": ctx.program(
                vertex_shader=src("lines.vert"),
                geometry_shader=src("lines.geom"),
                fragment_shader=src("flat.frag"),
            ),
            "edges": ctx.program(
                vertex_shader=src("lines.vert"),
                geometry_shader=src("silhouette_edges.geom"),
                fragment_shader=src("flat.frag"),
            ),
            "backface": ctx.program(
                vertex_shader=src("lines.vert"),
                geometry_shader=src("silhouette_backface.geom"),
                fragment_shader=src("flat.frag"),
            ),
            "hull": ctx.program(vertex_shader=src("hull.vert"), fragment_shader=src("flat.frag")),
        }
        self._composite: dict[tuple, tuple[moderngl.Program, moderngl.VertexArray]] = {}
        self._cel: dict[tuple[int, ...], moderngl.Program] = {}
        self._table: moderngl.Texture | None = None
        self._table_data: bytes | None = None
        self.table_writes = 0
        self._white = ctx.texture((1, 1), 4, bytes([255, 255, 255, 255]))
        self._targets: OrderedDict[tuple, _Output] = OrderedDict()
        # False: every composite shades every sample (the reference the split one is tested
        # and measured against; _draw_composite)
        self.split_composite = True
        self._style_tex: tuple[tuple, moderngl.Texture | moderngl.TextureArray] | None = None
        self._table_srgb = np.ones((1, 4))
        # a target's lookup (renderer/render/targets.py) or the material_ramps atlas: rows of tables
        self._lookup: moderngl.Texture | None = None

    # -- resources -----------------------------------------------------------------------

    def set_table(self, table: np.ndarray) -> None:
        """Upload the (W, 4) sRGB shade table, decoded to linear light, as a W×1 float texture.
        Only this texture changes when the ramp does."""
        t = np.asarray(table, dtype=np.float64)
        if t.ndim != 2 or t.shape[1] not in (3, 4) or len(t) < 1:
            raise ValueError(f"table must be (W, 3|4), got {t.shape}")
        self._table_srgb = np.c_[t[:, :3], t[:, 3] if t.shape[1] == 4 else np.ones(len(t))]
        lin = np.ones((len(t), 4), dtype=np.float32)
        lin[:, :3] = srgb_to_linear(np.clip(t[:, :3], 0.0, 1.0))
        if t.shape[1] == 4:
            lin[:, 3] = t[:, 3]
        data = lin.tobytes()
        if data == self._table_data:
            return
        if self._table is None or self._table.width != len(t):
            if self._table is not None:
                self._table.release()
            self._table = self.ctx.texture((len(t), 1), 4, data, dtype="f4")
            self._table.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._table.repeat_x = self._table.repeat_y = False
        else:
            self._table.write(data)
        self._table_data = data
        self.table_writes += 1

    def _style_texture(self, params: RenderParams):
        """The texture a style samples (the tonal art map, the matcap), uploaded when its
        options change; one is kept."""
        spec = styles.texture(params, self._table_srgb)
        if spec is None:
            return None
        key, data = spec
        if self._style_tex is not None and self._style_tex[0] == key:
            return self._style_tex[1]
        if self._style_tex is not None:
            self._style_tex[1].release()
            self._style_tex = None
        data = np.ascontiguousarray(data, dtype=np.float32)
        tex: moderngl.Texture | moderngl.TextureArray
        if data.ndim == 3 and data.shape[2] != 4:  # (layers, h, w) ink: a texture array
            layers, h, w = data.shape
            tex = self.ctx.texture_array((w, h, layers), 1, data.tobytes(), dtype="f4")
            tex.repeat_x = tex.repeat_y = True
            tex.build_mipmaps()
            tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        elif data.ndim == 2:  # (h, w) ink: a textured style's image, tiled
            h, w = data.shape
            tex = self.ctx.texture((w, h), 1, data.tobytes(), dtype="f4")
            tex.repeat_x = tex.repeat_y = True
            tex.build_mipmaps()
            tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        else:  # (h, w, 4) colour
            h, w = data.shape[:2]
            tex = self.ctx.texture((w, h), 4, data.tobytes(), dtype="f4")
            tex.repeat_x = tex.repeat_y = False
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._style_tex = (key, tex)
        return tex

    def _output(self, size: tuple[int, int]) -> "_Output":
        t = self._targets.get(size)
        if t is None:
            while len(self._targets) >= 4:
                self._unbind()
                self._targets.pop(next(iter(self._targets))).release()
            t = self._targets[size] = _Output(self.ctx, size)
        else:
            self._targets.move_to_end(size)
        return t

    def release_frames(self, max_bytes: int) -> int:
        """Free the G-buffers and output targets bigger than ``max_bytes`` -> the bytes freed.
        Kept, they are the ramp-drag fast path; a 4096² frame's (1.6 GB at MSAA 4) would stay
        resident for a next request of that size that rarely comes (the render process kept
        ~2.2 GB after one)."""
        freed = self.gbuffers.release_above(max_bytes)
        for size in [s for s in self._targets if s[0] * s[1] * _OUTPUT_BYTES > max_bytes]:
            self._unbind()
            self._targets.pop(size).release()
            freed += size[0] * size[1] * _OUTPUT_BYTES
        return freed

    def _composite_program(
        self,
        samples: int,
        factor: int,
        soften: bool,
        style: str = "cel",
        target: bool = False,
        atlas: bool = False,
        *,
        uniform: bool = False,
        classify: bool = False,
    ) -> tuple[moderngl.Program, moderngl.VertexArray]:
        """The composite shader for a sample count and a supersampling factor (compile-time
        loop bounds), with or without soften, for a style kind (its defines and GLSL chunk
        from ``renderer.render.styles.SPECS``: cel compiles none of the others' code), and for
        one part of a split composite
        (``_draw_composite``). Each is its own program because llvmpipe pays for a branch on a
        uniform nearly as much as for both of its sides."""
        key = (samples, factor, soften, style, target, atlas, uniform, classify)
        entry = self._composite.get(key)
        if entry is None:
            frag = _shader_source(
                "composite.frag",
                {
                    "MSAA": int(samples > 1),
                    "SAMPLES": max(samples, 1),
                    "FACTOR": factor,
                    "SOFTEN": int(soften),
                    "UNIFORM": int(uniform),
                    "CLASSIFY": int(classify),
                    **styles.defines(style),
                    "TARGET": int(target),
                    "ATLAS": int(atlas),
                },
                {"style.glsl": styles.SPECS[style].glsl},
            )
            prog = self.ctx.program(
                vertex_shader=_shader_source("fullscreen.vert"), fragment_shader=frag
            )
            entry = self._composite[key] = (prog, self.ctx.vertex_array(prog, []))
        return entry

    def _cel_program(self, switches: tuple[int, ...]) -> moderngl.Program:
        """The cel pass with its switches (``CEL_SWITCHES``, in that order) compiled in as
        constants: llvmpipe pays for a branch on a uniform nearly as much as for both of its
        sides, and the plain case (per-pixel, no texture, colours, specular or rim) is most
        renders (its geometry pass 20-30% faster at 512², MSAA 4)."""
        prog = self._cel.get(switches)
        if prog is None:
            consts = dict(zip(CEL_SWITCHES, switches, strict=True))
            prog = self._cel[switches] = self.ctx.program(
                vertex_shader=_constants(_shader_source("cel.vert"), consts),
                fragment_shader=_constants(_shader_source("cel.frag"), consts),
            )
        return prog

    def _vao(self, gm: GpuMesh, name: str, cel: tuple[int, ...] = ()) -> moderngl.VertexArray:
        """The mesh's vertex array for a program (``cel``: the cel variant's switches)."""
        key = (name, cel)
        vao = gm.vaos.get(key)
        if vao is not None:
            return vao
        b = gm.buffers
        prog = self._cel_program(cel) if name == "cel" else self.programs[name]
        if name == "cel":
            content = [(b["position"], "3f", "in_pos"), (b["normal"], "3f", "in_normal")]
            if "uv" in b:
                content.append((b["uv"], "2f", "in_uv"))
            if "color" in b:
                content.append((b["color"], "4f", "in_color"))
            index = b["triangles"]
        elif name == "hull":
            content = [(b["position"], "3f", "in_pos"), (b["smooth"], "3f", "in_smooth")]
            index = b["triangles"]
        else:
            content = [(b["position"], "3f", "in_pos")]
            index = {"lines": b["lines"], "edges": b["adjacency"], "backface": b["triangles"]}[name]
        vao = self.ctx.vertex_array(
            prog, content, index_buffer=index, index_element_size=4, skip_errors=True
        )
        gm.vaos[key] = vao
        return vao

    # -- rendering -----------------------------------------------------------------------

    def render(
        self, mesh, key: str | None, table: np.ndarray, params: RenderParams
    ) -> RenderResult:
        """``mesh`` may be None when ``key`` is in the GPU cache (the render process is sent
        a mesh only when it lacks it)."""
        ctx = self.ctx
        t0 = time.perf_counter()
        gm, uploaded = self.cache.get(mesh, key)
        params = params.model_copy(update={"camera": params.camera.for_mesh(gm.format)})
        t1 = time.perf_counter()
        self.set_table(table)

        ss = params.supersample
        out_size = params.drawn_size
        size = (out_size[0] * ss, out_size[1] * ss)
        samples = min(params.msaa, self.max_samples)
        # (mesh, what the geometry passes read) names the G-buffer's contents; the table and
        # the composite-only fields (colours, soften, background) are not part of it.
        # The style's options are composite-only; what it has the geometry pass write into
        # the G-buffer's aux channel (texture coordinates, normals) is part of the key.
        aux = styles.aux(params.style, "uv" in gm.buffers)
        gkey = (gm.key, params.geometry_key(), aux)
        gb, hit = self.gbuffers.get(gkey, size, samples, aux != styles.AUX_NONE)
        hit = hit and not uploaded
        # A G-buffer whose job failed anywhere is dropped: its contents are not to be trusted.
        out: _Output | None = None
        try:
            if not hit:
                self._draw_geometry(gm, params, gb, aux)
                self.geometry_passes += 1
                gb.drawn = self.geometry_passes
                ctx.finish()
            t2 = time.perf_counter()

            out = self._output(out_size)
            lookup: targets.Lookup | MaterialAtlas | None = self._material_atlas(gm, params)
            if params.target is not None:
                # The canonical frame first, for the drift figure; the target's is the image.
                self._draw_composite(gb, out, params, ss, aux)
                canonical = self._read(out)
                lookup = targets.lookup(
                    self._table_srgb,
                    params.target.engine,
                    params.target.importer,
                    params.mapping,
                    params.target.ramp,
                )
            self._draw_composite(gb, out, params, ss, aux, lookup)
            ctx.finish()
            t3 = time.perf_counter()

            image = self._read(out)
            err = ctx.error
            if err == "GL_OUT_OF_MEMORY":
                raise GpuAllocationError(
                    f"the GPU ran out of memory drawing a {describe(size, samples, gb.nbytes)}: "
                    "ask for a smaller size, supersample or msaa",
                    "size",
                )
            if err != "GL_NO_ERROR":
                raise GLError(f"OpenGL error after render: {err}")
        except BaseException:
            self.gbuffers.invalidate(gkey)
            if out is not None:
                out.classified = None
            raise
        t4 = time.perf_counter()
        ms = 1000.0
        timings = Timings(
            upload_ms=(t1 - t0) * ms if uploaded else 0.0,
            geometry_ms=0.0 if hit else (t2 - t1) * ms,
            composite_ms=(t3 - t2) * ms,
            readback_ms=(t4 - t3) * ms,
            render_ms=(t4 - t0) * ms,
        )
        timings.total_ms = timings.render_ms
        info: dict[str, object] = {
            "cache_hit": not uploaded,
            "gbuffer_hit": hit,
            "msaa": samples,
            "supersample": ss,
            "triangles": gm.triangles,
            "vertices": gm.vertices,
        }
        if params.target is not None:
            info["target"] = targets.drift(
                canonical, image, params.target.engine, params.target.importer
            )
        return RenderResult(image, timings, info)

    def _read(self, out: "_Output") -> np.ndarray:
        """The output image, top row first."""
        w, h = out.size
        raw = out.fbo.read(components=4, alignment=1)
        return np.ascontiguousarray(np.frombuffer(raw, dtype=np.uint8).reshape(h, w, 4)[::-1])

    def _material_atlas(self, gm: GpuMesh, params: RenderParams) -> "MaterialAtlas | None":
        """material_ramps as one row per material of the mesh (the others get the render's
        table), all of one width: the least common multiple of the tables' widths, each texel
        repeated, so floor(u·W) of a row is the texel floor(u·w) of its own table exactly."""
        refs = params.material_ramps
        if not refs:
            return None
        # the names were checked against the mesh before the job was queued (job.py)
        names = [m.name for m in gm.materials]
        tables = [self._table_srgb] * len(names)
        for name, ref in refs.items():
            # a resolved job's references are documents (renderer/render/job.py)
            if not isinstance(ref, RampDocument):
                raise TypeError(f"material_ramps.{name} is not resolved: {ref!r:.80}")
            table = np.asarray(ref.to_ramp().sample(), dtype=np.float64)
            table = np.c_[table[:, :3], table[:, 3] if table.shape[1] == 4 else np.ones(len(table))]
            for i, n in enumerate(names):
                if n == name:
                    tables[i] = table
        widths = {len(t) for t in tables}
        width = math.lcm(*widths)
        if width > MAX_ATLAS_WIDTH:  # unusual widths: nearest resampling to the widest
            width = max(widths)
        rows = [t[(np.arange(width) * len(t)) // width] for t in tables]
        return MaterialAtlas(np.stack(rows).astype(np.float32))

    def _lookup_texture(self, lookup: "targets.Lookup | MaterialAtlas") -> moderngl.Texture:
        """A lookup's rows (sRGB), linear light, as a W×R float texture (one kept)."""
        rows = lookup.rows.astype(np.float64)
        lin = np.empty(rows.shape, dtype=np.float32)
        lin[..., :3] = srgb_to_linear(np.clip(rows[..., :3], 0.0, 1.0))
        lin[..., 3] = rows[..., 3]
        size = (rows.shape[1], rows.shape[0])
        if self._lookup is None or self._lookup.size != size:
            if self._lookup is not None:
                self._lookup.release()
            self._lookup = self.ctx.texture(size, 4, dtype="f4")
            self._lookup.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._lookup.repeat_x = self._lookup.repeat_y = False
        self._lookup.write(lin.tobytes())
        return self._lookup

    def _draw_geometry(
        self, gm: GpuMesh, params: RenderParams, gb: GBuffer, aux: int = styles.AUX_NONE
    ) -> None:
        """Passes 1-3 into the G-buffer."""
        ctx = self.ctx
        size = gb.size
        fr = frame(params, gm.center, gm.radius)
        gb.fbo.use()
        ctx.viewport = (0, 0, *size)
        gb.fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        ctx.depth_func = "<="
        try:
            self._draw_cel(gm, params, fr, aux)
            self._draw_lines(gm, params, fr, size)
            self._draw_silhouette(gm, params, fr, size)
        finally:
            ctx.disable(moderngl.CULL_FACE | moderngl.DEPTH_TEST)

    def _draw_composite(
        self,
        gb: GBuffer,
        out: "_Output",
        params: RenderParams,
        ss: int,
        aux: int = styles.AUX_NONE,
        lookup: "targets.Lookup | MaterialAtlas | None" = None,
    ) -> None:
        """Pass 4: shade table (or a target's lookup) × G-buffer, resolve, background, sRGB
        encode.

        Cel without soften, with several samples a pixel, shades a pixel whose samples all
        agree once (composite.frag): the first composite over a G-buffer also classifies its
        pixels into ``out``; the later ones (a ramp or colour change) draw the interior pixels
        from that map and the edge pixels sample by sample, the depth test choosing which
        (measured on llvmpipe, 512² MSAA 4: 13 ms a composite for every sample, ~6 split).
        The other looks vary per sample, a target's mip level per pixel, a material's row per
        sample: they shade every sample."""
        ctx = self.ctx
        style = params.style.kind
        atlas = isinstance(lookup, MaterialAtlas)
        several = gb.samples > 1 or ss > 1
        split = self.split_composite and several and style == "cel" and params.soften == 0
        split = split and lookup is None
        soften = params.soften > 0 and (lookup is None or atlas)  # an engine does not soften
        variant = (gb.samples, ss, soften, style, lookup is not None and not atlas, atlas)
        table = self._table if lookup is None else self._lookup_texture(lookup)
        assert table is not None  # render() sets the table first
        whole = self._composite_program(*variant)
        # (program, depth test): None draws every pixel, "1" every pixel writing its class
        passes: list[tuple[tuple[moderngl.Program, moderngl.VertexArray], str | None]]
        if not split:
            passes = [(whole, None)]
            fbo = out.fbo
        elif out.classified == (gb.drawn, table.width):
            # interior pixels (stored depth 0.25) pass ">" at 0.5; edge pixels (0.75) "<"
            passes = [(self._composite_program(*variant, uniform=True), ">"), (whole, "<")]
            fbo = out.fbo
        else:
            passes = [(self._composite_program(*variant, classify=True), "1")]
            fbo = out.classify_fbo
            out.classified = None  # until the draw below is done
        # only classifying writes the map and the depth: another look's composite leaves them
        fbo.depth_mask = passes[0][1] == "1"
        fbo.use()
        ctx.viewport = (0, 0, *out.size)
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        gb.surface.use(0)
        gb.fwidth.use(1)
        table.use(2)
        if split:
            out.uniform.use(5)
        tex = self._style_texture(params)
        if tex is not None:
            tex.use(3)
        if gb.aux is not None:
            gb.aux.use(4)
        for (prog, vao), depth in passes:
            if depth is None:
                ctx.disable(moderngl.DEPTH_TEST)
            else:
                ctx.enable(moderngl.DEPTH_TEST)
                ctx.depth_func = depth
            self._composite_uniforms(prog, params, lookup, table.width, aux)
            vao.render(moderngl.TRIANGLES, vertices=3)
        ctx.disable(moderngl.DEPTH_TEST)
        if split:
            out.classified = (gb.drawn, table.width)

    def _composite_uniforms(
        self,
        prog: moderngl.Program,
        params: RenderParams,
        lookup: "targets.Lookup | MaterialAtlas | None",
        table_width: int,
        aux: int,
    ) -> None:
        """Texture units 0-5 (bound by ``_draw_composite``) and the look's values; sizes in
        output pixels times ``params.pixel_scale``."""
        s = self._set
        if isinstance(lookup, MaterialAtlas):
            s(prog, "u_rows", len(lookup.rows))
        elif lookup is not None:
            s(prog, "u_target_rows", len(lookup.rows))
            s(prog, "u_lod_scale", float(lookup.lod_scale) * params.pixel_scale)
            s(prog, "u_mip_linear", int(lookup.mip_linear))
        s(prog, "u_gsurface", 0)
        s(prog, "u_gfwidth", 1)
        s(prog, "u_ramp", 2)
        s(prog, "u_guniform", 5)
        s(prog, "u_ramp_width", table_width)
        s(prog, "u_soften", float(params.soften) * params.pixel_scale)
        s(prog, "u_pixel_scale", float(params.pixel_scale))
        light = params.light.linear_color()
        sp, rim = params.specular, params.rim
        spec = np.zeros(3) if sp is None else sp.linear_color() * light
        rimc = np.zeros(3) if rim is None else rim.linear_color()
        s(prog, "u_light_color", tuple(float(c) for c in light))
        lines = [getattr(params.outline, kind) for kind in LINE_KINDS]
        s(
            prog,
            "u_line_colors",
            [
                tuple(float(c) for c in line.linear_color())
                if line is not None
                else (0.0, 0.0, 0.0)
                for line in lines
            ],
        )
        s(prog, "u_spec", tuple(float(c) for c in spec))
        s(prog, "u_rim", tuple(float(c) for c in rimc))
        background = params.background
        s(prog, "u_transparent", int(background is None))
        bg = (
            (0.0, 0.0, 0.0)
            if background is None
            else tuple(float(c) for c in linear_rgb(background))
        )
        s(prog, "u_background", bg)
        # The style's sampler on unit 3, always a unit of its own: a sampler left on unit 0
        # would meet u_gsurface's type there.
        for name, value in styles.uniforms(params.style, aux).items():
            s(prog, name, value)
        s(prog, "u_gaux", 4)

    def _common(self, prog: moderngl.Program, fr: Frame) -> None:
        _uniform(prog, "u_view").write(np.ascontiguousarray(fr.view.T, dtype=np.float32).tobytes())
        _uniform(prog, "u_proj").write(
            np.ascontiguousarray(fr.projection.T, dtype=np.float32).tobytes()
        )

    def _set(self, prog: moderngl.Program, name: str, value) -> None:
        if name in prog:
            prog[name] = value

    def _draw_cel(
        self, gm: GpuMesh, params: RenderParams, fr: Frame, aux: int = styles.AUX_NONE
    ) -> None:
        sp, rim = params.specular, params.rim
        per_render = {
            "u_vertex_shading": int(params.shading == "vertex"),
            "u_mapping": int(params.mapping == "half_lambert"),
            "u_ortho": int(fr.orthographic),
            "u_aux": aux,
            "u_spec_on": int(sp is not None),
            "u_rim_on": int(rim is not None),
        }
        override = None
        if params.base_color is not None:
            override = linear_rgb(params.base_color)
        # A closed mesh seen from outside shows only the faces on its near side: the others
        # need not be rasterised (half the triangles; the picture is the same).
        side = gm.edges.closed_side if fr.outside else 0
        if side:
            self.ctx.enable(moderngl.CULL_FACE)
            self.ctx.front_face = "ccw"
            self.ctx.cull_face = "back" if side > 0 else "front"
        try:
            for mi, first, count in gm.ranges:
                mat = gm.materials[mi]
                if override is not None:
                    surface, tex, vcol = override, None, False
                else:
                    surface, tex, vcol = mat.color[:3], mat.texture, gm.has_colors
                switches = per_render | {
                    "u_use_texture": int(tex is not None),
                    "u_use_vcolor": int(vcol),
                }
                variant = tuple(switches[k] for k in CEL_SWITCHES)
                prog = self._cel_program(variant)
                self._common(prog, fr)
                s = self._set
                s(prog, "u_light", tuple(float(c) for c in fr.light_dir))
                if sp is not None:
                    s(prog, "u_spec_threshold", float(sp.threshold))
                if rim is not None:
                    s(prog, "u_rim_width", float(rim.width))
                    s(prog, "u_rim_lit_only", int(rim.lit_only))
                s(prog, "u_texture", 1)
                s(prog, "u_material", mi)
                s(prog, "u_surface", tuple(float(c) for c in surface))
                (tex or self._white).use(1)
                self._vao(gm, "cel", variant).render(
                    moderngl.TRIANGLES, vertices=count, first=first
                )
        finally:
            self.ctx.disable(moderngl.CULL_FACE)

    def _line_uniforms(self, prog, fr: Frame, size, width_px: float, pull: float) -> None:
        self._common(prog, fr)
        s = self._set
        s(prog, "u_viewport", (float(size[0]), float(size[1])))
        s(prog, "u_width", float(width_px))
        s(prog, "u_pull", float(pull))
        s(prog, "u_ortho", int(fr.orthographic))

    def _draw_lines(self, gm: GpuMesh, params: RenderParams, fr: Frame, size) -> None:
        o = params.outline
        prog = self.programs["lines"]
        vao = None
        kinds = [
            ("boundary", o.boundary, gm.line_ranges["boundary"]),
            ("material", o.material, gm.line_ranges["material"]),
            ("crease", o.crease, gm.crease_range(o.crease.angle if o.crease else 180.0)),
        ]
        for kind, line, (first, count) in kinds:
            if line is None or count == 0:
                continue
            vao = vao or self._vao(gm, "lines")
            width = line.width * params.pixel_scale
            self._line_uniforms(prog, fr, size, width, LINE_PULL * fr.radius)
            prog["u_line_kind"] = LINE_KINDS.index(kind)
            vao.render(moderngl.LINES, vertices=count, first=first)

    def _draw_silhouette(self, gm: GpuMesh, params: RenderParams, fr: Frame, size) -> None:
        line = params.outline.silhouette
        if line is None:
            return
        method = line.method
        prog = self.programs[method]
        kind = LINE_KINDS.index("silhouette")
        width = line.width * params.pixel_scale
        if method == "edges":
            if gm.adjacency_count == 0:
                return
            self._line_uniforms(prog, fr, size, width, LINE_PULL * fr.radius)
            prog["u_line_kind"] = kind
            self._vao(gm, "edges").render(moderngl.LINES_ADJACENCY, vertices=4 * gm.adjacency_count)
        elif method == "backface":
            # Pushed back a little, so lines on back faces the viewer sees (inside an open
            # mesh) stay behind their own surface.
            self._line_uniforms(prog, fr, size, width, -LINE_PULL * fr.radius)
            prog["u_line_kind"] = kind
            self._vao(gm, "backface").render(moderngl.TRIANGLES, vertices=3 * gm.triangles)
        else:  # hull
            self._common(prog, fr)
            prog["u_viewport"] = (float(size[0]), float(size[1]))
            prog["u_width"] = float(width)
            prog["u_eps"] = float(fr.radius * 1e-3)
            prog["u_push"] = HULL_PUSH
            prog["u_line_kind"] = kind
            self.ctx.enable(moderngl.CULL_FACE)
            self.ctx.front_face = "ccw"
            self.ctx.cull_face = "front"
            self._vao(gm, "hull").render(moderngl.TRIANGLES, vertices=3 * gm.triangles)
            self.ctx.disable(moderngl.CULL_FACE)

    def _unbind(self) -> None:
        # ModernGL re-binds its idea of the current framebuffer when it creates the next one;
        # if that framebuffer was released the bind fails (GL_INVALID_OPERATION), so bind the
        # default framebuffer before releasing any of ours.
        self.ctx.detect_framebuffer(0).use()

    def release(self) -> None:
        self._unbind()
        self.cache.clear()
        self.gbuffers.clear()
        for t in self._targets.values():
            t.release()
        self._targets.clear()
        if self._table is not None:
            self._table.release()
        if self._lookup is not None:
            self._lookup.release()
        self._white.release()
        if self._style_tex is not None:
            self._style_tex[1].release()
            self._style_tex = None
        for prog, vao in self._composite.values():
            vao.release()
            prog.release()
        self._composite.clear()
        for p in [*self.programs.values(), *self._cel.values()]:
            p.release()
        self._cel.clear()


class MaterialAtlas:
    """material_ramps' tables, (materials, W, 4) sRGB: row i for the mesh's material i."""

    def __init__(self, rows: np.ndarray):
        self.rows = rows


#: an output target's bytes a pixel: RGBA8 image, RGBA32F uniform values, 32-bit depth
_OUTPUT_BYTES = 4 + 16 + 4


class _Output:
    """The composite's target at one output size: the RGBA8 sRGB image, and what a split
    composite (``CelRenderer._draw_composite``) keeps: ``uniform``, each pixel's common G-buffer
    value (or a = -3 where its samples differ), and a depth buffer holding the same division
    for the depth test. ``classified`` is the ``GBuffer.drawn`` and the table width they were
    made for (None: none), so a G-buffer redrawn, another one at this size, or a table of
    another width is classified again."""

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int]):
        self.size = size
        self.classified: tuple[int, int] | None = None
        self.color, self.uniform, self.depth, self.fbo, self.classify_fbo = allocate(
            ctx,
            f"a {size[0]}×{size[1]} output image",
            [
                lambda _: ctx.texture(size, 4, dtype="f1"),
                lambda _: ctx.texture(size, 4, dtype="f4"),
                lambda _: ctx.depth_renderbuffer(size),
                lambda made: ctx.framebuffer([made[0]], made[2]),
                lambda made: ctx.framebuffer([made[0], made[1]], made[2]),
            ],
        )
        self.uniform.filter = (moderngl.NEAREST, moderngl.NEAREST)

    def release(self) -> None:
        for o in (self.classify_fbo, self.fbo, self.depth, self.uniform, self.color):
            o.release()
