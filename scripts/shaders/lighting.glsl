// SPEC section 4 illumination, shared by mesh.vert and mesh.frag (render_pyrender.py pastes
// this file where they say `// #include lighting.glsl`). All in world space, f32.
// Identifiers avoid pyrender's define names (it text-replaces them everywhere in the source).
#define XR_LIGHTS 8
uniform vec3 xr_eye;
uniform vec3 xr_Ia;
uniform vec3 xr_Ka;
uniform vec3 xr_Kd;
uniform vec3 xr_Ks;
uniform float xr_n;
uniform int xr_nlights;
uniform int xr_lkind[XR_LIGHTS];      // 0 point, 1 directional
uniform vec3 xr_lpos[XR_LIGHTS];      // point: position
uniform vec3 xr_ldir[XR_LIGHTS];      // directional: unit L = -normalize(direction)
uniform vec3 xr_lint[XR_LIGHTS];      // Ii per channel
uniform vec3 xr_latt[XR_LIGHTS];      // [kc, kl, kq]
uniform int xr_lhas_att[XR_LIGHTS];   // 0: factor 1
uniform int xr_blinn;                 // 1: N.H, 0: R.V
uniform int xr_clamp;
uniform int xr_two_sided;

// I = Ka Ia + sum_i att_i Ii (Kd max(0, N.L) + Ks spec [N.L > 0]); N must be unit length.
vec3 xr_shade(vec3 p, vec3 nrm)
{
    vec3 vdir = xr_eye - p;
    float lv = length(vdir);
    bool has_v = lv > 0.0;
    vdir = has_v ? vdir / lv : vec3(0.0);
    if (xr_two_sided == 1 && has_v && dot(nrm, vdir) < 0.0) {
        nrm = -nrm;
    }
    vec3 c = xr_Ka * xr_Ia;
    for (int i = 0; i < xr_nlights; i++) {
        vec3 ldir;
        float att = 1.0;
        if (xr_lkind[i] == 0) {
            vec3 d = xr_lpos[i] - p;
            float dist = length(d);
            if (!(dist > 0.0)) {
                continue;   // light at P: no direction, contributes nothing
            }
            ldir = d / dist;
            if (xr_lhas_att[i] == 1) {
                vec3 k = xr_latt[i];
                att = 1.0 / (k.x + k.y * dist + k.z * dist * dist);
            }
        } else {
            ldir = xr_ldir[i];
        }
        float nl = dot(nrm, ldir);
        float spec = 0.0;
        if (nl > 0.0 && has_v) {
            float x;
            if (xr_blinn == 1) {
                vec3 h = ldir + vdir;
                float lh = length(h);
                x = lh > 0.0 ? dot(nrm, h / lh) : 0.0;
            } else {
                vec3 r = 2.0 * nl * nrm - ldir;
                x = dot(r, vdir);
            }
            spec = x > 0.0 ? pow(x, xr_n) : 0.0;   // max(0, x)^n, 0 at x <= 0 for every n
        }
        c += att * xr_lint[i] * (xr_Kd * max(0.0, nl) + xr_Ks * spec * (nl > 0.0 ? 1.0 : 0.0));
    }
    if (xr_clamp == 1) {
        c = clamp(c, 0.0, 1.0);
    }
    return c;
}
