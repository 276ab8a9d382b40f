#!/usr/bin/env python3
"""A small, independent software rasterizer for phong-oracle's JSON scenes (standard library only).

    python3 scripts/toy_renderer.py SCENE.json OUT.png [--bug NAME ...] [--format png|pfm]

It reads the scene that `phong-oracle export SCENE --json` writes (docs/scene-json.md) and
renders it with the conventions of docs/conventions.md, sharing no code with the oracle, so that
`phong-oracle check` can be tested against a renderer written the way a student would write one.
`--bug NAME` switches on a classic mistake (see BUGS below); several may be given. `--format`
defaults to pfm when OUT ends in .pfm, else png.

Pipeline, per triangle in the order of the JSON `triangles` array:
  1. world -> view -> clip space with the scene's own view and projection matrices;
  2. Sutherland-Hodgman clipping against the near and far planes in homogeneous clip space, then
     a fan of raster triangles (viewport matrix, x right, y down, origin at the top-left);
  3. per sample in each raster triangle's bounding box: edge functions with the top-left rule;
  4. per covered sample: the sample's view ray meets the *source* triangle's plane, which gives
     the view depth for the z-buffer (strictly nearer wins) and perspective-correct barycentrics;
then every sample's winner is shaded (flat, Gouraud or Phong) and the k x k samples of a pixel are
box-filtered over the background.

Exit status: 0 on success, 2 on bad input or an I/O error (message on stderr).
"""

import argparse
import json
import math
import os
import signal
import struct
import sys
import time
import zlib

BUGS = {
    "lv_instead_of_rv": "Phong specular uses L.V instead of R.V",
    "y_flipped": "image rows written upside down",
    "no_diffuse_clamp": "N.L not clamped at 0 in the diffuse term",
    "pixel_corner_sampling": "samples shifted by (-0.5, -0.5) px (pixel corners for 1 spp)",
    "unnormalized_normals": "Phong shading without renormalizing the interpolated normal",
    "light_vector_reversed": "L points from the light to the surface",
    "top_left_violation": "samples exactly on any edge count as covered",
    "viewport_off_by_one": "raster x, y scaled by width - 1 and height - 1",
    "missing_ambient": "no ambient term",
    "crash_on_directional": "dies by SIGSEGV when the scene has a directional light",
    "hang_on_many_lights": "loops forever when the scene has 3 or more lights",
    "garbage_output": "writes random-looking bytes instead of an image",
    "no_output": "writes nothing",
}


class SceneError(Exception):
    """Bad input: reported on stderr with exit status 2."""


# ----------------------------------------------------------------------------- 3-vectors as tuples

def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def normalize(a):
    """a / |a|, or None for the zero vector (a degenerate direction is data, not an error)."""
    length = math.sqrt(dot(a, a))
    return None if length == 0.0 else (a[0] / length, a[1] / length, a[2] / length)


def weighted(vs, w):
    """w0 vs[0] + w1 vs[1] + w2 vs[2] (interpolation with barycentric weights)."""
    return add(add(scale(vs[0], w[0]), scale(vs[1], w[1])), scale(vs[2], w[2]))


def mat_vec(m, v):
    """4x4 row-major matrix times the column (v, 1) for a 3-vector v, or times a 4-vector v."""
    x, y, z = v[0], v[1], v[2]
    w = v[3] if len(v) == 4 else 1.0
    return tuple(r[0] * x + r[1] * y + r[2] * z + r[3] * w for r in m)


# ----------------------------------------------------------------------------- loading

def _number(x, where):
    # bool is an int subclass in Python; true/false are not numbers in a scene.
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        raise SceneError(f"{where}: expected a finite number, got {json.dumps(x)}")
    return float(x)


def _vector(x, n, where):
    if not isinstance(x, list) or len(x) != n:
        raise SceneError(f"{where}: expected a list of {n} numbers")
    return tuple(_number(v, f"{where}[{i}]") for i, v in enumerate(x))


def _matrix(x, where):
    if not isinstance(x, list) or len(x) != 4:
        raise SceneError(f"{where}: expected 4 rows of 4 numbers")
    return [_vector(row, 4, f"{where}[{i}]") for i, row in enumerate(x)]


def _flag(x, where):
    if not isinstance(x, bool):
        raise SceneError(f"{where}: expected true or false, got {json.dumps(x)}")
    return x


def _choice(x, allowed, where):
    if x not in allowed:
        raise SceneError(f"{where}: expected one of {', '.join(allowed)}, got {json.dumps(x)}")
    return x


def load_scene(path):
    """The scene as plain Python values (tuples for vectors), checked enough to render safely."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f, parse_constant=lambda c: _number(c, "JSON constant"))
    except OSError as e:
        raise SceneError(f"cannot read {path}: {e.strerror}")
    except ValueError as e:
        raise SceneError(f"{path} is not valid JSON: {e}")
    try:
        return _checked(doc)
    except (KeyError, TypeError, AttributeError) as e:
        raise SceneError(f"{path}: missing or malformed key {e}")


def _checked(doc):
    if doc.get("format") != "phong-oracle-scene" or doc.get("version") != 1:
        raise SceneError('not a phong-oracle scene (format "phong-oracle-scene", version 1)')
    c = doc["camera"]
    width, height = c["width"], c["height"]
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 16384:
            raise SceneError(f"camera.{name}: expected an integer in 1..16384")
    camera = {
        "eye": _vector(c["eye"], 3, "camera.eye"),
        "width": width,
        "height": height,
        "view": _matrix(c["view_matrix"], "camera.view_matrix"),
        "projection": _matrix(c["projection_matrix"], "camera.projection_matrix"),
        "viewport": _matrix(c["viewport_matrix"], "camera.viewport_matrix"),
    }
    lights = []
    for i, l in enumerate(doc["lights"]):
        kind = _choice(l["kind"], ("point", "directional"), f"lights[{i}].kind")
        light = {"kind": kind, "intensity": _vector(l["intensity"], 3, f"lights[{i}].intensity")}
        if kind == "point":
            light["position"] = _vector(l["position"], 3, f"lights[{i}].position")
            att = l.get("attenuation")
            if att is not None:
                att = _vector(att, 3, f"lights[{i}].attenuation")
            light["attenuation"] = att
        else:
            light["direction"] = _vector(l["direction"], 3, f"lights[{i}].direction")
        lights.append(light)
    materials = []
    for i, m in enumerate(doc["materials"]):
        mat = {k: _vector(m[k], 3, f"materials[{i}].{k}") for k in ("ka", "kd", "ks")}
        mat["n"] = _number(m["n"], f"materials[{i}].n")
        materials.append(mat)
    triangles = []
    for i, t in enumerate(doc["triangles"]):
        where = f"triangles[{i}]"
        if not isinstance(t["positions"], list) or len(t["positions"]) != 3 \
                or not isinstance(t["normals"], list) or len(t["normals"]) != 3:
            raise SceneError(f"{where}: expected 3 positions and 3 normals")
        m = t["material"]
        if isinstance(m, bool) or not isinstance(m, int) or not 0 <= m < len(materials):
            raise SceneError(f"{where}.material: not an index into materials")
        face = t["face_normal"]
        triangles.append({
            "p": [_vector(p, 3, f"{where}.positions[{j}]") for j, p in enumerate(t["positions"])],
            "n": [_vector(n, 3, f"{where}.normals[{j}]") for j, n in enumerate(t["normals"])],
            "face": None if face is None else _vector(face, 3, f"{where}.face_normal"),
            "material": materials[m],
            "shading": _choice(t["shading"], ("flat", "gouraud", "phong"), f"{where}.shading"),
        })
    r = doc["render"]
    spp = r["samples_per_pixel"]
    k = math.isqrt(spp) if isinstance(spp, int) and not isinstance(spp, bool) and spp > 0 else 0
    if k == 0 or k * k != spp:
        raise SceneError("render.samples_per_pixel: expected a square number k*k >= 1")
    render = {
        "specular": _choice(r["specular"], ("phong", "blinn"), "render.specular"),
        "clamp": _flag(r["clamp"], "render.clamp"),
        "two_sided": _flag(r["two_sided"], "render.two_sided"),
        "background": _vector(r["background"], 3, "render.background"),
        "encoding": _choice(r["encoding"], ("linear", "srgb"), "render.encoding"),
        "k": k,
        "flat_color": _choice(r["flat_color"], ("centroid", "provoking_vertex"),
                              "render.flat_color"),
    }
    return {"camera": camera, "ambient": _vector(doc["ambient"], 3, "ambient"), "lights": lights,
            "materials": materials, "triangles": triangles, "render": render}


# ----------------------------------------------------------------------------- camera

class Camera:
    """The scene's matrices, used in the natural order clip = P (V [p, 1]), raster = M [ndc, 1].

    Multiplying through in that order (and nothing more) keeps raster positions exact whenever
    the exact values are small dyadic numbers, which the top-left rule needs on shared edges.
    """

    def __init__(self, cam, bugs):
        self.eye = cam["eye"]
        self.width, self.height = cam["width"], cam["height"]
        self.view, self.proj = cam["view"], cam["projection"]
        last = self.proj[3]
        if last == (0.0, 0.0, -1.0, 0.0):
            self.perspective = True       # gluPerspective: w = -z_view, the view depth
        elif last == (0.0, 0.0, 0.0, 1.0):
            self.perspective = False      # glOrtho: w = 1
        else:
            raise SceneError("camera.projection_matrix: the last row is neither [0, 0, -1, 0] "
                             "(perspective) nor [0, 0, 0, 1] (orthographic)")
        self.viewport = cam["viewport"]
        if "viewport_off_by_one" in bugs:
            # The slip: scaling NDC by (width - 1) / 2 "because the last pixel is width - 1".
            w, h = self.width - 1, self.height - 1
            self.viewport = [(w / 2, 0.0, 0.0, w / 2), (0.0, -h / 2, 0.0, h / 2),
                             (0.0, 0.0, 0.5, 0.5), (0.0, 0.0, 0.0, 1.0)]

    def to_view(self, p):
        return mat_vec(self.view, p)[:3]

    def to_clip(self, v):
        return mat_vec(self.proj, v)

    def to_raster(self, clip):
        """(x, y) in raster space of a clip-space point with w > 0."""
        w = clip[3]
        raster = mat_vec(self.viewport, (clip[0] / w, clip[1] / w, clip[2] / w))
        return raster[0], raster[1]

    def ray_x(self, xr):
        """The x parts (origin x, direction x) of the view-space ray through raster column xr.

        The viewport is a scale plus an offset per axis, so NDC x = (xr - M03) / M00; then the
        projection is undone at view depth 1 (perspective) or 0 (orthographic, parallel rays).
        The ray's direction has z = -1, so the ray parameter at a point is its view depth.
        """
        xn = (xr - self.viewport[0][3]) / self.viewport[0][0]
        p = self.proj[0]
        if self.perspective:
            return 0.0, (xn + p[2]) / p[0]
        return (xn - p[3]) / p[0], 0.0

    def ray_y(self, yr):
        yn = (yr - self.viewport[1][3]) / self.viewport[1][1]
        p = self.proj[1]
        if self.perspective:
            return 0.0, (yn + p[2]) / p[1]
        return (yn - p[3]) / p[1], 0.0


def clip_near_far(poly):
    """Sutherland-Hodgman clipping of a polygon of clip-space points (x, y, z, w) against the
    near plane (z >= -w) and the far plane (z <= w) of OpenGL's clip volume. A point on a plane
    is inside. Inside vertices pass through untouched, so unclipped triangles keep their bits."""
    for plane in (lambda c: c[2] + c[3], lambda c: c[3] - c[2]):
        if len(poly) < 3:
            return []
        out = []
        for i, a in enumerate(poly):
            b = poly[(i + 1) % len(poly)]
            fa, fb = plane(a), plane(b)
            if fa >= 0:
                out.append(a)
            if (fa >= 0) != (fb >= 0):
                # New vertex from the inside end toward the outside end, so that both triangles
                # sharing an edge compute the same point.
                inside, outside, fi, fo = (a, b, fa, fb) if fa >= 0 else (b, a, fb, fa)
                t = fi / (fi - fo)
                out.append(tuple(inside[j] + (outside[j] - inside[j]) * t for j in range(4)))
        poly = out
    return poly if len(poly) >= 3 else []


# ----------------------------------------------------------------------------- illumination

def illuminate(p, n, mat, scene, bugs):
    """The Phong model at point p with normal n, per channel:
    I = Ka Ia + sum_i att_i Ii (Kd max(0, N.L) + Ks spec [N.L > 0]), clamped if render.clamp."""
    render = scene["render"]
    v = normalize(sub(scene["camera"]["eye"], p))          # None when the eye is at p
    if render["two_sided"] and v is not None and dot(n, v) < 0:
        n = scale(n, -1.0)
    if "missing_ambient" in bugs:
        total = [0.0, 0.0, 0.0]
    else:
        total = [mat["ka"][c] * scene["ambient"][c] for c in range(3)]
    for light in scene["lights"]:
        att = 1.0
        if light["kind"] == "point":
            to_light = sub(light["position"], p)
            dist = math.sqrt(dot(to_light, to_light))
            if dist == 0.0:
                continue                                     # light at p: no direction, nothing
            l = (to_light[0] / dist, to_light[1] / dist, to_light[2] / dist)
            if light["attenuation"] is not None:
                kc, kl, kq = light["attenuation"]
                denom = kc + kl * dist + kq * dist * dist
                if denom == 0.0:
                    continue
                att = 1.0 / denom
        else:
            l = scale(light["direction"], -1.0)              # toward the light
        if "light_vector_reversed" in bugs:
            l = scale(l, -1.0)
        n_dot_l = dot(n, l)
        diffuse = n_dot_l if "no_diffuse_clamp" in bugs else max(0.0, n_dot_l)
        spec = 0.0
        if n_dot_l > 0 and v is not None:
            if render["specular"] == "phong":
                if "lv_instead_of_rv" in bugs:
                    base = dot(l, v)
                else:
                    r = sub(scale(n, 2.0 * n_dot_l), l)       # R = 2 (N.L) N - L
                    base = dot(r, v)
            else:
                h = normalize(add(l, v))                     # None when L = -V
                base = 0.0 if h is None else dot(n, h)
            # max(0, x)^n is 0 for x <= 0 even when n = 0; a base a hair above 1 (round-off)
            # must not blow up under a large n.
            spec = min(base, 1.0) ** mat["n"] if base > 0 else 0.0
        for c in range(3):
            ii = light["intensity"][c] * att
            total[c] += ii * mat["kd"][c] * diffuse + ii * mat["ks"][c] * spec
    if render["clamp"]:
        total = [min(1.0, max(0.0, x)) for x in total]
    return tuple(total)


class Surface:
    """One source triangle's shading: the flat colour, the three Gouraud colours, or (Phong) what
    is interpolated per sample."""

    def __init__(self, tri, scene, bugs):
        self.p, self.face, self.mat = tri["p"], tri["face"], tri["material"]
        self.mode = tri["shading"]
        self.scene, self.bugs = scene, bugs
        # For Phong the stored normals are interpolated as they are: a "none" normal [0, 0, 0]
        # adds nothing at its vertex. Where one normal is evaluated alone, it means the face's.
        self.n = tri["n"]
        alone = [self.face if n == (0.0, 0.0, 0.0) else n for n in self.n]
        if self.mode == "flat":
            if scene["render"]["flat_color"] == "provoking_vertex":
                self.color = illuminate(self.p[2], alone[2], self.mat, scene, bugs)  # GL_FLAT
            else:
                c = add(add(self.p[0], self.p[1]), self.p[2])
                centroid = (c[0] / 3.0, c[1] / 3.0, c[2] / 3.0)
                self.color = illuminate(centroid, self.face, self.mat, scene, bugs)
        elif self.mode == "gouraud":
            self.colors = [illuminate(self.p[i], alone[i], self.mat, scene, bugs) for i in range(3)]

    def shade(self, b):
        """The colour at barycentric weights b of the source triangle's vertices."""
        if self.mode == "flat":
            return self.color
        if self.mode == "gouraud":
            return weighted(self.colors, b)
        p = weighted(self.p, b)
        n = weighted(self.n, b)
        if dot(n, n) == 0.0:
            n = self.face
        elif "unnormalized_normals" not in self.bugs:
            n = normalize(n)
        return illuminate(p, n, self.mat, self.scene, self.bugs)


# ----------------------------------------------------------------------------- rasterization

def edge(a, b, p):
    """Twice the signed area of (a, b, p) in raster space, y down: > 0 when p lies to the right
    of a -> b as seen on screen. Differences first, so small dyadic inputs give exact results."""
    return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])


class Plane:
    """A source triangle's plane in view space, for intersecting sample rays with it.

    With n = e1 x e2 (e1 = v1 - v0, e2 = v2 - v0), a point X on the plane has barycentric
    weights b1 = (X - v0).g1 and b2 = (X - v0).g2 for g1 = (e2 x n) / |n|^2, g2 = (n x e1) / |n|^2:
    X - v0 = b1 e1 + b2 e2, and g1.e1 = g2.e2 = 1, g1.e2 = g2.e1 = 0. Weights of the point where
    the sample's ray meets the plane are the perspective-correct ones.
    """

    def __init__(self, v):
        e1, e2 = sub(v[1], v[0]), sub(v[2], v[0])
        self.v0 = v[0]
        self.n = cross(e1, e2)
        nn = dot(self.n, self.n)
        self.ok = nn > 0.0 and math.isfinite(nn)
        if self.ok:
            self.h = dot(self.n, v[0])
            self.g1 = scale(cross(e2, self.n), 1.0 / nn)
            self.g2 = scale(cross(self.n, e1), 1.0 / nn)


def render(scene, bugs):
    """Linear RGBA pixels, rows top to bottom: alpha is the covered fraction of the samples."""
    cam = Camera(scene["camera"], bugs)
    k = scene["render"]["k"]
    cols, rows = cam.width * k, cam.height * k
    # Sample c of a row (c = k x + i) sits at (c + 0.5) / k, the centre of its stratum; the
    # corner bug shifts the grid by half a pixel, (c + 0.5 - k / 2) / k (= c for k = 1).
    offset = 0.5 - 0.5 * k if "pixel_corner_sampling" in bugs else 0.5
    xs = [(c + offset) / k for c in range(cols)]
    ys = [(r + offset) / k for r in range(rows)]
    ray_xs = [cam.ray_x(x) for x in xs]
    ray_ys = [cam.ray_y(y) for y in ys]
    depth = [math.inf] * (cols * rows)
    owner = [None] * (cols * rows)
    weights = [None] * (cols * rows)

    def draw(a, b, c, plane, surface):
        area = edge(a, b, c)
        if area == 0.0:
            return
        if area < 0.0:
            b, c = c, b                      # both windings: make the interior positive
        tri = (a, b, c)
        # An edge a -> b with d = b - a has the interior along (-d.y, d.x): it is a left edge
        # when that points to +x (d.y < 0), a top edge when horizontal with it pointing down.
        owns = []
        for i in range(3):
            d = sub2(tri[(i + 1) % 3], tri[i])
            owns.append(d[1] < 0.0 or (d[1] == 0.0 and d[0] > 0.0))
        if "top_left_violation" in bugs:
            owns = [True, True, True]        # the slip: ">= 0" on every edge
        (ax, ay), (bx, by), (cx, cy) = tri
        e = ((ax, ay, bx - ax, by - ay), (bx, by, cx - bx, cy - by), (cx, cy, ax - cx, ay - cy))
        c0, c1 = sample_range(min(ax, bx, cx), max(ax, bx, cx), k, offset, cols)
        r0, r1 = sample_range(min(ay, by, cy), max(ay, by, cy), k, offset, rows)
        n0, n1, n2 = plane.n
        t0, t1, t2 = owns
        (p0x, p0y, d0x, d0y), (p1x, p1y, d1x, d1y), (p2x, p2y, d2x, d2y) = e
        for r in range(r0, r1 + 1):
            sy = ys[r]
            # The edge functions' y parts are constant along the row.
            w0, w1, w2 = d0x * (sy - p0y), d1x * (sy - p1y), d2x * (sy - p2y)
            oy, dy = ray_ys[r]
            base = r * cols
            for col in range(c0, c1 + 1):
                sx = xs[col]
                f0 = w0 - d0y * (sx - p0x)
                if not (f0 > 0.0 or (f0 == 0.0 and t0)):
                    continue
                f1 = w1 - d1y * (sx - p1x)
                if not (f1 > 0.0 or (f1 == 0.0 and t1)):
                    continue
                f2 = w2 - d2y * (sx - p2x)
                if not (f2 > 0.0 or (f2 == 0.0 and t2)):
                    continue
                # The view ray o + t d with d.z = -1, so t is the view depth of the hit.
                ox, dx = ray_xs[col]
                denom = n0 * dx + n1 * dy - n2
                if denom == 0.0:
                    continue                 # plane seen exactly edge-on: no area to see
                t = (plane.h - n0 * ox - n1 * oy) / denom
                i = base + col
                if not t < depth[i]:
                    continue                 # strictly nearer wins; a tie keeps the first drawn
                q = (ox + t * dx - plane.v0[0], oy + t * dy - plane.v0[1], -t - plane.v0[2])
                b1, b2 = dot(q, plane.g1), dot(q, plane.g2)
                depth[i] = t
                owner[i] = surface
                weights[i] = clean_weights(1.0 - b1 - b2, b1, b2)

    for tri in scene["triangles"]:
        if tri["face"] is None:
            continue                         # zero area: no normal, draws nothing
        view = [cam.to_view(p) for p in tri["p"]]
        plane = Plane(view)
        if not plane.ok:
            continue
        surface = Surface(tri, scene, bugs)
        clipped = clip_near_far([cam.to_clip(v) for v in view])
        raster = [cam.to_raster(c) for c in clipped]
        for i in range(1, len(raster) - 1):  # a fan over the clipped convex polygon
            draw(raster[0], raster[i], raster[i + 1], plane, surface)

    # Box filter: each pixel averages its k x k samples, the background where none is covered.
    background = scene["render"]["background"]
    image = []
    for y in range(cam.height):
        row = []
        for x in range(cam.width):
            total, covered = (0.0, 0.0, 0.0), 0
            for j in range(k):
                for i in range(k):
                    s = (y * k + j) * cols + x * k + i
                    if owner[s] is None:
                        total = add(total, background)
                    else:
                        total = add(total, owner[s].shade(weights[s]))
                        covered += 1
            row.append((total[0] / (k * k), total[1] / (k * k), total[2] / (k * k), covered / (k * k)))
        image.append(row)
    if "y_flipped" in bugs:
        image.reverse()
    return image


def sub2(a, b):
    return (a[0] - b[0], a[1] - b[1])


def sample_range(lo, hi, k, offset, n):
    """Inclusive range of sample indices c whose position (c + offset) / k may lie in [lo, hi],
    one sample wider on each side than needed (the edge functions decide), clipped to 0..n-1."""
    first = max(0, math.floor(lo * k - offset) - 1)
    last = min(n - 1, math.ceil(hi * k - offset) + 1)
    return first, last


def clean_weights(b0, b1, b2):
    """Barycentric weights clamped to >= 0 and rescaled to sum 1: an inside sample's weights are
    in [0, 1] exactly, so this only removes round-off (Gouraud stays within its vertex colours)."""
    b0, b1, b2 = max(b0, 0.0), max(b1, 0.0), max(b2, 0.0)
    s = b0 + b1 + b2
    if not (s > 0.0 and math.isfinite(s)):
        return (1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0)
    return (b0 / s, b1 / s, b2 / s)


# ----------------------------------------------------------------------------- output

def code(v, encoding):
    """An 8-bit code: v clamped to [0, 1], sRGB-encoded if asked, round(255 v) half up."""
    v = min(1.0, max(0.0, v))
    if encoding == "srgb":
        v = 12.92 * v if v <= 0.0031308 else 1.055 * v ** (1 / 2.4) - 0.055
    x = 255.0 * v
    r = math.floor(x)
    return int(r) + (1 if x - r >= 0.5 else 0)   # x - r is exact, unlike x + 0.5


def png_bytes(image, encoding):
    """An 8-bit RGBA PNG: one IDAT, every row with filter type 0 (none)."""
    height, width = len(image), len(image[0])
    raw = bytearray()
    for row in image:
        raw.append(0)
        for r, g, b, a in row:
            raw += bytes((code(r, encoding), code(g, encoding), code(b, encoding), code(a, "linear")))

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)  # 8 bits, RGBA
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(bytes(raw))) + chunk(b"IEND", b""))


def pfm_bytes(image):
    """A colour PFM: linear float RGB, little-endian (scale -1.0), rows stored bottom to top."""
    height, width = len(image), len(image[0])
    out = bytearray(f"PF\n{width} {height}\n-1.0\n".encode("ascii"))
    for row in reversed(image):
        for r, g, b, _ in row:
            out += struct.pack("<3f", r, g, b)
    return bytes(out)


def garbage_bytes():
    """4 KiB that look random and are no image format (a CRC-32 chain; deterministic)."""
    words, x = [], 0x5EED
    for _ in range(1024):
        x = zlib.crc32(struct.pack("<I", x))
        words.append(struct.pack("<I", x))
    return b"GARBAGE!" + b"".join(words)


def write_atomically(path, data):
    """Write to a temporary file beside `path`, then rename it over `path`: a reader never sees
    a half-written image."""
    directory = os.path.dirname(os.path.abspath(path))
    tmp = os.path.join(directory, f".{os.path.basename(path)}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except OSError:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


# ----------------------------------------------------------------------------- command line

def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scene", help="scene JSON (phong-oracle export SCENE --json)")
    parser.add_argument("out", help="output image")
    parser.add_argument("--bug", action="append", default=[], choices=sorted(BUGS),
                        metavar="NAME", help="switch on a mistake: " + ", ".join(sorted(BUGS)))
    parser.add_argument("--format", choices=("png", "pfm"),
                        help="output format (default: pfm if OUT ends in .pfm, else png)")
    args = parser.parse_args(argv)   # a bad argument exits with status 2
    bugs = set(args.bug)
    if args.format is None:
        args.format = "pfm" if args.out.lower().endswith(".pfm") else "png"
    try:
        scene = load_scene(args.scene)
        kinds = [light["kind"] for light in scene["lights"]]
        if "crash_on_directional" in bugs and "directional" in kinds:
            # What a null-pointer dereference in a C extension does to the process.
            os.kill(os.getpid(), signal.SIGSEGV)
        if "hang_on_many_lights" in bugs and len(kinds) >= 3:
            while True:                      # a loop whose exit condition never comes true
                time.sleep(1)
        if "no_output" in bugs:
            return 0
        if "garbage_output" in bugs:
            data = garbage_bytes()
        else:
            image = render(scene, bugs)
            data = pfm_bytes(image) if args.format == "pfm" else png_bytes(image, scene["render"]["encoding"])
        write_atomically(args.out, data)
    except SceneError as e:
        print(f"toy_renderer: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"toy_renderer: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
