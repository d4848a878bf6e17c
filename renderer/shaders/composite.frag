#version 330 core
// The only pass that reads the shade table. Per sample of the G-buffer (gbuffer.glsl):
//   surface: ramp(u) x surface x light + specular x light + rim     (linear light)
//   line:    the colour of its kind
//   nothing: transparent black (premultiplied), the background goes in below
// then the average of the MSAA samples and of the u_factor x u_factor supersamples (a box
// filter in linear light), the composite over the background (or un-premultiplied, straight
// alpha for PNG with a transparent background) and the sRGB encode, into an RGBA8 target.
// A ramp-only change runs only this pass: O(pixels x samples), whatever the triangle count.
// With several samples a pixel, cel without soften runs it in two parts (renderer/gl/pipeline.py
// _draw_composite): the first composite over a G-buffer (CLASSIFY 1) also writes, per pixel,
// whether all its samples shade alike (u_guniform: the first one, or a = -3 where they differ)
// and sorts the two kinds into the depth buffer; every later one shades an interior pixel once
// from that map (UNIFORM 1) and, in a second draw, only the edge pixels sample by sample: the
// depth test skips the others before this shader runs, which llvmpipe does not do for a branch.
// MSAA (1 or 0), SAMPLES, FACTOR (supersampling), SOFTEN (1 or 0), CLASSIFY, UNIFORM, STYLE
// with a STYLE_<KIND> for every style (renderer/render/styles.py SPECS: test STYLE against
// those, never a number), TARGET (1: u_ramp is an engine's lookup, renderer/render/targets.py)
// and ATLAS (1: u_ramp has a row per material, material_ramps; the G-buffer gives each
// sample's) are defined by the renderer when it compiles this shader; the other styles' looks
// are in styles.glsl and their style_<kind>.glsl.

#if MSAA
uniform sampler2DMS u_gsurface;
uniform sampler2DMS u_gfwidth;
#define FETCH(t, p, s) texelFetch(t, p, s)
#else
uniform sampler2D u_gsurface;
uniform sampler2D u_gfwidth;
#define FETCH(t, p, s) texelFetch(t, p, 0)
#endif

#if UNIFORM
uniform sampler2D u_guniform; // output size: a pixel's common sample value, or a = -3
#endif
#define MIXED -3.0
#define UNIFORM_DEPTH 0.25    // the depth CLASSIFY gives a pixel whose samples agree
#define MIXED_DEPTH 0.75      // ... and one whose samples differ (the draws test against 0.5)
uniform sampler2D u_ramp;     // W x 1, linear light, read with texelFetch (GL_NEAREST)
uniform int u_ramp_width;
#if TARGET
// W x R: row 0 the engine's magnified lookup, row 1 + l its mip level l (when mipmapped)
uniform int u_target_rows;
uniform float u_lod_scale;    // the engine's strip texels per unit of u, x supersampling
uniform int u_mip_linear;     // 1: blend the two nearest levels (..._MIPMAP_LINEAR)
#endif
uniform float u_soften;       // band-edge softening width in render-target pixels; 0 = hard
uniform vec3 u_light_color;   // linear
uniform vec3 u_line_colors[4]; // linear, by line kind (silhouette, crease, material, boundary)
uniform vec3 u_spec;          // linear specular colour x light colour
uniform vec3 u_rim;           // linear rim colour
// The supersampling factor is a compile-time constant like SAMPLES, so that the loops below
// unroll: llvmpipe runs a uniform-bounded loop several times slower.
const int u_factor = FACTOR;
uniform int u_transparent;
uniform vec3 u_background;    // linear

layout(location = 0) out vec4 f_color;
#if CLASSIFY
layout(location = 1) out vec4 f_uniform;
#endif

#if ATLAS
uniform int u_rows;
int row = 0;                  // the sample's material: its row of the atlas (set by shade)
#else
const int row = 0;
#endif

vec4 texel(int i) {
    return texelFetch(u_ramp, ivec2(clamp(i, 0, u_ramp_width - 1), row), 0);
}

// Texel floor(u W), exactly a GL_NEAREST clamp-to-edge 1D lookup (docs/DESIGN.md section 2); with
// soften, the two texels either side of the nearest texel boundary blended over u_soften px.
vec4 ramp(float u, float fw) {
    float t = u * float(u_ramp_width);
#if TARGET
    // The mip level a GPU picks from the rate of the engine's index over the screen.
    int j = clamp(int(floor(t)), 0, u_ramp_width - 1);
    float lod = log2(max(fw * u_lod_scale, 1e-12));
    if (u_target_rows == 1 || lod <= 0.0) return texelFetch(u_ramp, ivec2(j, 0), 0);
    int last = u_target_rows - 2;
    lod = min(lod, float(last));
    if (u_mip_linear == 0) {
        return texelFetch(u_ramp, ivec2(j, 1 + min(int(floor(lod + 0.5)), last)), 0);
    }
    int l = int(floor(lod));
    return mix(texelFetch(u_ramp, ivec2(j, 1 + l), 0),
               texelFetch(u_ramp, ivec2(j, 1 + min(l + 1, last)), 0), fract(lod));
#elif !SOFTEN
    return texel(int(floor(t)));
#else
    float w = max(fw * float(u_ramp_width) * u_soften, 1e-6);
    float b = floor(t + 0.5);
    float k = clamp((t - b) / w + 0.5, 0.0, 1.0);
    return mix(texel(int(b) - 1), texel(int(b)), k);
#endif
}

vec3 encode_srgb(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    vec3 lo = c * 12.92;
    vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return mix(lo, hi, step(vec3(0.0031308), c));
}

#if STYLE != STYLE_CEL
#include "styles.glsl"
#endif

// One G-buffer sample's colour (linear, premultiplied) and coverage.
vec4 shade(vec4 g, ivec2 p, int s) {
    if (g.a < -0.5) return vec4(u_line_colors[int(g.r + 0.5)], 1.0);    // line
    if (g.a < 0.5) return vec4(0.0);                                   // nothing drawn
    float k = floor((g.a - 1.0) * 0.5);     // bands: 2 k = 2 specular + 4 rim
    float u = g.a - 1.0 - 2.0 * k;
#if SOFTEN || TARGET || ATLAS
    vec2 fm = FETCH(u_gfwidth, p, s).rg;  // fwidth(u), material index
    float fw = fm.r;
#else
    float fw = 0.0;
#endif
#if ATLAS
    row = clamp(int(fm.g + 0.5), 0, u_rows - 1);
#endif
#if STYLE == STYLE_CEL
    vec3 look = ramp(u, fw).rgb * g.rgb;
#else
    vec3 look = style_look(ramp(u, fw), g.rgb, u, p, s);
#endif
    return vec4(look * u_light_color + mod(k, 2.0) * u_spec + floor(k * 0.5) * u_rim, 1.0);
}

#if CLASSIFY
// What cel shading without soften reads of a sample, so that two samples alike here shade
// alike for any table of this width: its colour, and its kind of sample (line and its kind,
// nothing, or a surface with its specular/rim bands and shade-table texel). Samples from two
// triangles of a smooth surface differ in u by a hair and so mostly land in one texel; compared
// raw, every pixel on a triangle edge of a dense mesh would count as mixed.
vec4 look_key(vec4 g) {
    if (g.a < 0.5) return g;                       // a line or nothing: as written
    float k = floor((g.a - 1.0) * 0.5);
    float u = g.a - 1.0 - 2.0 * k;
    float i = float(clamp(int(floor(u * float(u_ramp_width))), 0, u_ramp_width - 1));
    return vec4(g.rgb, 1.0 + k * 65536.0 + i);
}
#endif

void main() {
    ivec2 o = ivec2(gl_FragCoord.xy) * u_factor;
#if UNIFORM
    // Only pixels whose samples all agree reach here (the depth test): shaded once.
    vec4 acc = shade(texelFetch(u_guniform, ivec2(gl_FragCoord.xy), 0), o, 0);
#else
    vec4 acc = vec4(0.0);
    vec4 first = FETCH(u_gsurface, o, 0);
#if CLASSIFY
    vec4 key = look_key(first);
#endif
    bool same = true;
    for (int y = 0; y < u_factor; ++y) {
        for (int x = 0; x < u_factor; ++x) {
            ivec2 p = o + ivec2(x, y);
            for (int s = 0; s < SAMPLES; ++s) {
                vec4 g = FETCH(u_gsurface, p, s);
#if CLASSIFY
                same = same && look_key(g) == key;
#endif
                acc += shade(g, p, s);
            }
        }
    }
    acc /= float(u_factor * u_factor * SAMPLES);
#if CLASSIFY
    // Shaded once, as the split composite will: a sum of equal floats is not exactly their
    // count times one, and the same request must give the same bytes the next time.
    acc = same ? shade(first, o, 0) : acc;
    f_uniform = same ? first : vec4(0.0, 0.0, 0.0, MIXED);
    gl_FragDepth = same ? UNIFORM_DEPTH : MIXED_DEPTH;
#endif
#endif
    vec3 rgb;
    float a;
    if (u_transparent == 1) {
        a = acc.a;
        rgb = a > 0.0 ? acc.rgb / a : vec3(0.0);   // PNG wants straight alpha
    } else {
        a = 1.0;
        rgb = acc.rgb + (1.0 - acc.a) * u_background;
    }
    f_color = vec4(encode_srgb(rgb), a);
}
