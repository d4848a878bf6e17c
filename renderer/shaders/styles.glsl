// What the looks of the styles other than cel share, included by composite.frag when
// STYLE != STYLE_CEL (the codes are renderer/render/styles.py SPECS'), followed by the style's
// own chunk, style_<kind>.glsl (its StyleSpec.glsl), which defines
//     vec3 style_look(vec4 t, vec3 surface, float u, ivec2 p, int s)
// turning the ramp texel at u (rgb linear, a alpha) and the sample's surface colour into the
// surface's colour before the light colour and the bands.
// Halftone and hatching read the texel's luminance, as the sRGB grey an artist sees in the
// ramp, as paper (1) to ink (0). Positions are in output pixels (supersamples in between).

uniform vec3 u_ink;        // linear
uniform vec3 u_paper;      // linear
uniform mat2 u_rotation;   // screen coordinates turned by the style's angle
// samples per output pixel of the requested size: supersample x resolution (RenderParams
// pixel_scale), so a lower-resolution image keeps the pattern's size on screen
uniform float u_pixel_scale;

vec2 style_position(ivec2 p) {
    return u_rotation * ((vec2(p) + 0.5) / u_pixel_scale);
}

// 1 - the ramp texel's grey: how much ink the tone asks for.
float ink_amount(vec4 t) {
    return 1.0 - encode_srgb(vec3(dot(t.rgb, vec3(0.2126, 0.7152, 0.0722)))).r;
}

// the style's own look: the renderer puts its StyleSpec.glsl here
#include "style.glsl"
