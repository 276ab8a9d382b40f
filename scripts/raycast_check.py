"""A tiny, independent numpy ray caster of SPEC sections 2-5 (Phong shading only), used to check
the Mitsuba and pyrender fixtures.

    raycast_check.py SCENE.toml [-o REF.exr] [--compare IMG.exr ...] [--erode PX] [--json]

One ray per pixel centre (x + 0.5, y + 0.5), y down (SPEC 2); Moller-Trumbore against every
triangle; the nearest hit wins; at the hit the corner normals are interpolated with the ray's
barycentrics (world space, hence perspective-correct), renormalized, and SPEC 4 is evaluated
(ambient, diffuse, gated specular R.V or N.H, attenuation, clamp). It also traces shadow rays
(SPEC has no shadows; Mitsuba does) and reports how many lit visible pixels a shadow would
darken, so a scene can be checked for "no shadow on a visible surface".

--compare: mean / max abs error on interior pixels, i.e. pixels whose 3x3 (--erode 1) or larger
neighbourhood is entirely covered in the ray caster's image and in the other image's alpha (when
it has one), so edge pixels (which Mitsuba box-filters and MSAA would average) are left out.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from xr_scene import load_scene, ndc_to_raster_rays  # noqa: E402
from exr_io import read_exr, write_exr  # noqa: E402

EPS_SHADOW = 1e-6  # shadow-ray offset along the light direction, in scene units


def intersect(orig, dirs, tris):
    """orig (3,), dirs (N,3) -> t (N,), triangle index (N,), barycentrics u, v (N,)."""
    n = len(dirs)
    best_t = np.full(n, np.inf)
    best_i = np.full(n, -1)
    best_u = np.zeros(n)
    best_v = np.zeros(n)
    for i, (p0, p1, p2) in enumerate(tris):
        e1, e2 = p1 - p0, p2 - p0
        pv = np.cross(dirs, e2)
        det = pv @ e1
        ok = np.abs(det) > 1e-300
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = orig - p0
        u = (pv @ tv) * inv
        qv = np.cross(tv, e1)
        v = (dirs @ qv) * inv
        t = (qv @ e2) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t < best_t)
        best_t[hit], best_i[hit], best_u[hit], best_v[hit] = t[hit], i, u[hit], v[hit]
    return best_t, best_i, best_u, best_v


def any_hit(origs, dirs, maxt, tris):
    """Shadow rays: origs (N,3), dirs (N,3), maxt (N,) -> bool (N,)."""
    blocked = np.zeros(len(dirs), bool)
    for p0, p1, p2 in tris:
        e1, e2 = p1 - p0, p2 - p0
        pv = np.cross(dirs, e2)
        det = pv @ e1
        ok = np.abs(det) > 1e-300
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = origs - p0
        u = np.einsum("ij,ij->i", pv, tv) * inv
        qv = np.cross(tv, e1)
        v = np.einsum("ij,ij->i", dirs, qv) * inv
        t = (qv @ e2) * inv
        blocked |= ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > EPS_SHADOW) & (t < maxt)
    return blocked


def shade(scene, P, N, Ka, Kd, Ks, ns, tris=None, shadows=False):
    """SPEC 4 at points P (M,3) with unit normals N. Returns (I clamped per SPEC, max before the
    clamp, per-point largest contribution a shadow ray would remove (when shadows=True))."""
    V = scene.camera.eye - P
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    if scene.two_sided:
        N = np.where(np.sum(N * V, 1, keepdims=True) < 0, -N, N)
    I = Ka * scene.ambient
    shadow_loss = np.zeros(len(P))
    for light in scene.lights:
        if light.kind == "point":
            Lv = light.position - P
            d = np.linalg.norm(Lv, axis=1, keepdims=True)
            L = Lv / d
            att = 1.0
            if light.attenuation is not None:
                kc, kl, kq = light.attenuation
                att = 1.0 / (kc + kl * d + kq * d * d)
            maxt = d[:, 0]
        else:
            L = np.broadcast_to(-light.direction / np.linalg.norm(light.direction), P.shape)
            att = 1.0
            maxt = np.full(len(P), np.inf)
        NL = np.sum(N * L, 1, keepdims=True)
        if scene.specular == "phong":
            R = 2 * NL * N - L
            x = np.sum(R * V, 1, keepdims=True)
        else:
            H = L + V
            H /= np.linalg.norm(H, axis=1, keepdims=True)
            x = np.sum(N * H, 1, keepdims=True)
        spec = np.where(x > 0, np.maximum(x, 1e-300) ** ns, 0.0)
        contrib = att * light.intensity * (Kd * np.maximum(0, NL) + Ks * spec * (NL > 0))
        I = I + contrib
        if shadows:
            lit = (NL[:, 0] > 0) & (contrib.max(1) > 1e-3)
            blocked = any_hit(P + L * EPS_SHADOW, np.ascontiguousarray(L), maxt, tris)
            shadow_loss = np.maximum(shadow_loss, np.where(lit & blocked, contrib.max(1), 0.0))
    raw_max = float(I.max()) if len(I) else 0.0
    if scene.clamp:
        I = np.clip(I, 0, 1)
    return I, raw_max, shadow_loss


def render_supersampled(scene, k):
    """Mean of k x k stratified sub-pixel samples (RGBA, alpha = covered fraction): the box
    filtered pixel that Mitsuba estimates."""
    acc = None
    for j in range(k):
        for i in range(k):
            img, _, _, _ = render(scene, ((i + 0.5) / k, (j + 0.5) / k))
            acc = img if acc is None else acc + img
    return acc / (k * k)


def render(scene, offset=(0.5, 0.5)):
    cam = scene.camera
    h, w = cam.height, cam.width
    dirs = ndc_to_raster_rays(cam, offset).reshape(-1, 3)
    tris = np.concatenate([o.corners for o in scene.objects])
    nrm = np.concatenate([o.normals for o in scene.objects])
    fn = np.concatenate([o.face_normals for o in scene.objects])
    mats = [o.material for o in scene.objects for _ in range(len(o.corners))]
    t, ti, u, v = intersect(cam.eye, dirs, tris)
    _, _, f = cam.basis()
    depth = t * (dirs @ f)                      # view-space depth (distance along -Z)
    hit = (ti >= 0) & (depth >= cam.near) & (depth <= cam.far)
    img = np.zeros((h * w, 4))
    img[:, :3] = scene.background
    raw_max = 0.0
    shadowed = 0
    idx = np.nonzero(hit)[0]
    P = cam.eye + dirs[idx] * t[idx, None]
    k = ti[idx]
    b0 = (1 - u[idx] - v[idx])[:, None]
    N = b0 * nrm[k, 0] + u[idx, None] * nrm[k, 1] + v[idx, None] * nrm[k, 2]
    ln = np.linalg.norm(N, axis=1, keepdims=True)
    N = np.where(ln > 0, N / np.where(ln > 0, ln, 1), fn[k])
    Ka = np.array([mats[j].Ka for j in k])
    Kd = np.array([mats[j].Kd for j in k])
    Ks = np.array([mats[j].Ks for j in k])
    ns = np.array([mats[j].n for j in k])[:, None]
    # the SPEC 4 evaluation used by each shading mode
    I, raw_max, shadow_loss = shade(scene, P, N, Ka, Kd, Ks, ns, tris, shadows=True)
    modes = np.array([o.shading for o in scene.objects for _ in range(len(o.corners))])[k]
    unit = lambda a: a / np.maximum(np.linalg.norm(a, axis=1, keepdims=True), 1e-300)
    g = modes == "gouraud"
    if g.any():
        cols = [shade(scene, tris[k[g], c], unit(nrm[k[g], c]), Ka[g], Kd[g], Ks[g], ns[g])[0]
                for c in range(3)]
        # world-space barycentrics of the ray hit = perspective-correct interpolation
        I[g] = b0[g] * cols[0] + u[idx][g, None] * cols[1] + v[idx][g, None] * cols[2]
    fl = modes == "flat"
    if fl.any():
        if scene.flat_color == "centroid":
            Pf, Nf = tris[k[fl]].mean(axis=1), fn[k[fl]]
        else:                                   # GL_FLAT: the last vertex with its normal
            Pf, Nf = tris[k[fl], 2], unit(nrm[k[fl], 2])
        I[fl] = shade(scene, Pf, Nf, Ka[fl], Kd[fl], Ks[fl], ns[fl])[0]
    img[idx, :3] = I
    img[idx, 3] = 1.0
    shadowed = int((shadow_loss > 0).sum())
    loss = float(shadow_loss.max()) if len(idx) else 0.0
    mask = np.zeros(h * w, bool)
    mask[idx] = shadow_loss > 0
    dimg = np.where(hit, depth, 0.0).reshape(h, w)
    return img.reshape(h, w, 4), dimg, mask.reshape(h, w), {
        "raw_max": raw_max, "shadowed_lit_pixels": shadowed,
        "max_shadowed_contribution": loss, "covered_pixels": int(hit.sum())}


def interior(mask, r):
    out = mask.copy()
    h, w = mask.shape
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            sh = np.zeros_like(mask)
            ys, yd = slice(max(0, dy), h + min(0, dy)), slice(max(0, -dy), h + min(0, -dy))
            xs, xd = slice(max(0, dx), w + min(0, dx)), slice(max(0, -dx), w + min(0, -dx))
            sh[yd, xd] = mask[ys, xs]
            out &= sh
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("-o", "--output")
    ap.add_argument("--compare", nargs="*", default=[])
    ap.add_argument("--erode", type=int, default=1)
    ap.add_argument("--exclude-shadowed", action="store_true",
                    help="leave out pixels that a shadow ray would darken (Mitsuba traces shadows)")
    ap.add_argument("--shadow-mask", help="write an 8-bit PNG: 255 where a shadow ray would "
                    "darken a lit pixel (where Mitsuba, which traces shadows, departs from SPEC)")
    ap.add_argument("--supersample", type=int, default=1, metavar="K",
                    help="compare against the mean of K x K stratified samples per pixel (the "
                         "box-filtered pixel Mitsuba estimates) instead of the centre sample")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    scene = load_scene(a.scene)
    img, depth, shadow_mask, info = render(scene)
    if a.shadow_mask:
        from PIL import Image
        # dilated by one pixel: Mitsuba's pixel is its whole square, the mask is from centres
        grown = ~interior(~shadow_mask, 1)
        Image.fromarray((grown * 255).astype(np.uint8), mode="L").save(a.shadow_mask)
    if a.output:
        write_exr(a.output, img)
        write_exr(Path(a.output).with_suffix(".depth.exr"), depth)
    if a.supersample > 1:
        ss = render_supersampled(scene, a.supersample)
        img = np.concatenate([ss[..., :3], (ss[..., 3:] > 0.999).astype(float)], -1)
    report = {"scene": a.scene, **info, "supersample": a.supersample, "comparisons": []}
    cov = img[..., 3] > 0
    for path in a.compare:
        other = read_exr(path)
        m = cov.copy()
        if other.shape[2] == 4:
            m &= other[..., 3] > 0.999
        m = interior(m, a.erode)
        if a.exclude_shadowed:
            m &= interior(~shadow_mask, 1)      # the mask dilated by one pixel
        d = np.abs(other[..., :3].astype(np.float64) - img[..., :3])[m]
        # orientation: the same image mirrored or flipped must be clearly worse
        flips = {}
        for name, f in (("x_mirrored", other[:, ::-1]), ("y_flipped", other[::-1])):
            mm = cov & (f[..., 3] > 0.999) if f.shape[2] == 4 else cov
            flips[name] = float(np.abs(f[..., :3] - img[..., :3])[mm].mean()) if mm.any() else None
        row = {"image": path, "interior_pixels": int(m.sum()),
               "mean_abs": float(d.mean()) if d.size else None,
               "max_abs": float(d.max()) if d.size else None,
               "mean_abs_8bit_codes": float(d.mean() * 255) if d.size else None,
               "p99_abs": float(np.percentile(d, 99)) if d.size else None,
               "mean_abs_if": flips}
        dpath = Path(path[:-4] + ".depth.exr")
        if dpath.exists():
            od = read_exr(dpath).astype(np.float64)
            both = cov & (od > 0)
            rel = np.abs(od - depth)[both] / depth[both]
            row["depth_max_rel_err"] = float(rel.max()) if rel.size else None
        var_path = Path(path[:-4] + ".var.exr")
        if var_path.exists():
            var = read_exr(var_path).astype(np.float64)[..., :3]
            z = (other[..., :3] - img[..., :3]) / np.sqrt(np.maximum(var, 1e-20))
            zm = np.abs(z)[m]
            row["interior_abs_z"] = {"median": float(np.median(zm)), "p99": float(np.percentile(zm, 99)),
                                     "max": float(zm.max())} if zm.size else None
        if other.shape[2] == 4:
            row["alpha_mismatch_pixels"] = int(((other[..., 3] > 0.5) != cov).sum())
        report["comparisons"].append(row)
    if a.json:
        print(json.dumps(report))
    else:
        print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
