"""Compare every committed cross-renderer fixture with the independent ray caster
(raycast_check.py) and print one line per image (or --json: a list of the reports).

    .venv/bin/python scripts/check_fixtures.py [--json]

Interior pixels only (3x3 neighbourhood covered in both images); for Mitsuba the pixels a
shadow ray would darken (fixtures/mitsuba/*.shadowmask.png) are left out too. Mitsuba's images
are box-filtered pixel integrals at finite spp, the ray caster point-samples pixel centres, so
the Mitsuba rows show Monte Carlo noise plus that (second-order) filter difference.
"""
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import raycast_check as rc  # noqa: E402
from exr_io import read_exr  # noqa: E402
from xr_scene import load_scene  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def main():
    as_json = "--json" in sys.argv
    rows = []
    for tool in ("pyrender", "mitsuba"):
        for man in sorted((ROOT / "fixtures" / tool).glob("*.json")):
            info = json.loads(man.read_text())
            scene = load_scene(ROOT / info["scene"])
            mode = None
            parts = man.stem.split(".")
            if len(parts) == 2:
                mode = parts[1]
                for o in scene.objects:
                    o.shading = mode
            img, depth, shadow, _ = rc.render(scene)
            other = read_exr(man.with_name(info["image"])).astype(np.float64)
            m = (img[..., 3] > 0) & (other[..., 3] > 0.999)
            m = rc.interior(m, 1)
            if tool == "mitsuba":
                from PIL import Image
                mask = np.asarray(Image.open(man.with_name(man.stem + ".shadowmask.png"))) > 127
                m &= ~mask
            d = np.abs(other[..., :3] - img[..., :3])[m]
            row = {"tool": tool, "image": man.with_name(info["image"]).relative_to(ROOT).as_posix(),
                   "interior_pixels": int(m.sum()), "mean_abs": float(d.mean()),
                   "max_abs": float(d.max()), "p99_abs": float(np.percentile(d, 99)),
                   "alpha_mismatch": int(((other[..., 3] > 0.5) != (img[..., 3] > 0)).sum())}
            if tool == "mitsuba":
                var = read_exr(man.with_name(info["variance_image"])).astype(np.float64)
                z = np.abs(other[..., :3] - img[..., :3]) / np.sqrt(np.maximum(var, 1e-20))
                row["abs_z_median"] = float(np.median(z[m]))
                row["abs_z_p99"] = float(np.percentile(z[m], 99))
            else:
                od = read_exr(man.with_name(info["depth_image"])).astype(np.float64)
                both = (img[..., 3] > 0) & (od > 0)
                row["depth_max_rel"] = float((np.abs(od - depth)[both] / depth[both]).max())
            rows.append(row)
            if not as_json:
                extra = (f"|z| median {row['abs_z_median']:.2f} p99 {row['abs_z_p99']:.2f}"
                         if tool == "mitsuba" else f"depth max rel {row['depth_max_rel']:.1e}")
                print(f"{row['image']:48s} n={row['interior_pixels']:5d} mean {row['mean_abs']:.2e} "
                      f"p99 {row['p99_abs']:.2e} max {row['max_abs']:.2e} "
                      f"alpha-mismatch {row['alpha_mismatch']:3d}  {extra}")
    if as_json:
        print(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
