"""Time pyrender (Mesa llvmpipe via EGL) on a scene, as the Rust `bench` command's comparison row.

    bench_pyrender.py [SCENE.toml] [--runs N] [--width W --height H]

Without SCENE: an 81,920-triangle icosphere (trimesh subdivision 6) at 1024 x 1024, Phong
shading, one point light. MSAA patched to 0 samples, our Phong shader, float colour + depth read
back every frame (what render_pyrender.py does). The first frame (context, shader compile,
buffer upload) is not timed. Prints one JSON object:
    {"renderer": "pyrender", "scene": ..., "triangles": N, "width": .., "height": ..,
     "median_ms": .., "runs": ..}
"""
import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import render_pyrender as rp  # noqa: E402  (sets PYOPENGL_PLATFORM=egl and patches pyrender)
from xr_scene import Camera, Light, Material, Object, Scene, face_normals, load_scene  # noqa: E402


def builtin_scene(width, height):
    import trimesh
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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene", nargs="?")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--width", type=int, default=1024)
    ap.add_argument("--height", type=int, default=1024)
    a = ap.parse_args()
    scene = load_scene(a.scene) if a.scene else builtin_scene(a.width, a.height)
    w, h = scene.camera.width, scene.camera.height
    r = rp.make_renderer(w, h, msaa=0)
    ps = rp.build_scene(scene)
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
                      "msaa_samples": 0, "shading": "phong", "readback": "RGBA32F + depth32F"}))


if __name__ == "__main__":
    main()
