#version 330 core
// Once after the geometry passes of a supersampled frame: for each output pixel, whether every
// G-buffer sample under it (MSAA samples x supersamples) holds the same value. Inside a surface they do (a fragment
// writes one value to all the samples it covers), so the composite can shade such a pixel once
// instead of once a sample; only pixels on an edge, a line or a band boundary pay for all.
//   rgba: the common value, or a = -3 (MIXED) where the samples differ.
// MSAA (1 or 0), SAMPLES and FACTOR are defined by the renderer, as for composite.frag.

#if MSAA
uniform sampler2DMS u_gsurface;
#define FETCH(t, p, s) texelFetch(t, p, s)
#else
uniform sampler2D u_gsurface;
#define FETCH(t, p, s) texelFetch(t, p, 0)
#endif

out vec4 f_uniform;

void main() {
    ivec2 o = ivec2(gl_FragCoord.xy) * FACTOR;
    vec4 first = FETCH(u_gsurface, o, 0);
    bool same = true;
    for (int y = 0; y < FACTOR; ++y) {
        for (int x = 0; x < FACTOR; ++x) {
            for (int s = 0; s < SAMPLES; ++s) {
                same = same && FETCH(u_gsurface, o + ivec2(x, y), s) == first;
            }
        }
    }
    f_uniform = same ? first : vec4(0.0, 0.0, 0.0, -3.0);
}
