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
