// Shared by the geometry shaders: screen-space quads of a width in pixels. Core profiles only
// guarantee 1-pixel GL lines, so wide lines are always triangles made here; this looks the
// same on every driver.

uniform vec2 u_viewport;   // render-target size in pixels
uniform float u_width;     // line width in render-target pixels

vec2 to_px(vec4 clip) {
    return clip.xy / clip.w * 0.5 * u_viewport;
}

// A vertex at pixel position px with the depth (and w) of the clip-space point ref.
void emit_px(vec4 ref, vec2 px) {
    gl_Position = vec4(px / (0.5 * u_viewport) * ref.w, ref.z, ref.w);
    EmitVertex();
}

// A quad from p0 to p1 extended by `ext` pixels at both ends, spanning `a` to `b` pixels along
// the left-hand normal `n` (a < b).
void emit_quad(vec4 p0, vec4 p1, vec2 s0, vec2 s1, vec2 d, vec2 n, float ext, float a, float b) {
    emit_px(p0, s0 - d * ext + n * a);
    emit_px(p0, s0 - d * ext + n * b);
    emit_px(p1, s1 + d * ext + n * a);
    emit_px(p1, s1 + d * ext + n * b);
    EndPrimitive();
}

bool direction(vec2 s0, vec2 s1, out vec2 d) {
    vec2 e = s1 - s0;
    float len = length(e);
    d = len > 1e-6 ? e / len : vec2(1.0, 0.0);
    return len > 1e-6;
}
