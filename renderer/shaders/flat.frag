#version 330 core
// Lines and silhouettes: the sample is the line colour, whatever the ramp.
uniform vec3 u_color;   // linear

#include "gbuffer.glsl"

void main() {
    g_surface = vec4(u_color, -1.0);
    g_fwidth = 0.0;
}
