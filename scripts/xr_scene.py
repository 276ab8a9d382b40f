"""Scene loading shared by the cross-renderer scripts (render_mitsuba.py, render_pyrender.py,
raycast_check.py).

This reads the phong-oracle scene format of SPEC section 1 and turns it into plain numpy data:
triangle soups with per-corner vertex normals, per-channel Ka/Kd/Ks, lights and a camera. It
shares *data*, not algorithms: each renderer computes illumination on its own.

Vertex normals follow SPEC section 5: OBJ `vn` where given, otherwise the normalized sum of the
unnormalized face cross products (P1 - P3) x (P2 - P3) of the faces sharing the vertex. "Sharing"
means the same OBJ vertex index for OBJ meshes, and the same position for inline triangles.
"""

from __future__ import annotations

import hashlib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

SECTION_KEYS = {
    "camera": {"eye", "target", "up", "fov_y_deg", "ortho_height", "width", "height", "near", "far"},
    "ambient": {"intensity"},
    "light": {"kind", "position", "direction", "intensity", "attenuation"},
    "material": {"name", "ka", "kd", "ks", "n", "albedo", "specular_color", "Ka", "Kd", "Ks"},
    "object": {"triangles", "mesh", "material", "shading"},
    "render": {"shading", "visibility", "specular", "clamp", "two_sided", "background",
               "encoding", "samples_per_pixel", "flat_color"},
}


class SceneError(Exception):
    pass


@dataclass
class Camera:
    eye: np.ndarray
    target: np.ndarray
    up: np.ndarray
    fov_y_deg: float | None
    ortho_height: float | None
    width: int
    height: int
    near: float
    far: float

    def basis(self):
        """gluLookAt basis: s (right), u (up), f (forward = -Z of view space)."""
        f = self.target - self.eye
        f = f / np.linalg.norm(f)
        s = np.cross(f, self.up)
        s = s / np.linalg.norm(s)
        u = np.cross(s, f)
        return s, u, f

    def camera_to_world(self) -> np.ndarray:
        """4x4 pose: columns right, up, back (+Z of view space), eye (OpenGL convention)."""
        s, u, f = self.basis()
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = s, u, -f, self.eye
        return m


@dataclass
class Light:
    kind: str                      # "point" | "directional"
    intensity: np.ndarray          # Ii per channel
    position: np.ndarray | None = None
    direction: np.ndarray | None = None   # the way the light travels
    attenuation: np.ndarray | None = None  # [kc, kl, kq] or None (factor 1)


@dataclass
class Material:
    name: str
    Ka: np.ndarray
    Kd: np.ndarray
    Ks: np.ndarray
    n: float


@dataclass
class Object:
    """A triangle soup: corners (T, 3, 3), corner normals (T, 3, 3), face normals (T, 3)."""
    corners: np.ndarray
    normals: np.ndarray
    face_normals: np.ndarray
    material: Material
    shading: str
    source: str


@dataclass
class Scene:
    path: Path
    sha256: str
    camera: Camera
    ambient: np.ndarray
    lights: list[Light]
    objects: list[Object]
    shading: str = "phong"
    visibility: str = "zbuffer"
    specular: str = "phong"
    clamp: bool = True
    two_sided: bool = False
    background: np.ndarray = field(default_factory=lambda: np.zeros(3))
    encoding: str = "linear"
    samples_per_pixel: int = 1
    flat_color: str = "centroid"

    @property
    def triangle_count(self) -> int:
        return sum(len(o.corners) for o in self.objects)


def _vec3(v, what):
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise SceneError(f"{what}: expected 3 finite numbers, got {v!r}")
    return a


def _color(v, what):
    if isinstance(v, (int, float)):
        return np.full(3, float(v))
    return _vec3(v, what)


def face_normals(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """SPEC 5: unnormalized (P1 - P3) x (P2 - P3) and its normalized form (zero for zero area)."""
    p1, p2, p3 = corners[:, 0], corners[:, 1], corners[:, 2]
    c = np.cross(p1 - p3, p2 - p3)
    ln = np.linalg.norm(c, axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        n = np.where(ln > 0, c / np.where(ln > 0, ln, 1), 0.0)
    return c, n


def _area_weighted_normals(vertex_ids: np.ndarray, nverts: int, cross: np.ndarray) -> np.ndarray:
    acc = np.zeros((nverts, 3))
    for k in range(3):
        np.add.at(acc, vertex_ids[:, k], cross)
    ln = np.linalg.norm(acc, axis=1, keepdims=True)
    acc = np.where(ln > 0, acc / np.where(ln > 0, ln, 1), 0.0)
    return acc[vertex_ids]


def load_obj(path: Path):
    """Minimal OBJ reader: v, vn, f (triangles or fans of polygons; v, v/t, v//n, v/t/n).
    Returns corners (T,3,3) and corner normals (T,3,3) per SPEC 5."""
    vs, vns, faces = [], [], []
    for lineno, line in enumerate(path.read_text().splitlines(), 1):
        parts = line.split("#", 1)[0].split()
        if not parts:
            continue
        if parts[0] == "v":
            vs.append([float(x) for x in parts[1:4]])
        elif parts[0] == "vn":
            vns.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            idx = []
            for p in parts[1:]:
                f = p.split("/")
                vi = int(f[0])
                ni = int(f[2]) if len(f) >= 3 and f[2] else None
                vi = vi - 1 if vi > 0 else len(vs) + vi
                if ni is not None:
                    ni = ni - 1 if ni > 0 else len(vns) + ni
                idx.append((vi, ni))
            for k in range(1, len(idx) - 1):
                faces.append((idx[0], idx[k], idx[k + 1]))
        elif parts[0] in ("mtllib", "usemtl", "o", "g", "s", "vt"):
            pass
        else:
            raise SceneError(f"{path}:{lineno}: unsupported OBJ statement {parts[0]!r}")
    v = np.asarray(vs, dtype=np.float64)
    vn = np.asarray(vns, dtype=np.float64) if vns else np.zeros((0, 3))
    vid = np.array([[c[0] for c in f] for f in faces], dtype=np.int64)
    corners = v[vid]
    cross, _ = face_normals(corners)
    normals = _area_weighted_normals(vid, len(v), cross)
    for t, f in enumerate(faces):
        for k, (_, ni) in enumerate(f):
            if ni is not None:
                normals[t, k] = vn[ni]   # used as given (SPEC: OBJ vn where given)
    return corners, normals


def _inline(tris, what):
    corners = np.asarray(tris, dtype=np.float64)
    if corners.ndim != 3 or corners.shape[1:] != (3, 3) or not np.all(np.isfinite(corners)):
        raise SceneError(f"{what}: triangles must be a list of [[x,y,z] x 3]")
    flat = corners.reshape(-1, 3)
    _, vid = np.unique(flat, axis=0, return_inverse=True)
    vid = vid.reshape(-1, 3)
    cross, _ = face_normals(corners)
    normals = _area_weighted_normals(vid, int(vid.max()) + 1, cross)
    return corners, normals


def _material(t: dict) -> Material:
    name = t.get("name")
    if not isinstance(name, str):
        raise SceneError("material without a name")
    mtl = any(k in t for k in ("Ka", "Kd", "Ks"))
    scal = any(k in t for k in ("ka", "kd", "ks"))
    if mtl and scal:
        raise SceneError(f"material {name}: both the scalar and the MTL form")
    n = float(t.get("n", 0.0))
    if mtl:
        Ka = _color(t.get("Ka", 0.0), f"material {name} Ka")
        Kd = _color(t.get("Kd", 0.0), f"material {name} Kd")
        Ks = _color(t.get("Ks", 0.0), f"material {name} Ks")
    else:
        albedo = _color(t.get("albedo", 1.0), f"material {name} albedo")
        spec = _color(t.get("specular_color", albedo), f"material {name} specular_color")
        Ka = float(t.get("ka", 0.0)) * albedo
        Kd = float(t.get("kd", 0.0)) * albedo
        Ks = float(t.get("ks", 0.0)) * spec
    return Material(name, Ka, Kd, Ks, n)


def load_scene(path: str | Path) -> Scene:
    path = Path(path)
    raw = path.read_bytes()
    doc = tomllib.loads(raw.decode())
    for sec, body in doc.items():
        if sec not in SECTION_KEYS:
            raise SceneError(f"{path}: unknown section {sec!r}")
        for tab in body if isinstance(body, list) else [body]:
            for k in tab:
                if k not in SECTION_KEYS[sec]:
                    raise SceneError(f"{path}: unknown key {sec}.{k}")
    c = doc["camera"]
    cam = Camera(
        eye=_vec3(c["eye"], "camera.eye"), target=_vec3(c["target"], "camera.target"),
        up=_vec3(c["up"], "camera.up"),
        fov_y_deg=float(c["fov_y_deg"]) if "fov_y_deg" in c else None,
        ortho_height=float(c["ortho_height"]) if "ortho_height" in c else None,
        width=int(c["width"]), height=int(c["height"]),
        near=float(c.get("near", 0.1)), far=float(c.get("far", 1000.0)))
    ambient = _color(doc.get("ambient", {}).get("intensity", 0.0), "ambient.intensity")
    lights = []
    for i, l in enumerate(doc.get("light", [])):
        kind = l.get("kind", "point")
        li = Light(kind=kind, intensity=_color(l["intensity"], f"light {i} intensity"))
        if kind == "point":
            li.position = _vec3(l["position"], f"light {i} position")
            if "attenuation" in l:
                li.attenuation = _vec3(l["attenuation"], f"light {i} attenuation")
        elif kind == "directional":
            li.direction = _vec3(l["direction"], f"light {i} direction")
        else:
            raise SceneError(f"light {i}: unknown kind {kind!r}")
        lights.append(li)
    mats = {m["name"]: _material(m) for m in doc.get("material", [])}
    r = doc.get("render", {})
    scene = Scene(path=path, sha256=hashlib.sha256(raw).hexdigest(), camera=cam,
                  ambient=ambient, lights=lights, objects=[],
                  shading=r.get("shading", "phong"), visibility=r.get("visibility", "zbuffer"),
                  specular=r.get("specular", "phong"), clamp=bool(r.get("clamp", True)),
                  two_sided=bool(r.get("two_sided", False)),
                  background=_color(r.get("background", 0.0), "render.background"),
                  encoding=r.get("encoding", "linear"),
                  samples_per_pixel=int(r.get("samples_per_pixel", 1)),
                  flat_color=r.get("flat_color", "centroid"))
    for i, o in enumerate(doc.get("object", [])):
        if "mesh" in o:
            corners, normals = load_obj(path.parent / o["mesh"])
            src = o["mesh"]
        else:
            corners, normals = _inline(o["triangles"], f"object {i}")
            src = "inline"
        if "material" not in o or o["material"] not in mats:
            raise SceneError(f"object {i}: material {o.get('material')!r} not defined "
                             "(OBJ MTL materials are not supported by these scripts)")
        _, fn = face_normals(corners)
        scene.objects.append(Object(corners, normals, fn, mats[o["material"]],
                                    o.get("shading", scene.shading), src))
    return scene


def ndc_to_raster_rays(cam: Camera, offset=(0.5, 0.5)):
    """Per-pixel world-space ray directions through raster (x + ox, y + oy) (SPEC 2: the pixel
    centre for the default offset), shape (H, W, 3), unit length. Perspective cameras only."""
    w, h = cam.width, cam.height
    s, u, f = cam.basis()
    xr = np.arange(w) + offset[0]
    yr = np.arange(h) + offset[1]
    xn = xr / w * 2 - 1
    yn = 1 - yr / h * 2
    t = math.tan(math.radians(cam.fov_y_deg) / 2)
    aspect = w / h
    X, Y = np.meshgrid(xn * t * aspect, yn * t)
    d = X[..., None] * s + Y[..., None] * u + f
    return d / np.linalg.norm(d, axis=-1, keepdims=True)
