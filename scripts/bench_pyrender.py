"""Time pyrender (Mesa llvmpipe via EGL) on a scene, as the Rust `bench` command's comparison row.

    bench_pyrender.py [SCENE.toml] [--runs N] [--width W --height H] [--cull | --stock]

Without SCENE: an 81,920-triangle icosphere (trimesh subdivision 6) at 1024 x 1024, Phong
shading, one point light. MSAA patched to 0 samples, our Phong shader, float colour + depth read
back every frame (what render_pyrender.py does), both windings drawn (SPEC section 3). The first
frame (context, shader compile, buffer upload) is not timed. Prints one JSON object:
    {"renderer": "pyrender", "scene": ..., "triangles": N, "width": .., "height": ..,
     "median_ms": .., "runs": ..}

Variants of the built-in scene, for the side-by-side figures:
  --cull   the same, with OpenGL back-face culling (materials not double-sided): the peer of the
           fast path's prepared frames, which skip the sphere's hidden back faces.
  --stock  pyrender as it comes: its own PBR shaders, 4x MSAA, 8-bit colour read back, a smooth
           trimesh icosphere with shared vertices (what the 265 ms figure of the fast path's
           issue measured). No patch of ours is loaded.
"""
import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def builtin_scene(width, height):
    import trimesh
    from xr_scene import Camera, Light, Material, Object, Scene, face_normals
    m = trimesh.creation.icosphere(subdivisions=6)
    v = np.asarray(m.vertices, float)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    corners = v[np.asarray(m.faces)]
    _, fn = face_normals(corners)
    mat = Material("white", np.zeros(3), np.full(3, 0.6), np.full(3, 0.3), 20.0)
    cam = Camera(np.array([0, 0, 5.0]), np.zeros(3), np.array([0, 1.0, 0]), 30.0, None,
                 width, height, 0.1, 100.0)
    light = Light("point", np.full(3, 16.0), position=np.array([2.0, 1.5, 5.0]),
                  attenuation=np.array([0, 0, 1.0]))
    return Scene(Path("<icosphere-81920>"), "", cam, np.zeros(3), [light],
                 [Object(corners, corners.copy(), fn, mat, "phong", "builtin")])


def stock(width, height, runs):
    """Median ms of pyrender unpatched (PBR shaders, 4x MSAA, 8-bit colour + depth read back)."""
    import os
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    import pyrender
    import trimesh
    m = trimesh.creation.icosphere(subdivisions=6)
    mat = pyrender.MetallicRoughnessMaterial(baseColorFactor=[0.6, 0.6, 0.6, 1.0])
    ps = pyrender.Scene(ambient_light=np.zeros(3))
    ps.add(pyrender.Mesh.from_trimesh(m, material=mat, smooth=True))
    pose = np.eye(4)
    pose[2, 3] = 5.0
    ps.add(pyrender.PerspectiveCamera(yfov=np.radians(30.0), znear=0.1, zfar=100.0,
                                      aspectRatio=width / height), pose=pose)
    light = np.eye(4)
    light[:3, 3] = [2.0, 1.5, 5.0]
    ps.add(pyrender.PointLight(intensity=16.0), pose=light)
    r = pyrender.OffscreenRenderer(width, height)
    r.render(ps)  # warm-up: context, shaders, buffers
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        r.render(ps)
        times.append((time.perf_counter() - t0) * 1000)
    r.delete()
    return statistics.median(times), len(m.faces)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene", nargs="?")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--width", type=int, default=1024)
    ap.add_argument("--height", type=int, default=1024)
    variant = ap.add_mutually_exclusive_group()
    variant.add_argument("--cull", action="store_true",
                         help="OpenGL back-face culling (the built-in scene's materials one-sided)")
    variant.add_argument("--stock", action="store_true",
                         help="pyrender unpatched: PBR shaders, 4x MSAA, 8-bit read-back")
    a = ap.parse_args()
    if a.stock:
        if a.scene:
            ap.error("--stock times the built-in scene only")
        ms, n = stock(a.width, a.height, a.runs)
        print(json.dumps({"renderer": "pyrender", "scene": "builtin:icosphere-81920",
                          "triangles": n, "width": a.width, "height": a.height,
                          "median_ms": round(ms, 2), "runs": a.runs, "msaa_samples": 4,
                          "shading": "pyrender PBR", "readback": "RGBA8 + depth",
                          "variant": "stock"}))
        return
    import render_pyrender as rp  # sets PYOPENGL_PLATFORM=egl and patches pyrender
    from xr_scene import load_scene
    scene = load_scene(a.scene) if a.scene else builtin_scene(a.width, a.height)
    w, h = scene.camera.width, scene.camera.height
    r = rp.make_renderer(w, h, msaa=0)
    ps = rp.build_scene(scene, double_sided=not a.cull)
    rp.render(r, ps)   # warm-up: context, shaders, buffers
    times = []
    for _ in range(a.runs):
        t0 = time.perf_counter()
        color, depth = rp.render(r, ps)
        times.append((time.perf_counter() - t0) * 1000)
    r.delete()
    print(json.dumps({"renderer": "pyrender", "scene": a.scene or "builtin:icosphere-81920",
                      "triangles": scene.triangle_count, "width": w, "height": h,
                      "median_ms": round(statistics.median(times), 2), "runs": a.runs,
                      "msaa_samples": 0, "shading": "phong", "readback": "RGBA32F + depth32F",
                      "variant": "culled" if a.cull else "both windings"}))


if __name__ == "__main__":
    main()
