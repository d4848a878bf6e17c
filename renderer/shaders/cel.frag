#version 330 core
// out = ramp(u) x surface x light, in linear light. The ramp is a W x 1 float texture of
// linear-light texels read with texelFetch: texel floor(u W), clamped to the edge, which is
// exactly what a GL_NEAREST, clamp-to-edge 1D lookup returns (DESIGN.md section 2).

uniform sampler2D u_ramp;
uniform int u_ramp_width;
uniform int u_vertex_shading;
uniform int u_mapping;
uniform vec3 u_light;
uniform vec3 u_light_color;   // linear

uniform vec3 u_surface;       // linear: base_color override, or the material colour
uniform int u_use_texture;
uniform sampler2D u_texture;  // sRGB8_ALPHA8: sampling decodes to linear
uniform int u_use_vcolor;

uniform float u_soften;       // band-edge softening width in pixels; 0 = hard bands
uniform int u_ortho;

uniform int u_spec_on;
uniform vec3 u_spec_color;
uniform float u_spec_threshold;
uniform int u_rim_on;
uniform vec3 u_rim_color;
uniform float u_rim_width;
uniform int u_rim_lit_only;

in vec3 v_normal;
in vec3 v_viewpos;
in vec2 v_uv;
in vec4 v_color;
in vec2 v_u;

out vec4 f_color;

vec3 texel(int i) {
    return texelFetch(u_ramp, ivec2(clamp(i, 0, u_ramp_width - 1), 0), 0).rgb;
}

vec3 ramp(float u) {
    float t = u * float(u_ramp_width);
    // Derivatives must be taken in uniform control flow, so before the branch.
    float w = max(fwidth(t) * u_soften, 1e-6);
    if (u_soften <= 0.0) {
        return texel(int(floor(t)));
    }
    // Blend the two texels either side of the nearest texel boundary over u_soften pixels.
    float b = floor(t + 0.5);
    float k = clamp((t - b) / w + 0.5, 0.0, 1.0);
    return mix(texel(int(b) - 1), texel(int(b)), k);
}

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

    vec3 surface = u_surface;
    if (u_use_texture == 1) surface *= texture(u_texture, v_uv).rgb;
    if (u_use_vcolor == 1) surface *= v_color.rgb;

    vec3 c = ramp(u) * surface * u_light_color;

    vec3 v = u_ortho == 1 ? vec3(0.0, 0.0, 1.0) : normalize(-v_viewpos);
    if (u_spec_on == 1) {
        vec3 h = normalize(u_light + v);
        if (dot(n, h) >= u_spec_threshold && ndl > 0.0) c += u_spec_color * u_light_color;
    }
    if (u_rim_on == 1) {
        float r = 1.0 - max(dot(n, v), 0.0);
        if (r >= 1.0 - u_rim_width && (u_rim_lit_only == 0 || ndl > 0.0)) c += u_rim_color;
    }
    f_color = vec4(c, 1.0);
}
