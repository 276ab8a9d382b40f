"""Time Mitsuba 3 (scalar_rgb, Python Phong BSDF, `direct` integrator) on a scene.

    bench_mitsuba.py [SCENE.toml] [--spp N] [--runs N]

Without SCENE: fixtures/scenes/xr_phong_sphere.toml (1280 triangles, 128 x 128, one point
light). All lights rendered together in one pass (the fixtures render one light at a time).
Prints one JSON object: {"renderer": "mitsuba", "scene", "triangles", "width", "height",
"spp", "median_ms" (per frame), "ms_per_spp" (per frame / spp: one sample in every pixel), "runs"}.
"""
import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import render_mitsuba as rm  # noqa: E402
from xr_scene import load_scene  # noqa: E402

DEFAULT = Path(__file__).resolve().parent.parent / "fixtures" / "scenes" / "xr_phong_sphere.toml"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene", nargs="?", default=str(DEFAULT))
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--runs", type=int, default=3)
    a = ap.parse_args()
    scene = load_scene(a.scene)
    rm.check_expressible(scene)
    rm.render_once(scene, scene.lights, 1, 0)   # warm-up (plugin loading)
    times = []
    for k in range(a.runs):
        t0 = time.perf_counter()
        rm.render_once(scene, scene.lights, a.spp, k)
        times.append((time.perf_counter() - t0) * 1000)
    med = statistics.median(times)
    print(json.dumps({"renderer": "mitsuba", "scene": a.scene, "triangles": scene.triangle_count,
                      "width": scene.camera.width, "height": scene.camera.height, "spp": a.spp,
                      "median_ms": round(med, 1), "ms_per_spp": round(med / a.spp, 2),
                      "runs": a.runs, "variant": rm.VARIANT}))


if __name__ == "__main__":
    main()
