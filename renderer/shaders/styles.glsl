// The looks of the styles other than cel, included by composite.frag when STYLE != 0
// (renderer/render/styles.py CODES). Each turns the ramp texel at u (rgb linear, a alpha) and the
// sample's surface colour into the surface's colour before the light colour and the bands.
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

#if STYLE == 1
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
    // The spot function's change over one sample, so dot edges are antialiased.
    float w = max(1.5707963 * length(sin(a)) / (u_cell * u_pixel_scale), 1e-4);
    float cover = ink <= 0.0 ? 0.0 : ink >= 1.0 ? 1.0
                : clamp((threshold(ink) - spot) / w + 0.5, 0.0, 1.0);
    return surface * mix(u_paper, u_ink, cover);
}
#endif

#if STYLE == 2
// Hatching: the tonal art map (renderer/render/tam.py) as a texture array, tone 1 in layer 0.
// Ink x = ink amount × tones: 0 is bare paper, tones the darkest map; blended between the
// two nearest. Screen space: one map texel an output pixel. Texture space: uv × scale, its
// level of detail from the neighbouring pixels' coordinates (explicit, so no shimmer).
uniform sampler2DArray u_tam;
uniform int u_tones;
uniform int u_blend;
uniform float u_tam_size;     // texels a side
uniform float u_tam_scale;    // texture space: map repeats per UV unit
uniform int u_tam_space;      // 0 screen, 1 texture (the G-buffer's aux holds uv)
#if MSAA
uniform sampler2DMS u_gaux;
#else
uniform sampler2D u_gaux;
#endif

float tam(float tone, vec2 q, float lod) {
    return tone < 0.5 ? 0.0 : textureLod(u_tam, vec3(q, tone - 1.0), lod).r;
}

// The smallest change of uv to a neighbouring surface sample along d (either side, so a
// UV seam on one side does not count), 0 where there is none.
float uv_step(ivec2 p, int s, ivec2 d, vec2 uv) {
    ivec2 last = textureSize(u_gsurface) - 1;
    float best = 1e9;
    for (int k = -1; k <= 1; k += 2) {
        ivec2 q = clamp(p + k * d, ivec2(0), last);
        if (q != p && FETCH(u_gsurface, q, s).a > 0.5) {
            best = min(best, length(FETCH(u_gaux, q, s).xy - uv));
        }
    }
    return best > 1e8 ? 0.0 : best;
}

vec3 style_look(vec4 t, vec3 surface, float u, ivec2 p, int s) {
    float n = float(u_tones);
    float x = clamp(ink_amount(t), 0.0, 1.0) * n;
    vec2 q;
    float lod = 0.0;
    if (u_tam_space == 1) {
        vec2 uv = FETCH(u_gaux, p, s).xy;
        q = u_rotation * (uv * u_tam_scale);
        float step = max(uv_step(p, s, ivec2(1, 0), uv), uv_step(p, s, ivec2(0, 1), uv));
        // per drawn pixel (the map is on the surface: its mip level is the image's own)
        float texels = step * u_tam_scale * u_tam_size * float(u_factor);
        lod = max(log2(max(texels, 1e-6)), 0.0);
    } else {
        q = style_position(p) / u_tam_size;
    }
    float cover;
    if (u_blend == 1) {
        float lo = floor(x);
        cover = mix(tam(lo, q, lod), tam(min(lo + 1.0, n), q, lod), x - lo);
    } else {
        cover = tam(floor(x + 0.5), q, lod);
    }
    return surface * mix(u_paper, u_ink, cover);
}
#endif

#if STYLE == 3
// Textured (Lander's ToonTex): the ramp's alpha blends the surface colour with a shadow
// texture, a built-in pattern of ink (renderer/render/styles.py PATTERNS), antialiased by its
// distance to the stroke over a sample's width, or an image's ink (style.image) tiled u_period
// output pixels wide, mipmapped for the size it is drawn at.
uniform int u_pattern;     // 0 hatch, 1 crosshatch, 2 dots, 3 paper, 4 the image
uniform float u_period;    // output pixels
uniform sampler2D u_image; // ink, bottom row first, repeating (renderer/render/styles.py PatternImage)

float band(float d, float half_width) {  // d, half_width in output pixels
    return clamp((half_width - d) * u_pixel_scale + 0.5, 0.0, 1.0);
}

float grain(vec2 q) {  // value noise, one cell an output pixel
    vec2 i = floor(q), f = fract(q);
    vec2 w = f * f * (3.0 - 2.0 * f);
    float a = fract(sin(dot(i, vec2(12.9898, 78.233))) * 43758.5453);
    float b = fract(sin(dot(i + vec2(1, 0), vec2(12.9898, 78.233))) * 43758.5453);
    float c = fract(sin(dot(i + vec2(0, 1), vec2(12.9898, 78.233))) * 43758.5453);
    float d = fract(sin(dot(i + vec2(1, 1), vec2(12.9898, 78.233))) * 43758.5453);
    return mix(mix(a, b, w.x), mix(c, d, w.x), w.y);
}

float pattern(vec2 q) {
    if (u_pattern == 4) {
        vec2 size = vec2(textureSize(u_image, 0));
        // An explicit level (texels per output pixel): the supersamples are averaged, and
        // the implicit derivatives are undefined under the branches that call this.
        // texels per drawn pixel (a drawn pixel is u_factor / u_pixel_scale output pixels)
        float lod = max(log2(size.x * float(u_factor) / (u_period * u_pixel_scale)), 0.0);
        return textureLod(u_image, q / (u_period * vec2(1.0, size.y / size.x)), lod).r;
    }
    vec2 f = (fract(q / u_period) - 0.5) * u_period;
    float half_width = max(0.5, 0.15 * u_period);
    if (u_pattern == 0) return band(abs(f.y), half_width);
    if (u_pattern == 1) return max(band(abs(f.y), half_width), band(abs(f.x), half_width));
    if (u_pattern == 2) return band(length(f), 0.3 * u_period);
    return 0.6 * grain(q / max(u_period / 4.0, 0.5));
}

vec3 style_look(vec4 t, vec3 surface, float u, ivec2 p, int s) {
    float shadow = (1.0 - clamp(t.a, 0.0, 1.0)) * pattern(style_position(p));
    return t.rgb * mix(surface, u_ink, shadow);
}
#endif

#if STYLE == 4
// Matcap: the ramp's sphere map (renderer/formats/matcap.py) at the view-space normal,
// instead of the table at u.
uniform sampler2D u_matcap;
#if MSAA
uniform sampler2DMS u_gaux;
#else
uniform sampler2D u_gaux;
#endif

vec3 style_look(vec4 t, vec3 surface, float u, ivec2 p, int s) {
    vec2 n = FETCH(u_gaux, p, s).xy;
    return textureLod(u_matcap, n * 0.5 + 0.5, 0.0).rgb * surface;
}
#endif
