#version 330 core
// Lines and silhouettes: the sample records which kind of line covers it; the composite
// colours it, so a line-colour change does not redraw the geometry.
uniform int u_line_kind;   // renderer.params.LINE_KINDS: silhouette, crease, material, boundary

#include "gbuffer.glsl"

void main() {
    g_surface = vec4(float(u_line_kind), 0.0, 0.0, -1.0);
    g_fwidth = vec2(0.0);
}
