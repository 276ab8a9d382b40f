#version 330 core
// phong-oracle's replacement for pyrender's mesh.vert (loaded via ShaderProgramCache).
// pyrender binds: position at 0, then normal, tangent, texcoord_0, texcoord_1 in that order
// (their *_LOC names are text-replaced by pyrender with the locations), inst_m last.
layout(location = 0) in vec3 position;
layout(location = NORMAL_LOC) in vec3 normal;          // vertex normal (SPEC 5)
layout(location = TANGENT_LOC) in vec4 tangent;        // xyz: the triangle's face normal
layout(location = TEXCOORD_0_LOC) in vec2 texcoord_0;  // the triangle's centroid x, y
layout(location = TEXCOORD_1_LOC) in vec2 texcoord_1;  // centroid z, unused
layout(location = INST_M_LOC) in mat4 inst_m;

uniform mat4 M;
uniform mat4 V;
uniform mat4 P;
uniform int xr_mode;            // 0 flat, 1 gouraud, 2 phong
uniform int xr_flat_centroid;   // flat: 1 centroid + face normal (SPEC default), 0 provoking vertex

// #include lighting.glsl

out vec3 v_pos;                 // phong: world position (perspective-correct)
out vec3 v_normal;              // phong: unnormalized interpolated vertex normal
smooth out vec3 v_gouraud;      // gouraud: per-vertex colour, perspective-correct
flat out vec3 v_flat;           // flat: colour of the provoking (last) vertex
flat out vec3 v_face;           // face normal, for a zero-length interpolated normal

vec3 unit_or_zero(vec3 v)
{
    float l = length(v);
    return l > 0.0 ? v / l : vec3(0.0);
}

void main()
{
    vec4 wp = M * inst_m * vec4(position, 1.0);
    gl_Position = P * V * wp;
    v_pos = wp.xyz;
    v_normal = normal;          // objects are placed in world space: M = inst_m = identity
    v_face = tangent.xyz;
    v_gouraud = vec3(0.0);
    v_flat = vec3(0.0);
    if (xr_mode == 1) {
        v_gouraud = xr_shade(wp.xyz, unit_or_zero(normal));
    } else if (xr_mode == 0) {
        if (xr_flat_centroid == 1) {
            v_flat = xr_shade(vec3(texcoord_0, texcoord_1.x), tangent.xyz);
        } else {
            v_flat = xr_shade(wp.xyz, unit_or_zero(normal));
        }
    }
}
