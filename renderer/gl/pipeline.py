"""The cel-shading pipeline: Lander's 1D shade table, surface colour, outlines, anti-aliasing.

``CelRenderer(ctx).render(mesh, key, table, params) -> RenderResult``. The renderer assumes a
current context (see ``renderer.gl.context``) and is used from one thread.

Passes, into a linear-light RGBA16F target (multisampled when MSAA is on), supersampled by
``params.supersample``:
  1. cel: u = max(N·L, 0) (or half-Lambert) → texel floor(u W) of the table → × surface × light
  2. crease, material and boundary lines: screen-space quads from a geometry shader,
     depth-tested with a small pull towards the camera so only visible edges show
  3. silhouettes: by default from edge adjacency (see silhouette_edges.geom), or Lander's
     back-face lines, or an inverted hull
  4. resolve (MSAA), then box-filter (supersampling), composite over the background in linear
     light and encode sRGB into an RGBA8 target that is read back top row first.
"""

import re
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from importlib import resources

import moderngl
import numpy as np

from renderer.color import srgb_to_linear
from renderer.gl.cache import DEFAULT_MAX_BYTES, GpuMesh, MeshCache
from renderer.scene import Frame, RenderParams, frame

# Lines lie on the surface they outline; pulling them towards the camera by this fraction of
# the bounding radius wins the depth test against their own faces without showing edges that
# are really hidden.
LINE_PULL = 0.004
HULL_PUSH = 0.002  # clip-space depth push of the inverted hull, times w


@dataclass
class RenderResult:
    """image: (h, w, 4) uint8 sRGB RGBA, top row first. timings: milliseconds."""

    image: np.ndarray
    timings: dict[str, float]
    info: dict = field(default_factory=dict)


class GLError(RuntimeError):
    pass


def _shader_source(name: str) -> str:
    text = resources.files("renderer.shaders").joinpath(name).read_text(encoding="utf-8")

    def include(m: re.Match) -> str:
        return _shader_source(m.group(1))

    return re.sub(r'^#include "([^"]+)"\s*$', include, text, flags=re.MULTILINE)


class CelRenderer:
    def __init__(self, ctx: moderngl.Context, cache_bytes: int = DEFAULT_MAX_BYTES):
        self.ctx = ctx
        self.cache = MeshCache(ctx, cache_bytes)
        self.max_samples = max(int(ctx.info.get("GL_MAX_SAMPLES", 1)), 1)
        src = _shader_source
        self.programs = {
            "cel": ctx.program(vertex_shader=src("cel.vert"), fragment_shader=src("cel.frag")),
            "lines": ctx.program(vertex_shader=src("lines.vert"),
                                 geometry_shader=src("lines.geom"),
                                 fragment_shader=src("flat.frag")),
            "edges": ctx.program(vertex_shader=src("lines.vert"),
                                 geometry_shader=src("silhouette_edges.geom"),
                                 fragment_shader=src("flat.frag")),
            "backface": ctx.program(vertex_shader=src("lines.vert"),
                                    geometry_shader=src("silhouette_backface.geom"),
                                    fragment_shader=src("flat.frag")),
            "hull": ctx.program(vertex_shader=src("hull.vert"), fragment_shader=src("flat.frag")),
            "resolve": ctx.program(vertex_shader=src("resolve.vert"),
                                   fragment_shader=src("resolve.frag")),
        }
        self._fullscreen = ctx.vertex_array(self.programs["resolve"], [])
        self._table: moderngl.Texture | None = None
        self._table_data: bytes | None = None
        self.table_writes = 0
        self._white = ctx.texture((1, 1), 4, bytes([255, 255, 255, 255]))
        self._targets: OrderedDict[tuple, _Target] = OrderedDict()

    # -- resources -----------------------------------------------------------------------

    def set_table(self, table: np.ndarray) -> None:
        """Upload the (W, 4) sRGB shade table, decoded to linear light, as a W×1 float texture.
        Only this texture changes when the ramp does."""
        t = np.asarray(table, dtype=np.float64)
        if t.ndim != 2 or t.shape[1] not in (3, 4) or len(t) < 1:
            raise ValueError(f"table must be (W, 3|4), got {t.shape}")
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

    def _target(self, size: tuple[int, int], samples: int) -> "_Target":
        key = (size, samples)
        t = self._targets.get(key)
        if t is None:
            # Two targets serve one render (the scene and the output), so keep a few more.
            while len(self._targets) >= 4:
                self._unbind()
                self._targets.pop(next(iter(self._targets))).release()
            t = self._targets[key] = _Target(self.ctx, size, samples)
        else:
            self._targets.move_to_end(key)
        return t

    def _output(self, size: tuple[int, int]) -> "_Target":
        return self._target(size, -1)

    def _vao(self, gm: GpuMesh, name: str) -> moderngl.VertexArray:
        vao = gm.vaos.get(name)
        if vao is not None:
            return vao
        b = gm.buffers
        prog = self.programs[name]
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
            index = {"lines": b["lines"], "edges": b["adjacency"],
                     "backface": b["triangles"]}[name]
        vao = self.ctx.vertex_array(prog, content, index_buffer=index, index_element_size=4,
                                    skip_errors=True)
        gm.vaos[name] = vao
        return vao

    # -- rendering -----------------------------------------------------------------------

    def render(self, mesh, key: str | None, table: np.ndarray, params: RenderParams
               ) -> RenderResult:
        ctx = self.ctx
        t0 = time.perf_counter()
        gm, uploaded = self.cache.get(mesh, key)
        t1 = time.perf_counter()
        self.set_table(table)

        ss = params.supersample
        out_size = params.size
        size = (out_size[0] * ss, out_size[1] * ss)
        samples = min(params.msaa, self.max_samples)
        target = self._target(size, samples)
        fr = frame(params, gm.center, gm.radius)

        target.fbo.use()
        ctx.viewport = (0, 0, *size)
        target.fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        ctx.depth_func = "<="
        self._draw_cel(gm, params, fr, ss)
        self._draw_lines(gm, params, fr, size, ss)
        self._draw_silhouette(gm, params, fr, size, ss)
        ctx.disable(moderngl.CULL_FACE | moderngl.DEPTH_TEST)

        if samples > 1:
            ctx.copy_framebuffer(target.resolved_fbo, target.fbo)
        out = self._output(out_size)
        out.fbo.use()
        ctx.viewport = (0, 0, *out_size)
        prog = self.programs["resolve"]
        target.resolved.use(0)
        prog["u_src"] = 0
        prog["u_factor"] = ss
        transparent = params.background is None
        prog["u_transparent"] = int(transparent)
        bg = (0.0, 0.0, 0.0) if transparent else tuple(
            float(c) for c in srgb_to_linear(np.asarray(params.background[:3])))
        prog["u_background"] = bg
        self._fullscreen.render(moderngl.TRIANGLES, vertices=3)
        ctx.finish()
        t2 = time.perf_counter()

        raw = out.fbo.read(components=4, alignment=1)
        image = np.frombuffer(raw, dtype=np.uint8).reshape(out_size[1], out_size[0], 4)[::-1]
        image = np.ascontiguousarray(image)
        err = ctx.error
        if err != "GL_NO_ERROR":
            raise GLError(f"OpenGL error after render: {err}")
        t3 = time.perf_counter()
        ms = 1000.0
        timings = {
            "upload": (t1 - t0) * ms if uploaded else 0.0,
            "draw": (t2 - t1) * ms,
            "readback": (t3 - t2) * ms,
            "total": (t3 - t0) * ms,
        }
        info = {"cache_hit": not uploaded, "msaa": samples, "supersample": ss,
                "triangles": gm.triangles, "vertices": gm.vertices}
        return RenderResult(image, timings, info)

    def _common(self, prog: moderngl.Program, fr: Frame) -> None:
        prog["u_view"].write(np.ascontiguousarray(fr.view.T, dtype=np.float32).tobytes())
        prog["u_proj"].write(np.ascontiguousarray(fr.projection.T, dtype=np.float32).tobytes())

    def _set(self, prog: moderngl.Program, name: str, value) -> None:
        if name in prog:
            prog[name] = value

    def _draw_cel(self, gm: GpuMesh, params: RenderParams, fr: Frame, ss: int) -> None:
        prog = self.programs["cel"]
        self._common(prog, fr)
        s = self._set
        s(prog, "u_light", tuple(float(c) for c in fr.light_dir))
        s(prog, "u_light_color", tuple(float(c) for c in params.light.linear_color()))
        s(prog, "u_mapping", 1 if params.mapping == "half_lambert" else 0)
        s(prog, "u_vertex_shading", 1 if params.shading == "vertex" else 0)
        s(prog, "u_ramp_width", self._table.width)
        s(prog, "u_soften", float(params.soften) * ss)
        s(prog, "u_ortho", int(fr.orthographic))
        sp, rim = params.specular, params.rim
        s(prog, "u_spec_on", int(sp is not None))
        if sp is not None:
            s(prog, "u_spec_color", tuple(float(c) for c in srgb_to_linear(np.asarray(sp.color))))
            s(prog, "u_spec_threshold", float(sp.threshold))
        s(prog, "u_rim_on", int(rim is not None))
        if rim is not None:
            s(prog, "u_rim_color", tuple(float(c) for c in srgb_to_linear(np.asarray(rim.color))))
            s(prog, "u_rim_width", float(rim.width))
            s(prog, "u_rim_lit_only", int(rim.lit_only))
        self._table.use(0)
        s(prog, "u_ramp", 0)
        s(prog, "u_texture", 1)
        vao = self._vao(gm, "cel")
        override = None
        if params.base_color is not None:
            override = srgb_to_linear(np.asarray(params.base_color[:3]))
        for mi, first, count in gm.ranges:
            mat = gm.materials[mi]
            if override is not None:
                surface, tex, vcol = override, None, False
            else:
                surface, tex, vcol = mat.color[:3], mat.texture, gm.has_colors
            s(prog, "u_surface", tuple(float(c) for c in surface))
            s(prog, "u_use_texture", int(tex is not None))
            s(prog, "u_use_vcolor", int(vcol))
            (tex or self._white).use(1)
            vao.render(moderngl.TRIANGLES, vertices=count, first=first)

    def _line_uniforms(self, prog, fr: Frame, size, width_px: float, pull: float) -> None:
        self._common(prog, fr)
        s = self._set
        s(prog, "u_viewport", (float(size[0]), float(size[1])))
        s(prog, "u_width", float(width_px))
        s(prog, "u_pull", float(pull))
        s(prog, "u_ortho", int(fr.orthographic))

    def _draw_lines(self, gm: GpuMesh, params: RenderParams, fr: Frame, size, ss: int) -> None:
        o = params.outline
        prog = self.programs["lines"]
        vao = None
        kinds = [("boundary", o.boundary, gm.line_ranges["boundary"]),
                 ("material", o.material, gm.line_ranges["material"]),
                 ("crease", o.crease, gm.crease_range(o.crease_angle))]
        for _, line, (first, count) in kinds:
            if line is None or count == 0:
                continue
            vao = vao or self._vao(gm, "lines")
            self._line_uniforms(prog, fr, size, line.width * ss, LINE_PULL * fr.radius)
            prog["u_color"] = tuple(float(c) for c in line.linear_color())
            vao.render(moderngl.LINES, vertices=count, first=first)

    def _draw_silhouette(self, gm: GpuMesh, params: RenderParams, fr: Frame, size, ss: int
                         ) -> None:
        line = params.outline.silhouette
        if line is None:
            return
        method = params.outline.silhouette_method
        prog = self.programs[method]
        color = tuple(float(c) for c in line.linear_color())
        width = line.width * ss
        if method == "edges":
            if gm.adjacency_count == 0:
                return
            self._line_uniforms(prog, fr, size, width, LINE_PULL * fr.radius)
            prog["u_color"] = color
            self._vao(gm, "edges").render(moderngl.LINES_ADJACENCY,
                                          vertices=4 * gm.adjacency_count)
        elif method == "backface":
            # Pushed back a little, so lines on back faces the viewer sees (inside an open
            # mesh) stay behind their own surface.
            self._line_uniforms(prog, fr, size, width, -LINE_PULL * fr.radius)
            prog["u_color"] = color
            self._vao(gm, "backface").render(moderngl.TRIANGLES, vertices=3 * gm.triangles)
        else:  # hull
            self._common(prog, fr)
            prog["u_viewport"] = (float(size[0]), float(size[1]))
            prog["u_width"] = float(width)
            prog["u_eps"] = float(fr.radius * 1e-3)
            prog["u_push"] = HULL_PUSH
            prog["u_color"] = color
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
        for t in self._targets.values():
            t.release()
        self._targets.clear()
        if self._table is not None:
            self._table.release()
        self._white.release()
        self._fullscreen.release()
        for p in self.programs.values():
            p.release()


class _Target:
    """Render target of one size: samples > 1 multisampled renderbuffers plus a resolved
    texture; samples == 1 a texture with a depth buffer; samples == -1 the RGBA8 output."""

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int], samples: int):
        self._objects = []
        if samples == -1:
            self.color = ctx.texture(size, 4, dtype="f1")
            self.fbo = ctx.framebuffer([self.color])
            self._objects += [self.fbo, self.color]
            return
        self.resolved = ctx.texture(size, 4, dtype="f2")
        self.resolved.filter = (moderngl.NEAREST, moderngl.NEAREST)
        if samples > 1:
            self.color = ctx.renderbuffer(size, 4, samples=samples, dtype="f2")
            self.depth = ctx.depth_renderbuffer(size, samples=samples)
            self.fbo = ctx.framebuffer([self.color], self.depth)
            self.resolved_fbo = ctx.framebuffer([self.resolved])
            self._objects += [self.fbo, self.resolved_fbo, self.color, self.depth]
        else:
            self.depth = ctx.depth_renderbuffer(size)
            self.fbo = ctx.framebuffer([self.resolved], self.depth)
            self._objects += [self.fbo, self.depth]
        self._objects.append(self.resolved)

    def release(self) -> None:
        for o in self._objects:
            o.release()
