// The G-buffer every geometry pass writes (per sample when multisampled; cleared to zero).
//   g_surface  RGBA32F  rgb: the surface colour, linear (cel); r: the line kind (lines)
//                       a:   what covers the sample, and for a surface u and its bands:
//                            0 nothing (background), -1 a line,
//                            1 + u + 2 specular + 4 rim (u in [0, 1], bands 0 or 1) a surface
//   g_fwidth   RG16F    r: fwidth(u) per pixel, for soften and a target's mip level
//                       g: the material's index (cel; 0 for lines), for material_ramps
//   g_aux      RG32F    only where a style asks for it (renderer/render/styles.py aux): the texture
//                       coordinates, or the view-space normal's x and y; not written by lines
// One fetch a sample in the composite. Nothing here depends on the shade table or on any
// colour but the surface's, so a ramp, light-colour, line-colour, specular-colour, rim-colour,
// soften or background change re-runs only composite.frag.
layout(location = 0) out vec4 g_surface;
layout(location = 1) out vec2 g_fwidth;
layout(location = 2) out vec2 g_aux;

float gbuffer_code(float u, float spec, float rim) {
    return 1.0 + clamp(u, 0.0, 1.0) + 2.0 * spec + 4.0 * rim;
}
