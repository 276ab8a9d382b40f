#version 330 core
// phong-oracle's replacement for pyrender's mesh.frag. Writes linear colour, alpha 1 where
// covered (the framebuffer is cleared to the background with alpha 0).
uniform int xr_mode;

// #include lighting.glsl

in vec3 v_pos;
in vec3 v_normal;
smooth in vec3 v_gouraud;
flat in vec3 v_flat;
flat in vec3 v_face;

out vec4 frag_color;

void main()
{
    vec3 c;
    if (xr_mode == 0) {
        c = v_flat;
    } else if (xr_mode == 1) {
        c = v_gouraud;
    } else {
        float l = length(v_normal);
        vec3 nrm = l > 0.0 ? v_normal / l : v_face;
        c = xr_shade(v_pos, nrm);
    }
    frag_color = vec4(c, 1.0);
}
