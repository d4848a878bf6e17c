#version 330 core
// Final pass: box-filter u_factor x u_factor linear texels (supersampling), composite over the
// background in linear light, encode sRGB. The MSAA resolve before this pass also averaged
// in linear light, so edges are blended correctly.

uniform sampler2D u_src;     // linear, premultiplied by coverage (cleared to 0, 0, 0, 0)
uniform int u_factor;
uniform int u_transparent;
uniform vec3 u_background;   // linear

out vec4 f_color;

vec3 encode_srgb(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    vec3 lo = c * 12.92;
    vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return mix(lo, hi, step(vec3(0.0031308), c));
}

void main() {
    ivec2 o = ivec2(gl_FragCoord.xy) * u_factor;
    vec4 acc = vec4(0.0);
    for (int y = 0; y < u_factor; ++y)
        for (int x = 0; x < u_factor; ++x)
            acc += texelFetch(u_src, o + ivec2(x, y), 0);
    acc /= float(u_factor * u_factor);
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
