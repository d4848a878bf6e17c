// What the looks of the styles other than cel share, included by composite.frag when
// STYLE != STYLE_CEL (the codes are renderer/render/styles.py SPECS'), followed by the style's
// own chunk, style_<kind>.glsl (its StyleSpec.glsl), which defines
//     vec3 style_look(vec4 t, vec3 surface, float u, ivec2 p, int s)
// turning the ramp texel at u (rgb linear, a alpha) and the sample's surface colour into the
// surface's colour before the light colour and the bands.
// Halftone and hatching read the texel's luminance, as the sRGB grey an artist sees in the
// ramp, as paper (1) to ink (0). Positions are in output pixels (a drawn pixel's centre, below).
// Every pattern's cover is measured the same way, as darkness (1 - the sRGB grey), and
// ink_mix lays it on in those terms: a pixel half covered is the ramp's 50% grey, so a
// band's mean darkness is its pattern's mean cover, the texel's own darkness (docs/RENDERING.md
// "Tone"). Mixed in linear light instead, every antialiased or blended pixel came out lighter.

uniform vec3 u_ink;        // linear
uniform vec3 u_paper;      // linear
uniform mat2 u_rotation;   // screen coordinates turned by the style's angle
// samples per output pixel of the requested size: supersample x resolution (RenderParams
// pixel_scale), so a lower-resolution image keeps the pattern's size on screen
uniform float u_pixel_scale;

// Drawn pixels per output pixel (the render's resolution). A pattern is drawn once a drawn
// pixel, at its centre, whatever the supersampling: the supersamples of a pixel then agree,
// and the composite's box filter in linear light (which would lighten a pixel half ink, half
// paper) keeps the pattern's tone. Supersampling still smooths the geometry's edges; the
// patterns antialias themselves, over a drawn pixel.
float style_scale() {
    return u_pixel_scale / float(u_factor);
}

vec2 style_position(ivec2 p) {
    return u_rotation * ((vec2(p / u_factor) + 0.5) / style_scale());
}

// 1 - the ramp texel's grey: how much ink the tone asks for.
float ink_amount(vec4 t) {
    return 1.0 - encode_srgb(vec3(dot(t.rgb, vec3(0.2126, 0.7152, 0.0722)))).r;
}

vec3 decode_srgb(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    vec3 lo = c / 12.92;
    vec3 hi = pow((c + 0.055) / 1.055, vec3(2.4));
    return mix(lo, hi, step(vec3(0.04045), c));
}

// paper (cover 0) to ink (cover 1), both linear, mixed as the sRGB values an artist sees.
vec3 ink_mix(vec3 paper, vec3 ink, float cover) {
    return decode_srgb(mix(encode_srgb(paper), encode_srgb(ink), clamp(cover, 0.0, 1.0)));
}

// the style's own look: the renderer puts its StyleSpec.glsl here
#include "style.glsl"
