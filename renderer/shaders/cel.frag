#version 330 core
// Geometry half of the cel pass: everything per sample that the shade table does not change,
// into the G-buffer (gbuffer.glsl). composite.frag then reads texel floor(u W) of the table
// and multiplies: out = ramp(u) x surface x light colour (+ specular, rim bands).

uniform int u_vertex_shading;
uniform int u_mapping;
uniform vec3 u_light;

uniform vec3 u_surface;       // linear: base_color override, or the material colour
uniform int u_use_texture;
uniform sampler2D u_texture;  // sRGB8_ALPHA8: sampling decodes to linear
uniform int u_use_vcolor;

uniform int u_ortho;
uniform int u_aux;            // renderer/styles.py: 0 none, 1 texture coordinates, 2 normal
uniform int u_material;       // the material's index, exact in half float up to 2048

uniform int u_spec_on;
uniform float u_spec_threshold;
uniform int u_rim_on;
uniform float u_rim_width;
uniform int u_rim_lit_only;

in vec3 v_normal;
in vec3 v_viewpos;
in vec2 v_uv;
in vec4 v_color;
in vec2 v_u;

#include "gbuffer.glsl"

void main() {
    vec3 n = v_normal;
    float len = length(n);
    n = len > 1e-20 ? n / len : vec3(0.0, 0.0, 1.0);
    // Two-sided: the inside of an open mesh is lit as the side facing the viewer.
    if (!gl_FrontFacing) n = -n;
    float ndl = dot(n, u_light);
    float u;
    if (u_vertex_shading == 1) {
        u = gl_FrontFacing ? v_u.x : v_u.y;
    } else {
        u = u_mapping == 1 ? 0.5 * ndl + 0.5 : max(ndl, 0.0);
    }
    // Derivatives must be taken in uniform control flow: here, for every fragment. The
    // composite scales this by the table width (fwidth(u W) = W fwidth(u)).
    float fw = fwidth(u);

    vec3 surface = u_surface;
    if (u_use_texture == 1) surface *= texture(u_texture, v_uv).rgb;
    if (u_use_vcolor == 1) surface *= v_color.rgb;

    vec3 v = u_ortho == 1 ? vec3(0.0, 0.0, 1.0) : normalize(-v_viewpos);
    float spec = 0.0;
    if (u_spec_on == 1) {
        vec3 h = normalize(u_light + v);
        if (dot(n, h) >= u_spec_threshold && ndl > 0.0) spec = 1.0;
    }
    float rim = 0.0;
    if (u_rim_on == 1) {
        float r = 1.0 - max(dot(n, v), 0.0);
        if (r >= 1.0 - u_rim_width && (u_rim_lit_only == 0 || ndl > 0.0)) rim = 1.0;
    }
    g_surface = vec4(surface, gbuffer_code(u, spec, rim));
    g_fwidth = vec2(fw, float(u_material));
    g_aux = u_aux == 1 ? v_uv : (u_aux == 2 ? n.xy : vec2(0.0));
}
