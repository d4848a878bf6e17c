#version 330 core
// Silhouettes from edge adjacency: an edge (v0, v1) with faces (v0, v1, a) and (v1, v0, b) is
// on the silhouette when one face is front-facing and the other back-facing on screen. The quad
// grows outwards only (away from the front face), so the visible line is u_width pixels
// wide outside the object's outline and never eats into the shading. Open-boundary edges
// arrive with b == a and are therefore always contours.

layout(lines_adjacency) in;
layout(triangle_strip, max_vertices = 4) out;

#include "screen.glsl"

float cross2(vec2 a, vec2 b) { return a.x * b.y - a.y * b.x; }

void main() {
    vec4 p0 = gl_in[0].gl_Position;
    vec4 p1 = gl_in[1].gl_Position;
    vec4 pa = gl_in[2].gl_Position;
    vec4 pb = gl_in[3].gl_Position;
    if (p0.w <= 0.0 || p1.w <= 0.0 || pa.w <= 0.0 || pb.w <= 0.0) return;
    vec2 s0 = to_px(p0);
    vec2 s1 = to_px(p1);
    vec2 sa = to_px(pa);
    vec2 sb = to_px(pb);
    bool front_a = cross2(s1 - s0, sa - s0) > 0.0;
    bool front_b = cross2(s0 - s1, sb - s1) > 0.0;
    if (front_a == front_b) return;
    vec2 d;
    direction(s0, s1, d);
    vec2 n = vec2(-d.y, d.x);
    vec2 inner = front_a ? sa : sb;
    if (dot(n, inner - s0) > 0.0) n = -n;
    emit_quad(p0, p1, s0, s1, d, n, u_width, 0.0, u_width);
}
