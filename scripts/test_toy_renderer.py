#!/usr/bin/env python3
"""Self-test of scripts/toy_renderer.py on small hand-written JSON scenes (standard library only).

    python3 scripts/test_toy_renderer.py        # prints "N passed, M failed"; exit 0 when M = 0

Expected values are derived by hand in the comments. The scenes are built here from eye, target,
up and the projection's parameters with the textbook matrices (gluLookAt, gluPerspective,
glOrtho, and the viewport map of docs/conventions.md#raster-space-and-pixel-centres), as
`phong-oracle export` writes them (docs/scene-json.md).
"""

import json
import math
import os
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
RENDERER = os.path.join(HERE, "toy_renderer.py")
sys.path.insert(0, HERE)
import toy_renderer as toy  # noqa: E402

TMP = tempfile.mkdtemp(prefix="toy_renderer_test.")


# ----------------------------------------------------------------------------- scene building

def look_at(eye, target, up):
    """gluLookAt: rows s, u, -f with the eye's translation; p_view = M [p, 1]."""
    f = toy.normalize(toy.sub(target, eye))
    s = toy.normalize(toy.cross(f, up))
    u = toy.cross(s, f)
    return [list(s) + [-toy.dot(s, eye)], list(u) + [-toy.dot(u, eye)],
            [-x for x in f] + [toy.dot(f, eye)], [0, 0, 0, 1]]


def scene(triangles, *, eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), fov=None, ortho=None,
          width=16, height=16, near=0.1, far=100.0, ambient=(0, 0, 0), lights=(), materials=None,
          shading="flat", spp=1, **render):
    """A version-1 JSON scene. `triangles`: lists of three positions, or dicts with `positions`
    and optionally `normals`, `material`, `shading`. Exactly one of fov / ortho is given."""
    aspect = width / height
    if fov is not None:
        t = 1 / math.tan(math.radians(fov) / 2)
        proj = [[t / aspect, 0, 0, 0], [0, t, 0, 0],
                [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)], [0, 0, -1, 0]]
    else:
        hh = ortho / 2
        proj = [[1 / (hh * aspect), 0, 0, 0], [0, 1 / hh, 0, 0],
                [0, 0, -2 / (far - near), -(far + near) / (far - near)], [0, 0, 0, 1]]
    tris = []
    for t in triangles:
        t = t if isinstance(t, dict) else {"positions": t}
        p = [tuple(map(float, q)) for q in t["positions"]]
        face = toy.normalize(toy.cross(toy.sub(p[0], p[2]), toy.sub(p[1], p[2])))
        tris.append({"positions": p, "normals": t.get("normals", [face or (0, 0, 0)] * 3),
                     "face_normal": face, "material": t.get("material", 0), "object": 0,
                     "shading": t.get("shading", shading)})
    settings = {"shading": shading, "visibility": "zbuffer", "specular": "phong", "clamp": True,
                "two_sided": False, "background": [0, 0, 0], "encoding": "linear",
                "samples_per_pixel": spp, "flat_color": "centroid"}
    settings.update(render)
    doc = {
        "format": "phong-oracle-scene", "version": 1, "source": "test_toy_renderer.py",
        "camera": {"eye": eye, "target": target, "up": up,
                   "projection": "perspective" if fov is not None else "orthographic",
                   "fov_y_deg": fov, "ortho_height": ortho, "width": width, "height": height,
                   "near": near, "far": far, "view_matrix": look_at(eye, target, up),
                   "projection_matrix": proj,
                   "viewport_matrix": [[width / 2, 0, 0, width / 2],
                                       [0, -height / 2, 0, height / 2],
                                       [0, 0, 0.5, 0.5], [0, 0, 0, 1]]},
        "ambient": list(ambient),
        "lights": list(lights),
        "materials": materials or [{"name": "white", "ka": [1, 1, 1], "kd": [0, 0, 0],
                                    "ks": [0, 0, 0], "n": 1}],
        "objects": [{"index": 0, "shading": shading, "mesh": None, "first_triangle": 0,
                     "triangle_count": len(tris)}],
        "triangles": tris,
        "render": settings,
    }
    return json.loads(json.dumps(doc))  # tuples become lists, as in a file


def point_light(position, intensity, attenuation=None):
    return {"kind": "point", "position": list(position), "intensity": list(intensity),
            "attenuation": attenuation}


def directional_light(direction, intensity):
    return {"kind": "directional", "direction": list(direction), "intensity": list(intensity)}


TUTORIAL_MATERIAL = {"name": "white", "ka": [0.7] * 3, "kd": [0.9] * 3, "ks": [0.6] * 3, "n": 10}


# ----------------------------------------------------------------------------- running and reading

def run(sc, *bugs, fmt="png", timeout=60):
    """Renders `sc` (a dict, or raw text to be written as the scene file); returns
    (completed process, output path)."""
    n = len(os.listdir(TMP))
    path = os.path.join(TMP, f"scene{n}.json")
    out = os.path.join(TMP, f"out{n}.{fmt}")
    with open(path, "w") as f:
        f.write(sc if isinstance(sc, str) else json.dumps(sc))
    cmd = [sys.executable, RENDERER, path, out, "--format", fmt]
    for b in bugs:
        cmd += ["--bug", b]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout), out


def read_png(path):
    """Rows of (r, g, b, a) codes from an 8-bit RGBA PNG with filter type 0 (the renderer's)."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height = struct.unpack(">II", body[:8])
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = 1 + 4 * width
    rows = []
    for y in range(height):
        line = raw[y * stride:(y + 1) * stride]
        assert line[0] == 0, "unexpected PNG filter"
        rows.append([tuple(line[1 + 4 * x:5 + 4 * x]) for x in range(width)])
    return rows


def read_pfm(path):
    """Rows of (r, g, b), top row first, from a little-endian colour PFM."""
    data = open(path, "rb").read()
    magic, dims, scl, rest = data.split(b"\n", 3)
    assert magic == b"PF" and float(scl) < 0
    width, height = map(int, dims.split())
    vals = struct.unpack(f"<{3 * width * height}f", rest)
    rows = [[vals[3 * (y * width + x):3 * (y * width + x) + 3] for x in range(width)]
            for y in range(height)]
    return rows[::-1]


def rendered(sc, *bugs, fmt="png"):
    proc, out = run(sc, *bugs, fmt=fmt)
    assert proc.returncode == 0, f"exit {proc.returncode}: {proc.stderr}"
    return read_pfm(out) if fmt == "pfm" else read_png(out)


def close(a, b, tol, what=""):
    assert abs(a - b) <= tol, f"{what}: expected {b}, got {a}, difference {a - b}, allowed {tol}"


# ----------------------------------------------------------------------------- tests

TESTS = []


def test(f):
    TESTS.append(f)
    return f


@test
def tutorial_point_breakdown():
    # The tutorial triangle P1 = (1,1,1), P2 = (0,2,1), P3 = (0,0,1): face normal
    # (P1 - P3) x (P2 - P3) = (1,1,0) x (0,2,0) = (0,0,2) -> N = (0,0,1). At P = (0.333, 1, 1):
    #   ambient  = 0.7 * 0.1                                            = 0.07
    #   L = (0.667, 0, 4) / 4.055229, N.L = 0.986380
    #   diffuse  = 0.5 * 0.9 * 0.986380                                 = 0.443871
    #   V = (0.667, 1, 4) / 4.176708, R = 2 (N.L) N - L = (-0.164478, 0, 0.986380)
    #   R.V = (-0.109707 + 3.945521) / 4.176708 = 0.918381, ^10 = 0.426810
    #   specular = 0.5 * 0.6 * 0.426810                                 = 0.128043
    #   total = 0.641914 (the tutorial's 0.738 used L.V = 0.971 in place of R.V)
    sc = toy._checked(scene([[(1, 1, 1), (0, 2, 1), (0, 0, 1)]], eye=(1, 2, 5),
                            ambient=(0.1,) * 3, lights=[point_light((1, 1, 5), (0.5,) * 3)],
                            materials=[TUTORIAL_MATERIAL], fov=45))
    mat = sc["materials"][0]
    total = toy.illuminate((0.333, 1, 1), (0, 0, 1), mat, sc, set())
    close(total[0], 0.641914, 1e-6, "total")
    no_ambient = toy.illuminate((0.333, 1, 1), (0, 0, 1), mat, sc, {"missing_ambient"})
    close(total[0] - no_ambient[0], 0.07, 1e-12, "ambient")
    # The tutorial's slip: 0.07 + 0.443871 + 0.3 * 0.971^10 (= 0.224) = 0.738.
    lv = toy.illuminate((0.333, 1, 1), (0, 0, 1), mat, sc, {"lv_instead_of_rv"})
    close(lv[0], 0.738, 1e-3, "L.V total")


@test
def tutorial_triangle_flat_render():
    # Flat shading evaluates once at the exact centroid (1/3, 1, 1), so every covered pixel holds
    # illuminate(centroid): within 2e-4 of the tutorial point's 0.641914 (P moved by 3.3e-4).
    sc = scene([[(1, 1, 1), (0, 2, 1), (0, 0, 1)]], eye=(1, 2, 5), target=(0.333, 1, 1),
               ambient=(0.1,) * 3, lights=[point_light((1, 1, 5), (0.5,) * 3)],
               materials=[TUTORIAL_MATERIAL], fov=45, width=32, height=32)
    expected = toy.illuminate((1 / 3, 1.0, 1.0), (0, 0, 1), toy._checked(sc)["materials"][0],
                              toy._checked(sc), set())[0]
    close(expected, 0.641914, 2e-4, "centroid")
    img = rendered(sc, fmt="pfm")
    centre = img[16][16]
    close(centre[0], expected, 1e-6, "centre pixel (f32)")
    assert img[0][0] == (0.0, 0.0, 0.0), "corner is background"


def square_halves():
    # Orthographic, 16 world units over 16 px, eye on +z: raster = (x + 8, 8 - y). The square
    # with raster corners (2.5, 2.5) and (12.5, 12.5) is cut along its diagonal, which passes
    # through the sample centres (n + 0.5, n + 0.5). Upper-right half U, lower-left half L.
    a, b, c, d = (-5.5, 5.5, 0), (4.5, 5.5, 0), (4.5, -4.5, 0), (-5.5, -4.5, 0)
    return [a, b, c], [a, c, d]


@test
def top_left_rule_covers_each_sample_once():
    # Covered samples: centres x, y in 2.5 .. 11.5 (the top and left sides at 2.5 are owned,
    # the right and bottom sides at 12.5 are not): 10 x 10 = 100 pixels, each exactly once.
    # The diagonal is a left edge of U (U lies to its right), so U owns its 10 samples.
    upper, lower = square_halves()
    alpha = lambda img: [[p[3] for p in row] for row in img]
    u = alpha(rendered(scene([upper], ortho=16)))
    lo = alpha(rendered(scene([lower], ortho=16)))
    both = alpha(rendered(scene([upper, lower], ortho=16)))
    for y in range(16):
        for x in range(16):
            inside = 2 <= x <= 11 and 2 <= y <= 11
            assert u[y][x] + lo[y][x] == (255 if inside else 0), f"pixel ({x}, {y})"
            assert both[y][x] == (255 if inside else 0), f"pixel ({x}, {y})"
            if inside and x == y:
                assert u[y][x] == 255, f"diagonal sample ({x}, {y}) belongs to U"


@test
def top_left_violation_covers_shared_edges_twice():
    # With ">= 0" on every edge both halves cover the 10 diagonal samples, and each also takes
    # its right or bottom side: U its right side x = 12.5 (rows 2.5 .. 12.5, 11 samples),
    # L its bottom side y = 12.5 (columns 2.5 .. 12.5, 11 samples, the corner shared).
    upper, lower = square_halves()
    u = rendered(scene([upper], ortho=16), "top_left_violation")
    lo = rendered(scene([lower], ortho=16), "top_left_violation")
    twice = sum(1 for y in range(16) for x in range(16) if u[y][x][3] and lo[y][x][3])
    assert twice == 10 + 1, f"{twice} samples covered by both (10 diagonal + the corner)"
    assert u[12][12][3] == 255 and u[7][12][3] == 255 and lo[12][7][3] == 255


@test
def four_samples_on_a_vertical_edge_give_half_coverage():
    # A rectangle from world x = -0.5 (raster 7.5) to the right of the image, white, spp 4:
    # the samples of pixel 7 lie at x = 7.25 and 7.75, so it covers 2 of 4: alpha 0.5 ->
    # 127.5 -> 128 (round half up) and colour 2/4 white + 2/4 black = 0.5 -> 128. Pixel 8
    # (8.25, 8.75) is covered, pixel 6 is not.
    quad = [(-0.5, 4, 0), (8, 4, 0), (8, -4, 0)], [(-0.5, 4, 0), (8, -4, 0), (-0.5, -4, 0)]
    img = rendered(scene(list(quad), ortho=16, ambient=(1, 1, 1), spp=4))
    assert img[8][7] == (128, 128, 128, 128), img[8][7]
    assert img[8][8] == (255, 255, 255, 255) and img[8][6][3] == 0


@test
def y_flipped_writes_rows_upside_down():
    # A triangle in the top half only; the flipped image is the correct one with rows reversed.
    sc = scene([[(-6, 7, 0), (6, 7, 0), (0, 1, 0)]], ortho=16, ambient=(1, 1, 1))
    good = rendered(sc)
    flipped = rendered(sc, "y_flipped")
    assert any(p[3] for p in good[1]) and not any(p[3] for row in good[9:] for p in row)
    assert flipped == good[::-1]


@test
def pixel_corner_sampling_shifts_samples_by_half_a_pixel():
    # The square [2.5, 12.5) in raster space: centre sampling covers pixels 2 .. 11; with
    # samples at the pixel corners (x, y) it covers samples 3 .. 12, so pixels 3 .. 12.
    upper, lower = square_halves()
    img = rendered(scene([upper, lower], ortho=16, ambient=(1, 1, 1)), "pixel_corner_sampling")
    covered = [x for x in range(16) if img[7][x][3]]
    assert covered == list(range(3, 13)), covered


@test
def viewport_off_by_one_shrinks_the_image():
    # With (width - 1) the raster x of world x is (x / 8 + 1) * 7.5: the right edge of the
    # full-width quad [-8, 8] lands at 15.0, so pixel column 15 (centre 15.5) is left empty.
    quad = [(-8, 8, 0), (8, 8, 0), (8, -8, 0)], [(-8, 8, 0), (8, -8, 0), (-8, -8, 0)]
    sc = scene(list(quad), ortho=16, ambient=(1, 1, 1))
    assert all(p[3] == 255 for row in rendered(sc) for p in row)
    bad = rendered(sc, "viewport_off_by_one")
    assert bad[0][14][3] == 255 and bad[0][15][3] == 0 and bad[15][0][3] == 0


@test
def diffuse_and_light_vector_bugs():
    # Face N = (P1 - P3) x (P2 - P3) = (-16,0,0) x (-8,-16,0) -> (0,0,1); kd 1, ka 0, clamp
    # off, a directional light travelling (0, 0, +1):
    # L = -direction = (0, 0, -1), N.L = -1, lit from behind. Correct: max(0, -1) = 0.
    # no_diffuse_clamp: -1 (the PFM holds it unclamped). light_vector_reversed: L = (0, 0, 1),
    # N.L = 1.
    mat = [{"name": "d", "ka": [0] * 3, "kd": [1] * 3, "ks": [0] * 3, "n": 1}]
    sc = scene([[(-8, 8, 0), (0, -8, 0), (8, 8, 0)]], ortho=16, materials=mat,
               lights=[directional_light((0, 0, 1), (1, 1, 1))], clamp=False)
    assert rendered(sc, fmt="pfm")[8][8] == (0.0, 0.0, 0.0)
    assert rendered(sc, "no_diffuse_clamp", fmt="pfm")[8][8] == (-1.0, -1.0, -1.0)
    assert rendered(sc, "light_vector_reversed", fmt="pfm")[8][8] == (1.0, 1.0, 1.0)


@test
def phong_shading_matches_a_hand_ray_cast():
    # A tilted triangle seen in perspective, Phong shading with all vertex normals = the face
    # normal: each pixel must equal illuminate() at the point where the pixel centre's view ray
    # meets the plane. The ray is built here from eye, target and fov (not from the matrices):
    # forward f, right s, up u; ndc (xn, yn) -> direction f + xn tan(fov/2) aspect s + yn tan u.
    eye, target, fov = (0.3, 0.4, 4.0), (0.0, 0.0, 0.0), 50.0
    p = [(-2.0, -1.5, -1.0), (2.0, -1.0, 0.5), (0.0, 2.0, -0.5)]
    sc = scene([p], eye=eye, target=target, fov=fov, shading="phong",
               materials=[TUTORIAL_MATERIAL], ambient=(0.1,) * 3,
               lights=[point_light((1, 2, 3), (0.7, 0.5, 0.3), [1, 0.1, 0.01])])
    img = rendered(sc, fmt="pfm")
    checked = toy._checked(sc)
    f = toy.normalize(toy.sub(target, eye))
    s = toy.normalize(toy.cross(f, (0, 1, 0)))
    u = toy.cross(s, f)
    n = toy.normalize(toy.cross(toy.sub(p[0], p[2]), toy.sub(p[1], p[2])))
    tan = math.tan(math.radians(fov) / 2)
    count = 0
    for y in range(16):
        for x in range(16):
            xn, yn = (x + 0.5) / 8 - 1, 1 - (y + 0.5) / 8
            d = toy.add(f, toy.add(toy.scale(s, xn * tan), toy.scale(u, yn * tan)))
            t = toy.dot(n, toy.sub(p[0], eye)) / toy.dot(n, d)
            hit = toy.add(eye, toy.scale(d, t))
            if img[y][x] == (0.0, 0.0, 0.0):
                continue
            count += 1
            want = toy.illuminate(hit, n, checked["materials"][0], checked, set())
            for c in range(3):
                close(img[y][x][c], want[c], 1e-6, f"pixel ({x}, {y}) channel {c}")
    assert count > 60, f"only {count} pixels covered"


@test
def gouraud_is_perspective_correct():
    # A floor quad y = -1 from z = -1 to z = -9 seen from the origin (fov 90, looking down -z),
    # a directional light straight down, kd 1: the vertex normals (0,1,0) at z = -1 and (0,0,1)
    # at z = -9 give Gouraud colours 1 (N.L = 1) near and 0 far, so the correct colour at a
    # floor point is 1 - (-1 - z) / 8. Pixel row 12 has yn = 1 - 12.5 / 8 = -0.5625; its ray
    # (.., -0.5625, -1) meets y = -1 at depth 1 / 0.5625 = 1.777778, so the colour is
    # 1 - 0.777778 / 8 = 0.902778 (screen-space interpolation would be far off).
    mat = [{"name": "d", "ka": [0] * 3, "kd": [1] * 3, "ks": [0] * 3, "n": 1}]
    near_n, far_n = (0, 1, 0), (0, 0, 1)
    a, b, c, d = (-4, -1, -1), (4, -1, -1), (4, -1, -9), (-4, -1, -9)
    tris = [{"positions": [a, b, c], "normals": [near_n, near_n, far_n]},
            {"positions": [a, c, d], "normals": [near_n, far_n, far_n]}]
    sc = scene(tris, eye=(0, 0, 0), target=(0, 0, -1), fov=90, shading="gouraud", materials=mat,
               lights=[directional_light((0, -1, 0), (1, 1, 1))])
    img = rendered(sc, fmt="pfm")
    close(img[12][8][0], 1 - (1 / 0.5625 - 1) / 8, 1e-6, "row 12")


@test
def near_plane_clipping_keeps_the_part_in_front():
    # A floor y = -1 reaching behind the eye (vertex at z = +6), camera at the origin looking
    # down -z, fov 90, near 0.5. Rows below the horizon (row 8) see the floor: bottom row
    # centre ray (0, -0.9375, -1) hits it at depth 1.07 > near. Rows above see nothing. Without
    # near clipping the vertex behind the eye would project to the wrong side (w < 0).
    sc = scene([[(0, -1, 6), (8, -1, -20), (-8, -1, -20)]], eye=(0, 0, 0), target=(0, 0, -1),
               fov=90, near=0.5, far=100, ambient=(1, 1, 1))
    img = rendered(sc)
    assert img[15][8][3] == 255 and img[9][8][3] == 255
    assert not any(p[3] for row in img[:8] for p in row), "nothing above the horizon"


@test
def far_plane_clips():
    # The same floor with far = 4: depth 4 is reached at yn = -1/4, the ray of row 9 (yn =
    # -0.1875) hits at depth 5.3 (clipped), row 11 (yn = -0.4375) at 2.29 (kept).
    sc = scene([[(0, -1, 6), (8, -1, -20), (-8, -1, -20)]], eye=(0, 0, 0), target=(0, 0, -1),
               fov=90, near=0.5, far=4, ambient=(1, 1, 1))
    img = rendered(sc)
    assert img[9][8][3] == 0 and img[11][8][3] == 255


@test
def zbuffer_nearer_wins_and_ties_keep_the_first():
    # tri(z, material): red at z = 0 and green at z = 1, nearer the eye at z = 5: green wins in
    # either order. The same triangle twice, red then green or green then red: an exact depth
    # tie, and the first drawn keeps the sample. Orthographic and perspective alike.
    mats = [{"name": "r", "ka": [1, 0, 0], "kd": [0] * 3, "ks": [0] * 3, "n": 1},
            {"name": "g", "ka": [0, 1, 0], "kd": [0] * 3, "ks": [0] * 3, "n": 1}]
    tri = lambda z, m: {"positions": [(-8, 8, z), (8, 8, z), (0, -8, z)], "material": m}
    amb = (1, 1, 1)
    red, green = (255, 0, 0, 255), (0, 255, 0, 255)
    for order, want in (((tri(0, 0), tri(1, 1)), green), ((tri(1, 1), tri(0, 0)), green),
                        ((tri(0, 0), tri(0, 1)), red), ((tri(0, 1), tri(0, 0)), green)):
        for camera in ({"ortho": 16}, {"fov": 60}):
            img = rendered(scene(list(order), ambient=amb, materials=mats, **camera))
            assert img[8][8] == want, f"{camera}: {img[8][8]}"


@test
def encodings_round_half_up():
    # linear: 255 * 0.5 = 127.5 -> 128. sRGB: 1.055 * 0.5^(1/2.4) - 0.055 = 0.735357,
    # * 255 = 187.516 -> 188; 0.001 is on the linear piece: 12.92 * 0.001 * 255 = 3.29 -> 3.
    assert toy.code(0.5, "linear") == 128 and toy.code(0.5, "srgb") == 188
    assert toy.code(0.001, "srgb") == 3
    assert toy.code(1.7, "srgb") == 255 and toy.code(-1, "linear") == 0


@test
def crash_switch_dies_by_sigsegv():
    sc = scene([[(-8, 8, 0), (8, 8, 0), (0, -8, 0)]], ortho=16,
               lights=[directional_light((0, 0, -1), (1, 1, 1))])
    proc, out = run(sc, "crash_on_directional")
    assert proc.returncode == -signal.SIGSEGV, f"exit {proc.returncode}"
    assert not os.path.exists(out)
    # Without a directional light the same switch does nothing.
    sc["lights"] = [point_light((0, 0, 5), (1, 1, 1))]
    assert run(sc, "crash_on_directional")[0].returncode == 0


@test
def hang_switch_hangs_with_three_lights():
    sc = scene([[(-8, 8, 0), (8, 8, 0), (0, -8, 0)]], ortho=16,
               lights=[point_light((0, 0, 5), (0.3,) * 3)] * 3)
    try:
        run(sc, "hang_on_many_lights", timeout=3)
    except subprocess.TimeoutExpired:
        pass  # subprocess.run kills the child on timeout
    else:
        raise AssertionError("did not hang")
    sc["lights"] = sc["lights"][:2]
    assert run(sc, "hang_on_many_lights")[0].returncode == 0


@test
def garbage_and_no_output():
    sc = scene([[(-8, 8, 0), (8, 8, 0), (0, -8, 0)]], ortho=16)
    proc, out = run(sc, "garbage_output")
    data = open(out, "rb").read()
    assert proc.returncode == 0 and len(data) > 1000 and not data.startswith(b"\x89PNG")
    proc, out = run(sc, "no_output")
    assert proc.returncode == 0 and not os.path.exists(out)


@test
def bad_input_exits_2():
    good = scene([[(-8, 8, 0), (8, 8, 0), (0, -8, 0)]], ortho=16)
    broken = json.loads(json.dumps(good))
    del broken["camera"]["view_matrix"]
    wrong_type = json.loads(json.dumps(good))
    wrong_type["triangles"][0]["positions"][1] = [1, "x", 0]
    for sc in ("{ not json", broken, wrong_type, '{"format": "something else"}'):
        proc, out = run(sc)
        assert proc.returncode == 2 and proc.stderr.startswith("toy_renderer:"), proc.stderr
        assert not os.path.exists(out)
    missing = [sys.executable, RENDERER, "/nonexistent.json", os.path.join(TMP, "x.png")]
    proc = subprocess.run(missing, capture_output=True, text=True)
    assert proc.returncode == 2 and "cannot read" in proc.stderr


def main():
    passed = failed = 0
    for t in TESTS:
        try:
            t()
            passed += 1
        except Exception as e:  # report every failure, then the count
            failed += 1
            print(f"FAIL {t.__name__}: {type(e).__name__}: {e}")
    shutil.rmtree(TMP, ignore_errors=True)
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
