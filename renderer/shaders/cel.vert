#version 330 core
// Main cel pass. Per-vertex shading (Lander's original) computes u here and lets the
// rasteriser interpolate it; per-pixel shading passes the view-space normal on instead.

uniform mat4 u_view;
uniform mat4 u_proj;
uniform vec3 u_light;      // view space, unit, towards the light
uniform int u_mapping;     // 0 clamped: max(N.L, 0); 1 half-Lambert: 0.5 N.L + 0.5

in vec3 in_pos;
in vec3 in_normal;
in vec2 in_uv;
in vec4 in_color;

out vec3 v_normal;
out vec3 v_viewpos;
out vec2 v_uv;
out vec4 v_color;
out vec2 v_u;              // u for the front side and for the back side of the surface

float shade_u(float ndl) {
    return u_mapping == 1 ? 0.5 * ndl + 0.5 : max(ndl, 0.0);
}

void main() {
    vec4 pv = u_view * vec4(in_pos, 1.0);
    v_viewpos = pv.xyz;
    vec3 n = mat3(u_view) * in_normal;
    v_normal = n;
    float len = length(n);
    float ndl = len > 1e-20 ? dot(n / len, u_light) : 0.0;
    v_u = vec2(shade_u(ndl), shade_u(-ndl));
    v_uv = in_uv;
    v_color = in_color;
    gl_Position = u_proj * pv;
}
