#version 330 core
// Inverted hull: the mesh's back faces pushed outwards on screen by u_width pixels along the
// projected smooth (position-welded) normal, and slightly back in depth. Drawn with front faces
// culled, the rim of the shell that sticks out past the outline is the silhouette.

uniform mat4 u_view;
uniform mat4 u_proj;
uniform vec2 u_viewport;
uniform float u_width;
uniform float u_eps;    // a small distance in world units, to project the normal's direction
uniform float u_push;   // clip-space depth push (times w)

in vec3 in_pos;
in vec3 in_smooth;

void main() {
    vec4 pv = u_view * vec4(in_pos, 1.0);
    vec3 nv = mat3(u_view) * in_smooth;
    vec4 c0 = u_proj * pv;
    vec4 c1 = u_proj * vec4(pv.xyz + nv * u_eps, 1.0);
    vec2 d = (c1.xy / c1.w - c0.xy / c0.w) * 0.5 * u_viewport;
    float len = length(d);
    vec2 off = len > 1e-9 ? d / len * u_width : vec2(0.0);
    c0.xy += off / (0.5 * u_viewport) * c0.w;
    c0.z += u_push * c0.w;
    gl_Position = c0;
}
