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
