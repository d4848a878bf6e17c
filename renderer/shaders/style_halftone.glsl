// Halftone: a dot per cell whose area is the ink amount (renderer/render/styles.py spot and
// halftone_thresholds: the same spot function, and its thresholds for k/32 ink).
uniform float u_cell;              // output pixels
uniform float u_thresholds[33];

float threshold(float ink) {
    float x = clamp(ink, 0.0, 1.0) * 32.0;
    int i = int(min(floor(x), 31.0));
    return mix(u_thresholds[i], u_thresholds[i + 1], x - float(i));
}

vec3 style_look(vec4 t, vec3 surface, float u, ivec2 p, int s) {
    float ink = ink_amount(t);
    vec2 a = 6.2831853 * (fract(style_position(p) / u_cell) - 0.5);
    float spot = 0.5 - 0.25 * (cos(a.x) + cos(a.y));
    // The spot function's change over one drawn pixel, so dot edges are antialiased.
    float w = max(1.5707963 * length(sin(a)) / (u_cell * style_scale()), 1e-4);
    float cover = ink <= 0.0 ? 0.0 : ink >= 1.0 ? 1.0
                : clamp((threshold(ink) - spot) / w + 0.5, 0.0, 1.0);
    return surface * ink_mix(u_paper, u_ink, cover);
}
