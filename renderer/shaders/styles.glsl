// The looks of the styles other than cel, included by composite.frag when STYLE != 0
// (renderer/styles.py CODES). Each turns the ramp texel at u (rgb linear, a alpha) and the
// sample's surface colour into the surface's colour before the light colour and the bands.
// Halftone and hatching read the texel's luminance, as the sRGB grey an artist sees in the
// ramp, as paper (1) to ink (0). Positions are in output pixels (supersamples in between).

uniform vec3 u_ink;        // linear
uniform vec3 u_paper;      // linear
uniform mat2 u_rotation;   // screen coordinates turned by the style's angle

vec2 style_position(ivec2 p) {
    return u_rotation * ((vec2(p) + 0.5) / float(u_factor));
}

// 1 - the ramp texel's grey: how much ink the tone asks for.
float ink_amount(vec4 t) {
    return 1.0 - encode_srgb(vec3(dot(t.rgb, vec3(0.2126, 0.7152, 0.0722)))).r;
}

#if STYLE == 1
// Halftone: a dot per cell whose area is the ink amount (renderer/styles.py spot and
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
    // The spot function's change over one sample, so dot edges are antialiased.
    float w = max(1.5707963 * length(sin(a)) / (u_cell * float(u_factor)), 1e-4);
    float cover = ink <= 0.0 ? 0.0 : ink >= 1.0 ? 1.0
                : clamp((threshold(ink) - spot) / w + 0.5, 0.0, 1.0);
    return surface * mix(u_paper, u_ink, cover);
}
#endif
