#version 330 core
// Lander's silhouettes: the edges of back faces drawn as wide lines behind the front faces.
// Only the half of each line outside the outline survives the depth test, so the quads are
// twice u_width wide.

layout(triangles) in;
layout(triangle_strip, max_vertices = 12) out;

#include "screen.glsl"

float cross2(vec2 a, vec2 b) { return a.x * b.y - a.y * b.x; }

void edge(vec4 p0, vec4 p1, vec2 s0, vec2 s1) {
    vec2 d;
    direction(s0, s1, d);
    vec2 n = vec2(-d.y, d.x);
    emit_quad(p0, p1, s0, s1, d, n, u_width, -u_width, u_width);
}

void main() {
    vec4 p0 = gl_in[0].gl_Position;
    vec4 p1 = gl_in[1].gl_Position;
    vec4 p2 = gl_in[2].gl_Position;
    if (p0.w <= 0.0 || p1.w <= 0.0 || p2.w <= 0.0) return;
    vec2 s0 = to_px(p0);
    vec2 s1 = to_px(p1);
    vec2 s2 = to_px(p2);
    if (cross2(s1 - s0, s2 - s0) > 0.0) return;  // front-facing
    edge(p0, p1, s0, s1);
    edge(p1, p2, s1, s2);
    edge(p2, p0, s2, s0);
}
