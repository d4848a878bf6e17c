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
#if MSAA
    ivec2 last = textureSize(u_gsurface) - 1;
#else
    ivec2 last = textureSize(u_gsurface, 0) - 1;  // a plain sampler2D takes its level
#endif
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
        // one texel an output pixel: under resolution 1 a drawn pixel spans several, so a
        // mip level (the tones' mean kept) rather than every other texel
        lod = max(-log2(style_scale()), 0.0);
    }
    float cover;
    if (u_blend == 1) {
        float lo = floor(x);
        cover = mix(tam(lo, q, lod), tam(min(lo + 1.0, n), q, lod), x - lo);
    } else {
        cover = tam(floor(x + 0.5), q, lod);
    }
    return surface * ink_mix(u_paper, u_ink, cover);
}
