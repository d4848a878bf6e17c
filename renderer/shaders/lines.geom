#version 330 core
// Crease, material and boundary lines: each edge becomes a quad u_width pixels wide centred on
// the edge, its ends extended by half the width so that joints close.

layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;

#include "screen.glsl"

void main() {
    vec4 p0 = gl_in[0].gl_Position;
    vec4 p1 = gl_in[1].gl_Position;
    if (p0.w <= 0.0 || p1.w <= 0.0) return;
    vec2 s0 = to_px(p0);
    vec2 s1 = to_px(p1);
    vec2 d;
    direction(s0, s1, d);
    vec2 n = vec2(-d.y, d.x);
    float h = 0.5 * u_width;
    emit_quad(p0, p1, s0, s1, d, n, h, -h, h);
}
