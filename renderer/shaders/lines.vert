#version 330 core
// Positions for the line passes (creases, material and boundary lines, silhouettes).
// u_pull moves the point towards the camera (negative: away) along the view ray, which shifts
// depth without moving it on screen: lines lying on the surface win the depth test against
// their own faces, by a margin proportional to the mesh size.

uniform mat4 u_view;
uniform mat4 u_proj;
uniform float u_pull;
uniform int u_ortho;

in vec3 in_pos;

void main() {
    vec4 pv = u_view * vec4(in_pos, 1.0);
    if (u_ortho == 1) {
        pv.z += u_pull;
    } else {
        float d = length(pv.xyz);
        if (d > 0.0) pv.xyz -= pv.xyz / d * u_pull;
    }
    gl_Position = u_proj * pv;
}
