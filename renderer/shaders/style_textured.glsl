// Textured (Lander's ToonTex): the ramp's alpha blends the surface colour with a shadow
// texture, a built-in pattern of ink (renderer/render/styles.py PATTERNS), antialiased by the
// exact share of a sample it covers, or an image's ink (style.image) tiled u_period output
// pixels wide, mipmapped for the size it is drawn at.
// A built-in pattern keeps the tone: at shadow s = 1 - alpha its strokes are s of their full
// area (lines s as wide, dots s the area), not a grey fade of the whole pattern, so a band's
// mean darkness is s x the pattern's coverage (styles.py PATTERN_COVERAGE) and strokes stay
// dark at their centre. Alpha 0 is the whole pattern, alpha 1 the surface alone.
uniform int u_pattern;     // 0 hatch, 1 crosshatch, 2 dots, 3 paper, 4 the image
uniform float u_period;    // output pixels
uniform float u_line;      // a line's half width, the dots' radius and the grain's deepest
uniform float u_dot;       // ink, as shares of the period (styles.py LINE_HALF_WIDTH, DOT_RADIUS,
uniform float u_grain;     // GRAIN_INK)
uniform sampler2D u_image; // ink, bottom row first, repeating (renderer/render/styles.py PatternImage)

// The share of a drawn pixel (a box 1 / style_scale() output pixels wide, centred d output
// pixels from the middle of a band half_width wide) the band covers: exact, so a band of any
// width keeps its area.
float band(float d, float half_width) {
    float h = 0.5 / style_scale();
    return clamp((min(d + h, half_width) - max(d - h, -half_width)) / (2.0 * h), 0.0, 1.0);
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

// The pattern's ink at q for shadow s in (0, 1].
float pattern(vec2 q, float s) {
    if (u_pattern == 4) {
        vec2 size = vec2(textureSize(u_image, 0));
        // An explicit level (texels per output pixel): the supersamples are averaged, and
        // the implicit derivatives are undefined under the branches that call this.
        // texels per drawn pixel (a drawn pixel is u_factor / u_pixel_scale output pixels)
        float lod = max(log2(size.x * float(u_factor) / (u_period * u_pixel_scale)), 0.0);
        return s * textureLod(u_image, q / (u_period * vec2(1.0, size.y / size.x)), lod).r;
    }
    vec2 f = (fract(q / u_period) - 0.5) * u_period;
    // the full pattern's half width; each kind narrows it so its area is s of the full one
    float half_width = max(0.5, u_line * u_period);
    if (u_pattern == 0) return band(abs(f.y), s * half_width);
    if (u_pattern == 1) {
        // two crossing lines of share v each cover 1 - (1 - v)^2: v for s of the full cover
        float v = min(2.0 * half_width / u_period, 1.0);
        float vs = 1.0 - sqrt(1.0 - s * (1.0 - (1.0 - v) * (1.0 - v)));
        float w = 0.5 * vs * u_period;
        return max(band(abs(f.y), w), band(abs(f.x), w));
    }
    if (u_pattern == 2) return band(length(f), u_dot * u_period * sqrt(s));
    return s * u_grain * grain(q / max(u_period / 4.0, 0.5));  // paper: a grain, not strokes
}

vec3 style_look(vec4 t, vec3 surface, float u, ivec2 p, int s) {
    float shadow = 1.0 - clamp(t.a, 0.0, 1.0);
    float cover = shadow > 0.0 ? pattern(style_position(p), shadow) : 0.0;
    return t.rgb * ink_mix(surface, u_ink, cover);
}
