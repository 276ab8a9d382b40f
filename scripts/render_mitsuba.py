"""Render a phong-oracle scene with Mitsuba 3 (scalar_rgb), as an independent Monte Carlo check.

    render_mitsuba.py SCENE.toml -o OUT.exr [--spp N] [--seed S] [--manifest OUT.json]

Writes OUT.exr (RGBA f32 linear: the pixel mean; A = covered fraction) and OUT.var.exr (RGB f32:
the variance of that mean, (E[x^2] - E[x]^2) / spp, from a small Python integrator wrapping
`direct` that records per-channel moments; Mitsuba's `moment` integrator squares CIE XYZ). Mitsuba's pixel is the box-filtered integral over the pixel square (uniform random
positions, `box` reconstruction filter of radius 0.5 = exactly the pixel's own samples), not
the point sample at the pixel centre; interior pixels of smooth shading agree with the centre
value to second order, and the variance image accounts for the rest.

Radiometric mapping (derivation in scripts/README.md). Our model per light:
    I = att * Ii * (Kd * max(0, N.L) + Ks * spec * [N.L > 0])
A Python-registered BSDF `xr_phong` whose eval() (which includes the cosine foreshortening in
Mitsuba 3) returns  Kd * cos + Ks * spec  (cos = N.L > 0, else 0)  gives, under
  - a `point` emitter of intensity Ii / kq:   L = (Ii / kq) / d^2 * eval = att * Ii * (...) for
    attenuation = [0, 0, kq] (Mitsuba's point lights always fall off as 1/d^2);
  - a `directional` emitter of irradiance Ii: L = Ii * eval (att = 1).
Ambient is not expressible (must be 0), nor attenuation other than [0, 0, kq], nor clamping
(scenes must stay below 1: checked by raycast_check.py), nor flat or Gouraud shading.

Several lights: `direct` picks one emitter at random per sample, which adds light-selection
noise. Light transport is linear in the emitters, so this script renders each light on its own
(deterministic direct lighting, noise only from the pixel footprint) and sums the means and the
variances (the renders are independent). --all-lights-at-once renders them together instead.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from xr_scene import SceneError, load_scene  # noqa: E402
from exr_io import write_exr, write_manifest  # noqa: E402

import mitsuba as mi  # noqa: E402

VARIANT = "scalar_rgb"
mi.set_variant(VARIANT)


class XrPhongBSDF(mi.BSDF):
    """SPEC section 4's diffuse + gated specular, as f * cos:
        eval(wi = to viewer, wo = to light) = Kd * cos_o + Ks * spec   if cos_o = N.L > 0, else 0
    with spec = max(0, R.V)^n, R = 2 (N.L) N - L  (R.V = 2 cos_o cos_i - wo.wi), or
    spec = max(0, N.H)^n, H = normalize(wo + wi) (blinn). N = (0, 0, 1) in the shading frame
    (the normalized interpolated vertex normal). Not gated on N.V: SPEC does not gate it either
    (one-sided, two_sided = false). Delta-free but never sampled: the integrator uses
    bsdf_samples = 0, so only eval() matters; sample()/pdf() return zero."""

    def __init__(self, props):
        mi.BSDF.__init__(self, props)
        self.kd = [props.get(f"kd_{c}", 0.0) for c in "rgb"]
        self.ks = [props.get(f"ks_{c}", 0.0) for c in "rgb"]
        self.n = props.get("n", 1.0)
        self.blinn = bool(props.get("blinn", False))
        flags = mi.BSDFFlags.DiffuseReflection | mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide
        self.m_components = [flags]
        self.m_flags = flags

    def _eval(self, si, wo):
        wi = si.wi
        cos_o = wo.z
        if not cos_o > 0:
            return mi.Color3f(0.0)
        if self.blinn:
            h = wo + wi
            ln = math.sqrt(h.x * h.x + h.y * h.y + h.z * h.z)
            x = h.z / ln if ln > 0 else 0.0
        else:
            x = 2.0 * cos_o * wi.z - (wo.x * wi.x + wo.y * wi.y + wo.z * wi.z)
        spec = x ** self.n if x > 0 else 0.0
        return mi.Color3f(self.kd[0] * cos_o + self.ks[0] * spec,
                          self.kd[1] * cos_o + self.ks[1] * spec,
                          self.kd[2] * cos_o + self.ks[2] * spec)

    def eval(self, ctx, si, wo, active=True):
        return self._eval(si, wo)

    def pdf(self, ctx, si, wo, active=True):
        return 0.0

    def eval_pdf(self, ctx, si, wo, active=True):
        return self._eval(si, wo), 0.0

    def sample(self, ctx, si, sample1, sample2, active=True):
        return mi.BSDFSample3f(), mi.Color3f(0.0)

    def to_string(self):
        return f"XrPhongBSDF[kd={self.kd}, ks={self.ks}, n={self.n}, blinn={self.blinn}]"


mi.register_bsdf("xr_phong", lambda props: XrPhongBSDF(props))


class XrRgbMomentIntegrator(mi.SamplingIntegrator):
    """Wraps a nested integrator (here `direct`) and records per-channel first and second
    moments of its samples as AOVs m1.R..B and m2.R..B. Mitsuba's own `moment` integrator
    converts each sample to CIE XYZ before squaring (even in scalar_rgb), so its second moments
    cannot give per-channel RGB variances; this one keeps RGB."""

    def __init__(self, props):
        mi.SamplingIntegrator.__init__(self, props)
        self.nested = props["nested"]

    def sample(self, scene, sampler, ray, medium=None, active=True):
        L, valid, _ = self.nested.sample(scene, sampler, ray, medium, active)
        r, g, b = L[0], L[1], L[2]
        return L, valid, [r, g, b, r * r, g * g, b * b]

    def aov_names(self):
        return ["m1.R", "m1.G", "m1.B", "m2.R", "m2.G", "m2.B"]

    def to_string(self):
        return f"XrRgbMomentIntegrator[nested={self.nested}]"


mi.register_integrator("xr_rgb_moment", lambda props: XrRgbMomentIntegrator(props))


def write_ply(path: Path, corners: np.ndarray, normals: np.ndarray) -> None:
    """Binary little-endian PLY, one vertex per triangle corner (normals as given)."""
    t = len(corners)
    v = np.concatenate([corners.reshape(-1, 3), normals.reshape(-1, 3)], 1).astype("<f4")
    f = np.empty(t, dtype=[("n", "u1"), ("i", "<i4", 3)])
    f["n"] = 3
    f["i"] = np.arange(3 * t, dtype="<i4").reshape(t, 3)
    head = (f"ply\nformat binary_little_endian 1.0\nelement vertex {3 * t}\n"
            "property float x\nproperty float y\nproperty float z\n"
            "property float nx\nproperty float ny\nproperty float nz\n"
            f"element face {t}\nproperty list uchar int vertex_indices\nend_header\n")
    with open(path, "wb") as fh:
        fh.write(head.encode())
        fh.write(v.tobytes())
        fh.write(f.tobytes())


def check_expressible(scene):
    problems = []
    if np.any(scene.ambient != 0):
        problems.append("ambient must be [0, 0, 0] (Mitsuba has no ambient term)")
    if np.any(scene.background != 0):
        problems.append("background must be [0, 0, 0] (the variance image would not include it)")
    if scene.camera.fov_y_deg is None:
        problems.append("orthographic cameras are not mapped")
    if scene.two_sided:
        problems.append("two_sided = true is not mapped")
    for i, l in enumerate(scene.lights):
        if l.kind == "point":
            a = l.attenuation
            if a is None or a[0] != 0 or a[1] != 0 or not a[2] > 0:
                problems.append(f"light {i}: attenuation must be [0, 0, kq] (Mitsuba is 1/d^2)")
    for i, o in enumerate(scene.objects):
        if o.shading != "phong":
            problems.append(f"object {i}: shading {o.shading!r}; Mitsuba expresses only phong "
                            "(interpolated normals per sample)")
        if np.any(o.material.Ka * scene.ambient != 0):
            pass
    if problems:
        raise SceneError("not expressible in Mitsuba: " + "; ".join(problems))


def emitter_dict(light):
    if light.kind == "point":
        kq = light.attenuation[2]
        # I = Ii / (kq d^2): Mitsuba's point light gives intensity / d^2
        return {"type": "point", "position": light.position.tolist(),
                "intensity": {"type": "rgb", "value": (light.intensity / kq).tolist()}}
    d = light.direction / np.linalg.norm(light.direction)
    return {"type": "directional", "direction": d.tolist(),
            "irradiance": {"type": "rgb", "value": light.intensity.tolist()}}


def build(scene, tmp: Path, lights, spp, seed):
    cam = scene.camera
    d = {
        "type": "scene",
        "integrator": {"type": "xr_rgb_moment",
                       "nested": {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0}},
        "sensor": {
            "type": "perspective",
            "fov": cam.fov_y_deg, "fov_axis": "y",
            "near_clip": cam.near, "far_clip": cam.far,
            # Mitsuba's look_at makes a frame whose +X points left; with its film's x to the
            # right this renders the same (non-mirrored) image as gluLookAt (checked against
            # raycast_check.py on xr_colored_spheres.toml: asymmetric in x and y).
            "to_world": mi.ScalarTransform4f().look_at(origin=cam.eye.tolist(),
                                                       target=cam.target.tolist(),
                                                       up=cam.up.tolist()),
            "film": {"type": "hdrfilm", "width": cam.width, "height": cam.height,
                     "rfilter": {"type": "box"}, "pixel_format": "rgba",
                     "component_format": "float32"},
            "sampler": {"type": "independent", "sample_count": spp, "seed": seed},
        },
    }
    for i, o in enumerate(scene.objects):
        ply = tmp / f"object{i}.ply"
        write_ply(ply, o.corners, o.normals)
        m = o.material
        d[f"object{i}"] = {
            "type": "ply", "filename": str(ply), "face_normals": False,
            "bsdf": {"type": "xr_phong",
                     **{f"kd_{c}": float(m.Kd[k]) for k, c in enumerate("rgb")},
                     **{f"ks_{c}": float(m.Ks[k]) for k, c in enumerate("rgb")},
                     "n": float(m.n), "blinn": scene.specular == "blinn"},
        }
    for i, l in enumerate(lights):
        d[f"light{i}"] = emitter_dict(l)
    return mi.load_dict(d)


def render_once(scene, lights, spp, seed):
    with tempfile.TemporaryDirectory() as tmp:
        ms = build(scene, Path(tmp), lights, spp, seed)
        mi.render(ms, spp=spp, seed=seed)
        bmp = ms.sensors()[0].film().bitmap()
    names = [f.name for f in bmp.struct_()]
    a = np.array(bmp, copy=False).astype(np.float64)
    ch = {n: a[..., i] for i, n in enumerate(names)}
    m1 = np.stack([ch["m1.R"], ch["m1.G"], ch["m1.B"]], -1)
    m2 = np.stack([ch["m2.R"], ch["m2.G"], ch["m2.B"]], -1)
    rgb = np.stack([ch["R"], ch["G"], ch["B"]], -1)
    assert np.allclose(m1, rgb, atol=1e-5), "moment integrator's first moment differs from RGB"
    var = np.maximum(m2 - m1 * m1, 0.0) / spp
    return m1, var, ch["A"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--all-lights-at-once", action="store_true")
    ap.add_argument("--manifest", help="write a provenance JSON here")
    a = ap.parse_args(argv)
    try:
        scene = load_scene(a.scene)
        check_expressible(scene)
    except (SceneError, KeyError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    groups = [scene.lights] if a.all_lights_at_once else [[l] for l in scene.lights]
    mean = 0.0
    var = 0.0
    alpha = None
    for k, g in enumerate(groups):
        m, v, al = render_once(scene, g, a.spp, a.seed + 1000 * k)
        mean = mean + m
        var = var + v
        alpha = al if alpha is None else alpha   # coverage: same geometry every time
    secs = time.perf_counter() - t0
    out = Path(a.output)
    img = np.concatenate([np.asarray(mean), alpha[..., None]], -1)
    write_exr(out, img)
    var_path = out.with_name(out.name[:-4] + ".var.exr") if out.name.endswith(".exr") else out.with_suffix(".var.exr")
    write_exr(var_path, np.asarray(var))
    print(f"{out}: {scene.camera.width}x{scene.camera.height}, {a.spp} spp x {len(groups)} render(s), "
          f"{secs:.1f} s", file=sys.stderr)
    if a.manifest:
        write_manifest(a.manifest, {
            "tool": "mitsuba", "version": mi.__version__, "variant": VARIANT,
            "scene": str(a.scene), "scene_sha256": scene.sha256,
            "image": out.name, "variance_image": var_path.name,
            "spp": a.spp, "seed": a.seed, "renders": len(groups),
            "lights_rendered_separately": not a.all_lights_at_once,
            "film": "hdrfilm, RGBA float32", "msaa": "n/a (Monte Carlo pixel integral)",
            "integrator": "xr_rgb_moment(direct, emitter_samples=1, bsdf_samples=0): per-channel RGB moments (Mitsuba's moment integrator squares XYZ)",
            "sampler": "independent", "rfilter": "box",
            "pixel": "box-filtered pixel integral (uniform positions in [x, x+1) x [y, y+1))",
            "channels": "OUT.exr: R,G,B = mean, A = covered fraction; OUT.var.exr: R,G,B = variance of the mean",
            "bsdf": "xr_phong (Python): eval = Kd*cos + Ks*spec for cos > 0",
            "specular": scene.specular, "render_seconds": round(secs, 2),
            "triangles": scene.triangle_count,
        })
    return 0


if __name__ == "__main__":
    sys.exit(main())
